"""The live viewer's simulation side and geometry, without a browser (tests/test_viewer_browser.py
drives the page)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest
import torch

from footfall.controller.policy import load_policy
from footfall.errors import PlanError
from footfall.planners.plan import check_feasible
from footfall.policies import resolve
from footfall.sim.state import LEFT, RIGHT
from footfall.viewer.follow import FollowCamera
from footfall.viewer.geometry import RobotPoser, capsule, cylinder
from footfall.viewer.session import LiveWalk, TerrainChoice, plan_from_upload, planner_switches, terrain_levels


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


# --- turning, goals and plan files ---------------------------------------------------------------

def _with_ranges(policy, **ranges):
    """The policy with other trained command ranges: what the viewer offers and refuses follows them."""
    cfg = policy.controller_config()
    controller = dataclasses.replace(cfg, ranges=dataclasses.replace(cfg.ranges, **ranges))
    return dataclasses.replace(policy, record=dataclasses.replace(policy.record, controller=controller))


def _walking(policy, vx: float = 0.3, steps: int = 60) -> LiveWalk:
    walk = LiveWalk(policy, "mujoco", (vx, 0.0))
    for _ in range(steps):
        walk.step()
    return walk


def _until_the_plan_starts(walk: LiveWalk) -> None:
    for _ in range(2 * round(0.4 / walk.loop.dt_s) + 1):  # two steps at most: the next right touchdown
        if walk.footprints():
            return
        walk.step()
    pytest.fail(f"the plan did not start: {walk.plan_status()}")


def test_a_goal_is_walked_on_a_feasible_plan_drawn_as_its_footsteps(ls):
    """A goal 0.8 m ahead of a robot walking at 0.3 m/s: the plan starts at the next right touchdown,
    in the start frame of that moment (the right sole plus half the nominal width to its left); the
    footprints are the plan's footsteps there, and the robot stops on the last two, at the goal."""
    walk = _walking(ls)
    goal = walk.state().foot_pos[0, :, :2].mean(0).numpy() + np.array([0.8, 0.0])
    walk.set_goal(*goal)
    assert walk.plan_status() == "starts at the next right-foot touchdown" and walk.footprints() == []
    _until_the_plan_starts(walk)
    plan = walk.plan_walk.planner.footstep_plan
    check_feasible(plan, ls.robot, ls.controller_config().ranges)
    assert walk.swing_foot() == LEFT  # its first swing, the left foot in place
    yaw = float(walk.loop.ctrl.heading[0])
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    origin = walk.state().foot_pos[0, RIGHT, :2].numpy() + rot @ [0.0, ls.robot.nominal_width_m / 2]
    prints = walk.footprints()
    assert [foot for foot, *_ in prints] == [RIGHT if f.foot == "right" else LEFT for f in plan.footsteps]
    np.testing.assert_allclose([p[1:3] for p in prints], [origin + rot @ [f.x_m, f.y_m] for f in plan.footsteps],
                               atol=1e-5)
    np.testing.assert_allclose(np.mean([p[1:3] for p in prints[-2:]], 0), goal, atol=1e-3)
    for _ in range(round((plan.duration_s + 0.5) / walk.loop.dt_s)):
        walk.step()
    assert walk.falls == 0 and walk.plan_status().startswith("done, stepping in place")
    assert np.linalg.norm(walk.state().foot_pos[0, :, :2].mean(0).numpy() - goal) < 0.05


def test_a_velocity_command_ends_the_plan(ls):
    walk = _walking(ls)
    walk.set_goal(*(walk.state().foot_pos[0, :, :2].mean(0).numpy() + [0.8, 0.0]))
    _until_the_plan_starts(walk)
    walk.step()
    assert walk.loop.ctrl.planner.name == "plan" and walk.readout(1.0).plan is not None
    walk.set_command(0.4, 0.0, 0.3)
    assert walk.plan_walk is None and walk.footprints() == [] and walk.readout(1.0).plan is None
    assert walk.loop.ctrl.planner.name == "ls"  # the velocity planner plans the next swing
    assert walk.loop.ctrl.cmd_vel[0].tolist() == pytest.approx([0.4, 0.0])


