"""The live viewer's simulation side and geometry, without a browser (tests/test_viewer_browser.py
drives the page)."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest
import torch

from footfall.controller.policy import load_policy
from footfall.policies import resolve
from footfall.viewer.geometry import RobotPoser, capsule, cylinder
from footfall.viewer.session import LiveWalk, TerrainChoice, planner_switches, terrain_levels


@pytest.fixture(scope="module")
def ls():
    return load_policy(resolve("ls"))


def _com_velocity(walk: LiveWalk, steps: int) -> torch.Tensor:
    before = walk.state().com_pos[0, :2].clone()
    for _ in range(steps):
        walk.step()
    return (walk.state().com_pos[0, :2] - before) / (steps * walk.loop.dt_s)


def test_a_push_changes_the_robots_momentum_by_its_impulse(ls):
    """Two identical walks, one pushed 3 N s to the left over the push pulse: right after the pulse
    the pushed robot's centre of mass moves faster to the left by about impulse / mass (the feet's
    friction takes a little of it), and not forward."""
    walks = [LiveWalk(ls, "mujoco", (0.0, 0.0)) for _ in range(2)]
    for w in walks:
        for _ in range(40):
            w.step()
    walks[1].push(3.0, 90.0)
    pulse = round(0.1 / walks[0].loop.dt_s)
    # the velocity over the two control periods after the pulse
    for w in walks:
        for _ in range(pulse):
            w.step()
    dv = _com_velocity(walks[1], 2) - _com_velocity(walks[0], 2)
    expected = 3.0 / ls.robot.total_mass_kg
    assert 0.7 * expected < float(dv[1]) < 1.15 * expected
    assert abs(float(dv[0])) < 0.25 * expected
    assert walks[1].pushes == 1


def test_a_command_acts_from_the_next_control_step(ls):
    walk = LiveWalk(ls, "mujoco", (0.0, 0.0))
    walk.step()
    walk.set_command(0.5, -0.1, 0.3)
    assert walk.loop.ctrl.cmd_vel[0].tolist() == pytest.approx([0.5, -0.1])
    assert float(walk.loop.ctrl.step_duration_s[0]) == pytest.approx(0.3)
    walk.step()
    assert walk.readout(1.0).command_mps == (0.5, -0.1)


def test_commands_outside_the_trained_ranges_are_refused(ls):
    from footfall.errors import CommandError

    walk = LiveWalk(ls, "mujoco")
    with pytest.raises(CommandError, match="outside the trained range"):
        walk.set_command(2.0, 0.0, 0.3)


def test_planner_switches_replace_the_planner_config(ls):
    walk = LiveWalk(ls, "mujoco")
    assert planner_switches(ls) == {"regulator": False, "hold_position": True}
    walk.set_planner(regulator=True)
    assert walk.loop.ctrl.planner.cfg.regulator is True
    assert walk.loop.ctrl.planner.cfg.hold_position is True


def test_a_fall_is_counted_and_the_robot_stands_up_again(ls):
    walk = LiveWalk(ls, "mujoco", (0.0, 0.0))
    walk.push(ls.robot.max_push_impulse_ns, 0.0)  # far beyond what any step catches
    for _ in range(150):
        walk.step()
        if walk.falls:
            break
    assert walk.falls == 1
    assert float(walk.state().base_pos[0, 2]) > 0.8 * ls.robot.nominal_base_height_m


def test_terrains_offered_follow_the_policy_training():
    gaps, flat = load_policy(resolve("ls_gaps")), load_policy(resolve("ls"))
    assert "gaps" in terrain_levels(gaps) and "gaps" not in terrain_levels(flat)
    assert max(terrain_levels(load_policy(resolve("ls_rough")))["rough"]) == pytest.approx(0.04)
    walk = LiveWalk(gaps, "mujoco", (0.3, 0.0))
    walk.set_terrain(TerrainChoice("gaps", gap_m=0.1))
    assert walk.loop.ctrl.perception is not None  # a gap course is walked with the height map
    xs = np.arange(0.9, 1.2, 0.025)
    assert walk.terrain.height_at(np.stack([xs, np.zeros_like(xs)], -1)).min() < -0.2  # the first trench


def test_primitive_meshes_have_mujocos_extents():
    verts, faces = capsule(0.05, 0.1)
    assert verts[:, 2].max() == pytest.approx(0.15) and verts[:, 2].min() == pytest.approx(-0.15)
    assert np.linalg.norm(verts[:, :2], axis=1).max() == pytest.approx(0.05)
    assert faces.max() == len(verts) - 1
    verts, _ = cylinder(0.03, 0.2)
    assert np.abs(verts[:, 2]).max() == pytest.approx(0.2)


def test_the_posed_robot_stands_on_the_ground(ls):
    """Posed at home, the lowest point of the drawn geometry touches z = 0 (the soles), and the
    poses are MuJoCo's own for that configuration."""
    walk = LiveWalk(ls, "mujoco")
    state = walk.state()
    poser = RobotPoser(ls.robot)
    positions, quats = poser.poses(state)
    lowest = np.inf
    for part, p, q in zip(poser.parts, positions, quats):
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, q)
        lowest = min(lowest, float((part.vertices @ rot.reshape(3, 3).T + p)[:, 2].min()))
    assert abs(lowest) < 0.01


def test_view_refuses_bad_input_in_one_line_before_serving(tmp_path):
    """A port in use, a checkpoint that cannot load, a robot description or a model that is not
    there: one line, exit 2, before any server listens."""
    import os
    import socket

    env = {k: v for k, v in os.environ.items() if k != "FOOTFALL_ROBOT_PATH"}  # so the model is nowhere
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        for args, words in ((["--port", str(port)], "in use"),
                            (["--policy", str(tmp_path / "missing.pt")], "checkpoint not found"),
                            (["--robot", str(tmp_path / "nowhere")], "no such robot description"),
                            (["--robot", "berkeley_humanoid"], "footfall robot fetch berkeley_humanoid")):
            out = subprocess.run([sys.executable, "-m", "footfall.cli", "view", *args], capture_output=True,
                                 text=True, timeout=120, env=env)
            assert out.returncode == 2, out.stderr
            assert words in out.stderr and len(out.stderr.strip().splitlines()) == 1
