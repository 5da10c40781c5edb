"""`footfall report`: every experiment for the shipped policies in both simulators, as one README.

Writes OUT/<policy>_<sim>/EXPERIMENT.{json,png} and OUT/README.md: the paper's claims first (with
`--study`, footfall.experiments.claims), the columns with each one's policy and the sha256 of its
weights (so a report older than the shipped policies shows: `freshness.stale_columns`), then two
tables per experiment
(velocity, steps, duration, cot, push, tiles, rough, gaps: the policies in PyBullet, then in MuJoCo,
beside the paper's figures for LIPM and LS), the figures with captions, and our numbers beside the
paper's. The LS policy is also run with its Raibert-type regulator switched on, since the paper
credits LS's velocity tracking to it, and the LS policies trained with the regulator, on rough
ground, on gap courses, with pushes and on footstep plans. After the paper's experiments, those
beyond it (experiments.BEYOND_PAPER: stones, turn, goal) for LS and the policy trained on footstep
plans with turning, in both simulators. `render_report` writes the README again from the JSON files
alone. A folder holding a committed report is only written with force: its JSON files are the data
the committed README is drawn from.

Modules by job: `entries` (the report's columns and where their files go), `runs` (running the
experiments, reading them back, writing the folder), `markdown` (the README), `plots` (the figure
across policies) and `freshness` (which columns no longer hold the shipped weights).
"""
