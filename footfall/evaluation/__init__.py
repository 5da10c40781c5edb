"""The evaluation engine: a policy under fixed commands in any backend (rollout.py, on the control
loop), trials run in batches and over a worker pool (trials.py), the paper's metrics (metrics.py)
and headless rendering (render.py). Experiments (footfall.experiments) are declared on top of it."""