def test_an_uploaded_plan_is_walked_and_a_bad_one_refused_in_one_line(ls):
    from footfall.planners import plan_builder
    from footfall.planners.plan import plan_to_json

    walk = _walking(ls, steps=5)
    straight = plan_to_json(plan_builder.straight(ls.robot, 0.5))
    far = json.loads(json.dumps(straight))
    far["footsteps"][2]["x"] = 0.6
    for content, words in ((b"{", "up.json: not JSON"), (b"\xff", "up.json: not a text file"),
                           (b'{"robot": "bruce", "footsteps": []}', "up.json: no 'step_duration_s'"),
                           (json.dumps(far).encode(), "up.json: footsteps[2] (right): 0.350 m from its nominal"),
                           (json.dumps({**straight, "robot": "atlas"}).encode(), "a plan for robot 'atlas'")):
        with pytest.raises(PlanError) as err:
            walk.set_plan(plan_from_upload(content, "up.json"), "up.json")
        assert words in str(err.value) and len(str(err.value).splitlines()) == 1
        assert walk.plan_walk is None and walk.loop.ctrl.planner.name == "ls"  # it walks on as it did
    walk.set_plan(plan_from_upload(json.dumps(straight).encode(), "up.json"), "up.json")
    _until_the_plan_starts(walk)
    assert len(walk.footprints()) == len(straight["footsteps"])


def test_a_goal_the_policy_cannot_walk_is_refused_and_nothing_moves(ls):
    """to_goal's steps of up to 12.5 cm at 0.25 s need up to 0.5 m/s: beyond a policy trained up to 0.3 m/s."""
    walk = _walking(_with_ranges(ls, vx_mps=(-0.3, 0.3)), vx=0.2, steps=5)
    with pytest.raises(PlanError, match=r"^the plan to the goal: footsteps\[\d+\] \((right|left)\): its step needs v_x = 0\.4"):
        walk.set_goal(1.0, 0.0)
    assert walk.plan_walk is None and walk.loop.ctrl.planner.name == "ls"


def test_the_turn_rate_is_a_command_within_the_trained_range(ls):
    from footfall.errors import CommandError

    with pytest.raises(CommandError, match=r"yaw rate = 0\.3 .*trained without turning"):
        LiveWalk(ls, "mujoco").set_command(0.2, 0.0, 0.3, 0.3)
    walk = LiveWalk(_with_ranges(ls, yaw_rate_radps=(-0.5, 0.5)), "mujoco")
    walk.set_command(0.2, 0.0, 0.3, 0.3)
    assert float(walk.loop.ctrl.yaw_rate[0]) == pytest.approx(0.3)
    walk.reset()  # standing again facing +x, still turning
    assert float(walk.loop.ctrl.heading[0]) == 0.0 and float(walk.loop.ctrl.yaw_rate[0]) == pytest.approx(0.3)


def test_the_page_offers_turning_as_trained_and_draws_the_plans_footprints(ls):
    """Without a browser: the scene's footprint boxes stand where the walk's footprints are, and the
    turn slider (and its keys) act only for a policy trained to turn."""
    from footfall.viewer.server import ViewServer, ground_point

    assert ground_point((0.0, 0.0, 1.0), (1.0, 0.0, -1.0)) == pytest.approx((1.0, 0.0))
    assert ground_point((0.0, 0.0, 1.0), (1.0, 0.0, 0.1)) is None  # the sky
    view = ViewServer(_walking(ls), port=_free_port())
    try:
        assert view.yaw_rate.disabled
        view.walk.set_goal(*(view.walk.state().foot_pos[0, :, :2].mean(0).numpy() + [0.6, 0.0]))
        _until_the_plan_starts(view.walk)
        view._draw()
        np.testing.assert_allclose([h.position[:2] for h in view.footprints], [p[1:3] for p in view.walk.footprints()],
                                   atol=1e-6)
    finally:
        view.stop()
    view = ViewServer(LiveWalk(_with_ranges(ls, yaw_rate_radps=(-0.5, 0.5)), "mujoco"), port=_free_port())
    try:
        assert not view.yaw_rate.disabled and (view.yaw_rate.min, view.yaw_rate.max) == (-0.5, 0.5)
        view._turn(+1)  # the J key
        view._actions.get()()
        assert view.walk.yaw_rate_radps == pytest.approx(0.05)
    finally:
        view.stop()


