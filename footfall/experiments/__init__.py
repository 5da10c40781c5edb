"""The paper's experiments, declared one per module: its protocol (`Config`, the paper's values as
defaults), `QUICK` settings for a first look, the trials it needs, the summary metrics, its figure
and its report section. `run.py` runs one, `report/` all of them; the walking bar
(evaluation/walking_bar.py) uses the same engine and metrics. A module's `for_robot(cfg, robot)`,
where it has one, fills the settings that default to the robot description's."""

from footfall.experiments import cot, duration, gaps, push, rough, steps, tiles, velocity
from footfall.robot.spec import RobotSpec

EXPERIMENTS = {m.NAME: m for m in (velocity, steps, duration, cot, push, rough, gaps, tiles)}


def protocol_for(name: str, robot: RobotSpec, cfg=None):
    """Experiment `name`'s protocol (default: its Config()) for `robot`."""
    module = EXPERIMENTS[name]
    cfg = cfg if cfg is not None else module.Config()
    return module.for_robot(cfg, robot) if hasattr(module, "for_robot") else cfg
