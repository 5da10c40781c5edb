"""docs/task.md is what the code gives (footfall/training/reference.py), so the task's one description
cannot drift from the configs, the observation layout, the reward terms or the robot."""

from pathlib import Path

from footfall.controller.observations import terms
from footfall.training import reference
from footfall.task import rewards as R
from footfall.task.config import RewardWeights

TASK_MD = Path(__file__).parent.parent / "docs" / "task.md"


def test_the_committed_task_description_is_the_generated_one():
    assert TASK_MD.read_text() == reference.markdown(), (
        "docs/task.md differs from the code: python -m footfall.training.reference > docs/task.md")


def test_every_observation_term_and_reward_term_has_its_words():
    assert list(reference.OBSERVATION) == [t.name for t in terms(10)]
    assert list(reference.REWARD_FORMULAS) == list(R.TERMS) == list(reference.PAPER_TABLE_1)


def test_the_reward_weights_are_the_papers_table_1():
    weights = RewardWeights()
    assert {name: getattr(weights, name) for name in reference.PAPER_TABLE_1} == reference.PAPER_TABLE_1


def test_the_description_shows_the_training_model_beside_the_robots():
    text = reference.markdown()
    assert "| all joints | robot.toml | 40 | 1 | 0.00182 | 10.5 |" in text
    assert "| | training, MuJoCo | 25 | 0.8 | 0.0182 | 10.5 |" in text
    assert "53 floats" in text and "| `base_lin_vel_world` | 3 |" in text
