"""The paper's experiments, declared one per module: its protocol (`Config`, the paper's values as
defaults), `QUICK` settings for a first look, the trials it needs, the summary metrics, its figure
and its report section. `run.py` runs one, `report.py` all of them; the walking bar
(walking_bar.py) uses the same engine and metrics."""

from footfall.experiments import cot, duration, gaps, push, rough, steps, tiles, velocity

EXPERIMENTS = {m.NAME: m for m in (velocity, steps, duration, cot, push, rough, gaps, tiles)}