def test_view_refuses_a_yaw_rate_outside_the_trained_range_in_one_line(capsys, no_simulator):
    from footfall.cli import main

    assert main(["view", "--yaw-rate", "0.5", "--port", str(_free_port())]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("--yaw-rate 0.5 (policy ls): yaw rate = 0.5 is outside the trained "
                                             "range [0, 0] (it was trained without turning)")


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]



class _Clock:
    """A clock the test moves: a frame's time at a time."""

    def __init__(self):
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def _walk_camera(place, reports: list[str], position: np.ndarray, look_at: np.ndarray, steps: int = 100,
                 walk_m: float = 1.0, clock: _Clock | None = None, frame_s: float = 1 / 30) -> np.ndarray:
    """The orbit the camera is on (the last position sent minus its target) after a robot walks
    walk_m along x in `steps` frames from a camera at position looking at look_at, with
    place(reported position, reported target, target) -> position, or None for no move; the client
    reports each frame the camera as it holds it, in turn: "new" (the last move applied), "half"
    (its position with the target before it) or "stale" (the move before it)."""
    step = np.array([walk_m / steps, 0.0, 0.0])
    sent = previous = (position, look_at)
    for k in range(steps):
        if clock is not None:
            clock.now_s += frame_s
        shown = {"new": sent, "half": (sent[0], previous[1]), "stale": previous}[reports[k % len(reports)]]
        look_at = look_at + step
        position = place(*shown, look_at)
        if position is not None:
            previous, sent = sent, (position, look_at)
    return sent[0] - sent[1]


def test_the_follow_camera_keeps_its_orbit_whatever_half_of_a_move_the_client_reports():
    """Viser sets the camera's position and target in two messages and the client may report
    between them: the orbit stays the one set, where position minus target read back drifts by the
    robot's motion on each such frame."""
    offset = np.array([-0.8, -1.0, 0.45])
    reports, start = ["new", "half", "stale", "half"], (offset, np.zeros(3))
    clock = _Clock()
    assert _walk_camera(FollowCamera(offset, clock).position, reports, *start, clock=clock) == pytest.approx(offset,
                                                                                                        abs=1e-9)
    readback = _walk_camera(lambda p, t, look_at: look_at + p - t, reports, *start)
    assert np.linalg.norm(readback - offset) > 0.2  # what it guards against: a quarter of the walk here


def test_the_follow_camera_takes_the_users_orbit_and_keeps_it():
    """A position the camera never sent is the user's (orbit, zoom): the orbit becomes it, and is
    kept over a walk from there."""
    camera = FollowCamera(np.array([-0.8, -1.0, 0.45]))
    camera.position(camera.place(np.zeros(3)), np.zeros(3), np.zeros(3))  # the tab shows the camera sent
    users = np.array([0.5, -1.2, 0.9])  # dragged round to the right and up
    look_at = np.array([0.01, 0.0, 0.0])
    position = camera.position(users, np.zeros(3), look_at)
    assert position == pytest.approx(users + look_at)
    assert _walk_camera(camera.position, ["half", "new"], position, look_at) == pytest.approx(users, abs=1e-9)


