"""Third-party robot models for the tests: read from ../shared/robots beside the repository (as CI
does, .ci/run), never copied into it. FOOTFALL_ROBOT_PATH, when set, names other folders; a test
that needs a model its folders lack skips, naming where it looked."""

import os
from pathlib import Path

import pytest

from footfall.errors import RobotError
from footfall.robot.spec import load_robot

SHARED_ROBOTS = Path(__file__).resolve().parent.parent.parent / "shared" / "robots"
os.environ.setdefault("FOOTFALL_ROBOT_PATH", str(SHARED_ROBOTS))


@pytest.fixture(scope="session")
def berkeley():
    """The Berkeley Humanoid, its model from FOOTFALL_ROBOT_PATH or the user cache."""
    try:
        return load_robot("berkeley_humanoid")
    except RobotError as err:
        pytest.skip(f"the Berkeley Humanoid's model is not found (CI: FOOTFALL_ROBOT_PATH=../shared/robots): {err}")
