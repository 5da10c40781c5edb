"""Where a robot's model file is found. A description names its model file; the file need not be
shipped beside it (third-party models are not: they stay where their owners publish them). The
folders searched, in order:

1. the folder of the robot's `robot.toml`;
2. `FOLDER/NAME` for each folder of `FOOTFALL_ROBOT_PATH` (separated by `os.pathsep`), NAME the
   robot's name;
3. the user cache, `$XDG_CACHE_HOME/footfall/robots/NAME` (`~/.cache/...` without it), which
   `footfall robot fetch NAME` fills.
"""

from __future__ import annotations

import os
from pathlib import Path

from footfall.errors import RobotError

ROBOT_PATH_VARIABLE = "FOOTFALL_ROBOT_PATH"


def cache_dir(name: str) -> Path:
    """The user cache folder of robot `name` (XDG: a relative XDG_CACHE_HOME is ignored)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "footfall" / "robots" / name


def robot_path_folders() -> list[Path]:
    return [Path(p) for p in os.environ.get(ROBOT_PATH_VARIABLE, "").split(os.pathsep) if p]


def model_folders(description: Path, name: str) -> list[Path]:
    return [description.parent, *(folder / name for folder in robot_path_folders()), cache_dir(name)]


def find_model(description: Path, name: str, model: str, fetch_as: str | None) -> Path:
    """The model file `model` of the robot described in `description`; not found: a RobotError
    naming where it looked and, for a robot with a `[source]`, the command that gets it (`fetch_as`:
    how that command names the robot)."""
    for folder in model_folders(description, name):
        if (folder / model).is_file():
            return (folder / model).resolve()
    searched = os.pathsep.join(str(p) for p in robot_path_folders()) or "not set"
    remedy = (f"`footfall robot fetch {fetch_as}` gets it" if fetch_as is not None
              else "put it in one of those places")
    raise RobotError(f"{description}: model {model} is neither beside it, nor in a {name}/ folder of "
                     f"{ROBOT_PATH_VARIABLE} ({searched}), nor in the cache {cache_dir(name)}: {remedy}")