def test_a_tab_that_connects_after_a_walk_keeps_the_orbit_it_is_placed_on():
    """A second tab opens where the robot has walked to: its first report may pair the position the
    server placed it at with the initial target, metres away; that is not the user's orbit."""
    offset, walked = np.array([-0.8, -1.0, 0.45]), np.array([5.0, 2.0, 0.0])
    camera = FollowCamera(offset)
    placed = camera.place(walked)
    assert camera.position(placed, np.zeros(3), walked) == pytest.approx(walked + offset)


def test_a_loading_tabs_own_camera_is_not_the_users_orbit(ls):
    """A tab still loading reports its own camera: the browser's default view (3 m out on each axis,
    at the origin), then the server's initial one. Neither is the user's orbit, or the robot stays a
    speck 5 m away for good; and Viser lists a tab before its connect handler has placed it, so the
    draw loop leaves such a tab alone until then."""
    from types import SimpleNamespace

    from footfall.viewer.server import CAMERA_OFFSET_M, ViewServer

    camera = FollowCamera(CAMERA_OFFSET_M)
    placed = camera.place(np.zeros(3))
    for position, look_at in ((np.full(3, 3.0), np.zeros(3)), (placed + [0.01, 0.0, 0.0], np.zeros(3))):
        assert camera.position(position, look_at, np.zeros(3)) is None  # left as it is, the placement on its way
        assert camera.orbit_m == pytest.approx(CAMERA_OFFSET_M)
    camera.position(placed, np.zeros(3), np.zeros(3))  # now it shows the camera sent
    users = np.array([0.5, -1.2, 0.9])
    assert camera.position(users, np.zeros(3), np.zeros(3)) == pytest.approx(users)

    view = ViewServer(_walking(ls), port=_free_port())
    try:
        tab = SimpleNamespace(client_id=7, camera=SimpleNamespace(position=np.full(3, 3.0), look_at=np.zeros(3)))
        view.server.get_clients = lambda: {7: tab}
        view._draw()  # listed, not yet connected
        assert tab.camera.position == pytest.approx(np.full(3, 3.0)) and 7 not in view._follow
        view._on_connect(tab)
        view._draw()
        assert tab.camera.position - tab.camera.look_at == pytest.approx(CAMERA_OFFSET_M)
    finally:
        view.stop()


def test_the_follow_camera_waits_for_a_busy_browser_to_show_each_move(monkeypatch):
    """A browser that renders in software on busy cores shows a move seconds late, and may report
    the position it last drew with the newest target (a canvas resize reports between its frames).
    The camera sends its next move only once the last is shown, or a second on: the moves do not
    pile up and the orbit stays. Sent at the draw rate, such reports fall out of what is remembered
    as sent, read as the user's, and each turns the orbit by the walk since."""
    from footfall.viewer import follow

    offset = np.array([-0.8, -1.0, 0.45])

    def walk() -> tuple[np.ndarray, int]:
        clock = _Clock()
        camera = FollowCamera(offset, clock)
        drawn = camera.place(np.zeros(3))
        shown, inbox, sends, target = (drawn, np.zeros(3)), [], 0, np.zeros(3)
        for frame in range(30 * 20):  # 20 s at 30 frames a second, walking 0.5 m/s
            clock.now_s += 1 / 30
            target = target + [0.5 / 30, 0.0, 0.0]
            position = camera.position(*shown, target)
            if position is not None:
                inbox.append((position, target))
                sends += 1
            if inbox and frame % 90 == 89:  # a frame drawn every 3 s: the newest move shown
                drawn, shown = inbox[-1][0], inbox[-1]
                inbox.clear()
            elif inbox:  # between frames: the position drawn with the newest target
                shown = (drawn, inbox[-1][1])
        return camera.orbit_m, sends

    orbit, sends = walk()
    assert orbit == pytest.approx(offset, abs=1e-9)
    assert sends <= 20 + 20 / 3 + 1  # one a second while waiting, one as each move is shown
    monkeypatch.setattr(follow, "RESEND_S", 0.0)  # a move every frame
    orbit, sends = walk()
    assert sends == 30 * 20 and np.linalg.norm(orbit - offset) > 0.5
