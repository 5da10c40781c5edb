"""Footstep plans: the file format, what is refused (one line naming the footstep, exit status 2,
nothing written), the planner's footsteps and commands as tensors, and the shipped LS policy
walking a plan in MuJoCo."""

import json
import math

import numpy as np
import pytest
import torch

from footfall.cli import main
from footfall.controller.controller import CommandRanges
from footfall.controller.policy import load_policy
from footfall.errors import PlanError
from footfall.planners import LinearStepPlanner, LSConfig, PlannerInput
from footfall.planners import plan_builder
from footfall.planners.plan import (Footstep, FootstepPlan, PlanPlanner, check_feasible, load_plan, plan_to_json,
                                    save_plan, swing_commands)
from footfall.policies import resolve
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
RANGES = CommandRanges().for_robot(BRUCE)  # the shipped ls policy's
LS_POLICY = load_policy(resolve("ls"))


def _with_duration(plan, i, step_duration_s):
    steps = list(plan.footsteps)
    steps[i] = Footstep(steps[i].foot, steps[i].x_m, steps[i].y_m, steps[i].yaw_rad, step_duration_s)
    return FootstepPlan(plan.robot, plan.step_duration_s, tuple(steps))


def _write(tmp_path, data, name="plan.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


# --- the format ----------------------------------------------------------------------------------

def test_a_plan_round_trips_through_its_file(tmp_path):
    plan = _with_duration(plan_builder.arc(BRUCE, 0.6, math.pi / 2), 3, 0.3)
    path = save_plan(plan, tmp_path / "arc.json")
    assert load_plan(path) == plan
    assert json.loads(path.read_text()) == plan_to_json(plan)
    assert json.loads(path.read_text())["footsteps"][3]["step_duration_s"] == 0.3
    assert "step_duration_s" not in json.loads(path.read_text())["footsteps"][2]  # the plan's, left out


def test_yaw_and_step_duration_are_optional_in_a_footstep(tmp_path):
    path = _write(tmp_path, {"robot": "bruce", "step_duration_s": 0.3,
                             "footsteps": [{"foot": "right", "x": 0.1, "y": -0.07}]})
    plan = load_plan(path)
    assert plan.footsteps == (Footstep("right", 0.1, -0.07, 0.0, None),)
    assert plan.duration_s == pytest.approx(0.6)  # the first swing, in place, and one onto the footstep


def test_the_shipped_plans_are_the_builders():
    """footfall/plans/*.json are what `python -m footfall.planners.plan_builder` writes."""
    for name, build in plan_builder.EXAMPLES.items():
        assert load_plan(name) == build(BRUCE), name


def _midpoints(plan):
    f = plan.footsteps
    return [((a.x_m + b.x_m) / 2, (a.y_m + b.y_m) / 2, b.yaw_rad) for a, b in zip(f, f[1:])]


def test_the_builders_walk_where_they_say_and_the_ls_policy_may_walk_them():
    arc = plan_builder.arc(BRUCE, 0.6, math.pi / 2)
    assert _midpoints(arc)[-1] == pytest.approx((0.6, 0.6, math.pi / 2), abs=1e-3)
    turn = plan_builder.turn_in_place(BRUCE, math.pi)
    assert len(turn.footsteps) == 10 and _midpoints(turn)[-1] == pytest.approx((0.0, 0.0, math.pi), abs=1e-3)
    goal = plan_builder.to_goal(BRUCE, 1.2, -1.6, math.pi / 2)  # 2 m away
    assert _midpoints(goal)[-1] == pytest.approx((1.2, -1.6, math.pi / 2), abs=1e-3)
    stones = plan_builder.stones(BRUCE, 2.0)
    x = [f.x_m for f in stones.footsteps[:-1]]
    assert 0.05 - 1e-4 <= min(np.diff([0.0] + x)) and max(np.diff([0.0] + x)) <= 0.17 + 1e-4
    centre = [f.y_m + (0.07 if f.foot == "right" else -0.07) for f in stones.footsteps]
    assert max(map(abs, centre)) <= 0.03 + 1e-4 and np.std(np.diff(x)) > 0.02  # irregular, wandering
    for plan in (arc, turn, goal, stones, plan_builder.straight(BRUCE, 1.0)):
        check_feasible(plan, BRUCE, RANGES)
        a, b = plan.footsteps[-2:]  # it stops with the feet side by side
        side = 0.14 if b.foot == "left" else -0.14
        assert a.yaw_rad == b.yaw_rad and _rotate((b.x_m - a.x_m, b.y_m - a.y_m), -b.yaw_rad) == pytest.approx(
            (0.0, side), abs=1e-3)


# --- what is refused ---------------------------------------------------------------------------

STRAIGHT = plan_to_json(plan_builder.straight(BRUCE, 0.5))


def _changed(change):
    data = json.loads(json.dumps(STRAIGHT))
    change(data)
    return data


def _footstep(i, **values):
    return lambda d: d["footsteps"][i].update(values)


# (the plan's JSON, text the one line holds)
REFUSED = [
    (_changed(_footstep(2, x=0.6)), "footsteps[2] (right): 0.350 m from its nominal foothold beside the left "
                                    "footstep, beyond the robot's reach l_max = 0.3 m"),
    (_changed(_footstep(1, y=-0.05)), "footsteps[1] (left): the feet cross: 0.020 m to the left of the right "
                                      "footstep in its frame, less than the robot's minimum width w_min = 0.04 m"),
    (_changed(_footstep(1, yaw=1.7)), "footsteps[1] (left): turns +1.700 rad from the right footstep, beyond the "
                                      "right hip yaw's limits"),
    (_changed(_footstep(0, foot="left")), "footsteps[0]: a left footstep where the right foot's is due"),
    (_changed(_footstep(3, foot="right")), "footsteps[3]: a right footstep where the left foot's is due"),
    (_changed(_footstep(2, x=float("nan"))), "footsteps[2]: x: nan is not a finite number"),
    (_changed(_footstep(1, yaw=float("inf"))), "footsteps[1]: yaw: inf is not a finite number"),
    (_changed(_footstep(1, z=0.0)), "footsteps[1]: unknown key 'z'"),
    (_changed(lambda d: d.update(speed=1.0)), "unknown key 'speed'"),
    (_changed(lambda d: d["footsteps"][0].pop("y")), "footsteps[0]: no 'y'"),
    (_changed(_footstep(2, x="far")), "footsteps[2]: x: expected a number, got 'far'"),
    (_changed(lambda d: d.update(robot="berkeley_humanoid")), "a plan for robot 'berkeley_humanoid', not 'bruce'"),
    (_changed(_footstep(2, step_duration_s=0.5)), "footsteps[2] (right): step_duration_s 0.5 s is outside the "
                                                  "policy's trained range [0.2, 0.4] s"),
    (_changed(lambda d: d.update(step_duration_s=0.1)), "step_duration_s 0.1 s is outside the policy's trained range"),
    (_changed(_footstep(0, x=0.29)), "footsteps[0] (right): its step needs v_x = 1.160 m/s"),
    (_changed(lambda d: d.update(footsteps=[])), "footsteps: expected a list of at least one footstep"),
]


def _refusal(path) -> str:
    with pytest.raises(PlanError) as err:
        check_feasible(load_plan(path), BRUCE, RANGES, source=str(path))
    return str(err.value)


@pytest.mark.parametrize("data, expected", REFUSED, ids=[e[:40] for _, e in REFUSED])
def test_an_infeasible_plan_is_one_line_that_names_the_footstep(tmp_path, data, expected):
    path = _write(tmp_path, data)
    text = _refusal(path)
    assert expected in text and "\n" not in text and str(path) in text


def test_the_plan_as_built_passes_and_a_file_that_is_no_plan_is_one_line(tmp_path):
    check_feasible(load_plan(_write(tmp_path, STRAIGHT)), BRUCE, RANGES)
    (tmp_path / "broken.json").write_text('{"robot": "bruce", ')
    for path, expected in ((tmp_path / "broken.json", "not JSON"), (tmp_path / "none.json", "no such plan file"),
                           (_write(tmp_path, [1, 2], "list.json"), "expected a JSON object")):
        with pytest.raises(PlanError, match=expected) as err:
            load_plan(path)
        assert "\n" not in str(err.value)


@pytest.mark.parametrize("command", ["eval", "play"])
@pytest.mark.parametrize("data, expected", REFUSED + [(None, "no such plan file")],
                         ids=[e[:40] for _, e in REFUSED] + ["missing"])
def test_the_commands_refuse_an_infeasible_plan_with_exit_2_and_write_nothing(tmp_path, capsys, no_simulator,
                                                                               command, data, expected):
    path, out = _write(tmp_path, data) if data is not None else tmp_path / "none.json", tmp_path / "out"
    argv = {"eval": ["eval", "plan", "--policy", "ls", "--sim", "mujoco", "--plan", str(path), "--out", str(out)],
            "play": ["play", "--policy", "ls", "--sim", "mujoco", "--plan", str(path), "--gif", str(out / "w.gif")]}
    assert main(argv[command]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_play_takes_its_commands_from_the_plan_alone(capsys, no_simulator):
    assert main(["play", "--plan", "straight", "--vx", "0.3"]) == 2
    assert "the plan gives the commands; leave out --vx" in capsys.readouterr().err


# --- the planner as tensors --------------------------------------------------------------------

def _rotate(xy, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * xy[0] - s * xy[1], s * xy[0] + c * xy[1])


def _world(start, foothold):
    """A start-frame foothold (x, y, yaw) in the world of a robot standing at start (x, y, yaw)."""
    dx, dy = _rotate(foothold[:2], start[2])
    return (start[0] + dx, start[1] + dy, start[2] + foothold[2])


def _inputs(swing_left: bool, k: int, ids, stance, heading, commands=None) -> PlannerInput:
    n = len(ids)
    z2, z3 = torch.zeros(n, 2, dtype=torch.float64), torch.zeros(n, 3, dtype=torch.float64)
    vel, t_d, heading, yaw_rate = commands if commands is not None else (z2, torch.full((n,), 0.25), heading, None)
    stance3 = torch.cat([torch.tensor(stance, dtype=torch.float64), torch.zeros(n, 1, dtype=torch.float64)], -1)
    return PlannerInput(com_pos=z3, base_lin_vel=z3, stance_foot_pos=stance3,
                        swing_is_left=torch.full((n,), swing_left), cmd_vel=vel.double(), heading=heading.double(),
                        step_duration_s=t_d.double(), step_vel=z2, prev_step_vel=z2,
                        env_ids=torch.tensor(ids), steps_taken=torch.full((n,), k),
                        yaw_rate=None if yaw_rate is None else yaw_rate.double())


def test_the_planner_gives_the_plans_footsteps_in_world_frame_in_order_then_the_last_footholds():
    """Two robots, one at the origin, one moved and turned; the second plans alone at one step
    (its rows are found by its env id)."""
    plan = plan_builder.arc(BRUCE, 0.6, math.pi / 2)
    starts = [(0.0, 0.0, 0.0), (1.0, -2.0, 0.7)]  # the soles' midpoint and the heading at the start
    planner = PlanPlanner(plan, BRUCE, 2)
    right0 = [_world(s, (0.0, -0.07, 0.0))[:2] for s in starts]
    out = planner.plan(_inputs(True, 0, [0, 1], right0, torch.tensor([s[2] for s in starts])))
    expected = [_world(s, (0.0, 0.07, 0.0)) for s in starts]  # swing 0: the left foot in place
    np.testing.assert_allclose(out.numpy(), expected, atol=1e-9)
    footholds = [(f.x_m, f.y_m, f.yaw_rad) for f in plan.footsteps]
    last = {"right": footholds[-2], "left": footholds[-1]} if plan.footsteps[-1].foot == "left" else {
        "left": footholds[-2], "right": footholds[-1]}
    for k in range(1, len(footholds) + 4):
        swing_left = k % 2 == 0
        target = footholds[k - 1] if k <= len(footholds) else last["left" if swing_left else "right"]
        ids = [1] if k == 3 else [0, 1]
        out = planner.plan(_inputs(swing_left, k, ids, [(9.0, 9.0)] * len(ids), torch.zeros(len(ids))))
        np.testing.assert_allclose(out.numpy(), [_world(starts[i], target) for i in ids], atol=1e-9)
        if k <= len(footholds):
            assert plan.footsteps[k - 1].foot == ("left" if swing_left else "right")


@pytest.mark.parametrize("plan", [_with_duration(plan_builder.stones(BRUCE, 1.0), 4, 0.35),
                                  plan_builder.to_goal(BRUCE, 0.8, 0.5, 1.0)], ids=["stones", "to_goal"])
@pytest.mark.parametrize("turning", [False, True], ids=["heading", "yaw_rate"])
def test_the_commands_reproduce_each_footstep_through_the_ls_reading(plan, turning):
    """The LS planner (regulator and hold off), given a swing's commands and the stance foot where
    the plan put it, plans the same footstep; the first swing and the steps after the plan are
    commanded zero velocity."""
    check_feasible(plan, BRUCE, RANGES)
    start = (0.3, -0.2, -0.4)
    planner = PlanPlanner(plan, BRUCE, 1, yaw_rate_radps=(-1.5, 1.5) if turning else None)
    ls = LinearStepPlanner(LSConfig(regulator=False, hold_position=False).for_robot(BRUCE))
    stance = planner.plan(_inputs(True, 0, [0], [_world(start, (0.0, -0.07, 0.0))[:2]], torch.tensor([start[2]])))
    vel, t_d, heading, _ = planner.commands(torch.tensor([0]), torch.tensor([0]), stance[:, :2], stance[:, 2])
    assert vel.abs().max() == 0 and float(t_d) == pytest.approx(plan.step_duration_s)
    for k in range(1, len(plan.footsteps) + 1):
        swing_left = k % 2 == 0
        # the stance foot and the base where the plan put them
        commands = planner.commands(torch.tensor([0]), torch.tensor([k]), stance[:, :2], stance[:, 2])
        assert float(commands[1]) == pytest.approx(plan.swing_duration_s(k - 1))
        target = planner.plan(_inputs(swing_left, k, [0], [(0.0, 0.0)], torch.zeros(1)))
        by_ls = ls.plan(_inputs(swing_left, k, [0], stance[:, :2].tolist(), None, commands))
        np.testing.assert_allclose(by_ls.numpy(), target.numpy(), atol=2e-6)
        stance = target
    vel, _, _, _ = planner.commands(torch.tensor([0]), torch.tensor([len(plan.footsteps) + 1]), stance[:, :2],
                                    stance[:, 2])
    assert vel.abs().max() == 0


def test_the_commands_start_from_where_the_stance_foot_landed_and_catch_up_a_lagging_turn():
    """A stance foot 3 cm short of its footstep: the next swing's v_x is 0.03 / T_d larger, as LS
    plans from the stance foot; a base 0.1 rad behind the stance footstep's heading: the yaw rate
    turns it to the next footstep's heading by touchdown, within the trained range."""
    plan = plan_builder.turn_in_place(BRUCE, math.pi / 2, footsteps=10)  # 10 deg a footstep: 0.7 rad/s
    planner = PlanPlanner(plan, BRUCE, 1, yaw_rate_radps=(-1.5, 1.5))
    planner.plan(_inputs(True, 0, [0], [(0.0, -0.07)], torch.zeros(1)))  # the start frame
    first = planner.plan(_inputs(False, 1, [0], [(0.0, 0.0)], torch.zeros(1)))  # footsteps[0], the right foot
    ids, k = torch.tensor([0]), torch.tensor([2])  # the swing onto footsteps[1], the right foot in stance
    planned = planner.commands(ids, k, first[:, :2], first[:, 2])
    heading_frame = torch.tensor([[math.cos(first[0, 2]), math.sin(first[0, 2])]], dtype=torch.float64)
    short = planner.commands(ids, k, first[:, :2] - 0.03 * heading_frame, first[:, 2])
    # footsteps[1]'s heading frame is turned by a step more, hence the cosine
    turn = plan.footsteps[1].yaw_rad - plan.footsteps[0].yaw_rad
    assert float(short[0][0, 0] - planned[0][0, 0]) == pytest.approx(0.03 * math.cos(turn) / 0.25, abs=1e-6)
    lagging = planner.commands(ids, k, first[:, :2], first[:, 2] - 0.1)
    assert float(lagging[2]) == pytest.approx(float(first[0, 2]) - 0.1, abs=1e-6)  # from the base's heading
    assert float(lagging[3]) == pytest.approx(float(planned[3]) + 0.1 / 0.25, abs=1e-5)
    assert float(planner.commands(ids, k, first[:, :2], first[:, 2] - 1.0)[3]) == pytest.approx(1.5)  # the range's


def test_the_commands_are_the_ls_reading_of_a_regular_straight_plan():
    rows = swing_commands(plan_builder.straight(BRUCE, 1.0), BRUCE.nominal_width_m)
    assert rows[0] == (0.0, 0.0, 0.25, 0.0, 0.0) and rows[-1][:2] == (0.0, 0.0)
    np.testing.assert_allclose([r[:2] for r in rows[1:-2]], [[0.5, 0.0]] * (len(rows) - 3), atol=1e-9)
    assert rows[-2][:2] == pytest.approx((0.0, 0.0), abs=1e-9)  # the last footstep beside the one before


# --- walking a plan -------------------------------------------------------------------------------

def test_the_ls_policy_lands_each_footstep_of_a_straight_plan_in_mujoco(tmp_path):
    """Measured on 1 m of 12.5 cm steps: mean 2.1 cm, largest 4.5 cm (the first step, from
    standing). The wrong foot is 14 cm off, a start frame at the base instead of between the soles
    4 cm; `footfall eval plan` reports the same walk."""
    from footfall.controller.loop import ControlLoop
    from footfall.evaluation.rollout import make_controller, make_sim, stand, walk_plan
    from footfall.experiments import plan as plan_experiment
    from footfall.experiments.run import run_experiment

    plan = plan_builder.straight(BRUCE, 1.0)
    sim = make_sim("mujoco", 1, LS_POLICY)
    stand(ControlLoop(sim, make_controller(LS_POLICY, 1, sim)))
    origin = sim.state().foot_pos[0, :, :2].mean(0).numpy()  # the soles' midpoint, standing
    log = walk_plan(LS_POLICY, sim, plan, stop_s=0.5)
    assert not log.fell[0]
    td = np.array(log.touchdowns[0][1:len(plan.footsteps) + 1])
    truth = origin + np.array([(f.x_m, f.y_m) for f in plan.footsteps])
    np.testing.assert_allclose(td[:, 3:5], truth, atol=1e-5)  # the targets the controller tracked
    assert td[:, 0].tolist() == [0, 1] * (len(plan.footsteps) // 2) + [0] * (len(plan.footsteps) % 2)
    error = np.linalg.norm(td[:, 1:3] - truth, axis=1)
    assert error.mean() < 0.03 and error.max() < 0.07, error.round(3)

    path = save_plan(plan, tmp_path / "straight.json")
    run_experiment("plan", "ls", "mujoco", plan_experiment.Config(plan=str(path), stop_s=0.5), tmp_path,
                   show_progress=False)
    s = json.loads((tmp_path / "plan.json").read_text())["summary"]
    assert not s["fell"] and s["steps"] == s["plan_footsteps"] == len(s["footsteps"]) == len(plan.footsteps)
    assert s["placement_error_mean_m"] == pytest.approx(error.mean(), abs=1e-4)
    assert s["placement_error_max_m"] == pytest.approx(error.max(), abs=1e-4)
    assert 0 <= s["heading_error_mean_rad"] <= s["heading_error_max_rad"] < 0.5


def test_each_swing_takes_its_footsteps_step_duration():
    """The gait clock's T_d changes at each touchdown: a touchdown at most a control period from
    where the plan's durations put it."""
    from footfall.evaluation.rollout import make_sim, walk_plan

    plan = _with_duration(_with_duration(plan_builder.straight(BRUCE, 0.5), 1, 0.35), 2, 0.2)
    taken = []  # steps finished after each control period
    walk_plan(LS_POLICY, make_sim("mujoco", 1, LS_POLICY), plan, stop_s=0.3,
              on_step=lambda k, state, ctrl: taken.append(int(ctrl.steps_taken[0])))
    touchdown_s = [0.02 * (k + 1) for k, n in enumerate(taken) if n > (taken[k - 1] if k else 0)]
    swings_s = [plan.step_duration_s] + [plan.swing_duration_s(i) for i in range(len(plan.footsteps))]
    np.testing.assert_allclose(np.diff([0.0] + touchdown_s)[:len(swings_s)], swings_s, atol=0.021)
