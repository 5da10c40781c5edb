"""The paper's experiments, declared one per module: its protocol (`Config`, the paper's values for
BRUCE as defaults, another robot's scaled: robot/scaling.py), `QUICK` settings for a first look (in
BRUCE's numbers), the trials it needs, the summary metrics, its figure and its report section.
`run.py` runs one, `report/` all of them; the walking bar (evaluation/walking_bar.py) uses the same
engine and metrics. Beyond the paper: walking a footstep plan, stepping stones, turning and walking
to a goal, the last three also in the report."""

from footfall.experiments import cot, duration, gaps, goal, plan, push, rough, steps, stones, tiles, turn, velocity
from footfall.robot.scaling import for_robot, scaled_values
from footfall.robot.spec import RobotSpec

EXPERIMENTS = {m.NAME: m for m in (velocity, steps, duration, cot, push, rough, gaps, tiles)}
"""The paper's, each a section of the report."""
EVALUATIONS = {**EXPERIMENTS, **{m.NAME: m for m in (plan, stones, turn, goal)}}
"""What `footfall eval` runs: the paper's experiments and, beyond the paper, walking a footstep plan,
stepping stones on a plan, turning at commanded yaw rates and walking to a goal (not in the study)."""
BEYOND_PAPER = ("stones", "turn", "goal")
"""The report's experiments beyond the paper, after the paper's: what walking on footstep plans asks
(stepping stones, the turns a plan commands, walking to a spot and stopping). `plan` walks one
shipped plan a run and is left to `footfall eval`."""


def protocol_for(name: str, robot: RobotSpec, cfg=None, quick: bool = False):
    """Experiment `name`'s protocol for `robot`: `cfg` (default: its Config(), with `quick` its QUICK
    settings scaled to the robot) with every field left to the robot filled in."""
    module = EVALUATIONS[name]
    if cfg is None:
        cfg = module.Config(**(scaled_values(module.Config, robot, module.QUICK) if quick else {}))
    return for_robot(cfg, robot)
