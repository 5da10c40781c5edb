"""The `footfall` subcommands: each module adds its parser and turns arguments into a call of the
library (training, experiments, evaluation); no logic of its own beyond that."""
