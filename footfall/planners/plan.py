"""Footstep plans: footsteps as the command, in one JSON format everywhere (docs/plans.md).

    {"robot": "bruce", "step_duration_s": 0.25,
     "footsteps": [{"foot": "right", "x": 0.09, "y": -0.07, "yaw": 0.0}, ...]}

A footstep is a sole point (the robot state's `foot_pos`), m, in the start frame: its origin the
midpoint of the two soles as the robot stands at its nominal pose, x along its initial heading, y to
its left; `yaw` (rad, default 0) is the foot's heading relative to the initial heading. Feet
alternate, right first. A footstep's `step_duration_s` is the duration of the swing that lands on it
(default: the plan's).

`PlanPlanner` walks a plan behind the StepPlanner interface. The gait clock starts in right stance
with the left foot swinging (FootstepController.reset), so swing 0 steps the left foot in place (the
plan's step_duration_s long), swing k >= 1 lands on footsteps[k - 1], and after the last footstep each
foot steps in place on its last foothold. The commands the policy observes follow the plan swing by
swing (`PlanPlanner.commands`, which `command_swing` sets at each touchdown): the swing's step
duration, the footstep's heading (a policy trained to turn: a yaw rate from the base's heading to
the footstep's), and the velocity from which the LS planner (ls.py; regulator and position hold off)
plans that footstep from the stance foot where it landed, in the footstep's heading frame

    v = (R(-yaw) (target - stance) - (0, s w_nominal)) / T_d,   s = +1 for a left footstep, -1 for a right one;

zero while it steps in place. `swing_commands` gives the same reading from the plan's own footsteps
(the stance foot where the plan puts it): what `check_feasible` holds to the trained ranges.

`check_feasible` refuses a plan the robot cannot walk in one line naming the footstep by its 0-based
index in the file, `footsteps[i]`. Each footstep is measured in the frame of the one before it, the
stance foot (for footsteps[0], the left sole where it starts), with the robot description's numbers:
- reach: at most l_max from its nominal foothold, w_nominal to its side of the stance foot;
- crossing: at least w_min to its own side of the stance foot;
- turn: the base turns to face the new footstep (its heading command), so the stance leg's hip yaw
  takes the whole turn of the step, which must lie in that joint's limits (robot/kinematics.py);
and, given a policy's command ranges, every step duration and every command lies in them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor

from footfall.errors import PlanError
from footfall.geometry import from_heading_frame, to_heading_frame, wrap_angle, yaw_of
from footfall.io import write_text_atomic

from .base import PlannerInput, StepPlanner

FEET = ("right", "left")
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "plans"
"""The example plans, BRUCE's, one file each (written by planners/plan_builder.py)."""
PLAN_KEYS = ("robot", "step_duration_s", "footsteps")
FOOTSTEP_KEYS = {"foot": "foot", "x": "x_m", "y": "y_m", "yaw": "yaw_rad", "step_duration_s": "step_duration_s"}
"""A footstep's JSON keys and its fields."""
_SLACK = 1e-9  # a plan exactly at a limit is feasible


@dataclass(frozen=True)
class Footstep:
    foot: str  # "right" or "left"
    x_m: float  # the sole point in the start frame
    y_m: float
    yaw_rad: float = 0.0  # the foot's heading relative to the initial heading
    step_duration_s: float | None = None  # the swing that lands here; None: the plan's


@dataclass(frozen=True)
class FootstepPlan:
    robot: str  # the robot description's name
    step_duration_s: float  # every swing's, unless its footstep gives its own
    footsteps: tuple[Footstep, ...]

    def swing_duration_s(self, i: int) -> float:
        """The duration of the swing onto footsteps[i]."""
        own = self.footsteps[i].step_duration_s
        return self.step_duration_s if own is None else own

    @property
    def duration_s(self) -> float:
        """From the start to the last footstep's touchdown: the first swing, in place, then one per footstep."""
        return self.step_duration_s + sum(self.swing_duration_s(i) for i in range(len(self.footsteps)))


# --- the file ----------------------------------------------------------------------------------

def shipped_plans() -> tuple[str, ...]:
    return tuple(sorted(p.stem for p in SHIPPED_DIR.glob("*.json")))


def resolve_plan(name_or_path: str | Path) -> Path:
    """A shipped plan's file by name (`stones`), or the path given."""
    shipped = SHIPPED_DIR / f"{name_or_path}.json"
    return shipped if "/" not in str(name_or_path) and shipped.is_file() else Path(name_or_path)


def load_plan(name_or_path: str | Path) -> FootstepPlan:
    """The plan in a file (or a shipped plan by name); PlanError names what is wrong with it."""
    path = resolve_plan(name_or_path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise PlanError(f"{path}: no such plan file (shipped plans: {', '.join(shipped_plans())})") from None
    except (OSError, UnicodeDecodeError) as err:
        raise PlanError(f"{path}: cannot read it ({type(err).__name__})") from None
    except ValueError as err:
        raise PlanError(f"{path}: not JSON ({err})") from None
    return plan_from_json(data, str(path))


def plan_from_json(data, source: str = "plan") -> FootstepPlan:
    """A plan from its JSON object; `source` names it in errors."""
    if not isinstance(data, dict):
        raise PlanError(f"{source}: expected a JSON object with {', '.join(PLAN_KEYS)}")
    _check_keys(data, PLAN_KEYS, ("robot", "step_duration_s", "footsteps"), source, "a plan")
    if not isinstance(data["robot"], str):
        raise PlanError(f"{source}: robot: expected a robot's name, got {data['robot']!r}")
    step_duration_s = _number(data["step_duration_s"], f"{source}: step_duration_s")
    rows = data["footsteps"]
    if not isinstance(rows, list) or not rows:
        raise PlanError(f"{source}: footsteps: expected a list of at least one footstep")
    footsteps = []
    for i, row in enumerate(rows):
        where = f"{source}: footsteps[{i}]"
        if not isinstance(row, dict):
            raise PlanError(f"{where}: expected an object with {', '.join(FOOTSTEP_KEYS)}")
        _check_keys(row, tuple(FOOTSTEP_KEYS), ("foot", "x", "y"), where, "a footstep")
        fields = {FOOTSTEP_KEYS[k]: v if k == "foot" else _number(v, f"{where}: {k}") for k, v in row.items()}
        footsteps.append(Footstep(**fields))
    plan = FootstepPlan(data["robot"], step_duration_s, tuple(footsteps))
    check_format(plan, source)
    return plan


def plan_to_json(plan: FootstepPlan) -> dict:
    rows = []
    for f in plan.footsteps:
        row = {"foot": f.foot, "x": f.x_m, "y": f.y_m, "yaw": f.yaw_rad}
        if f.step_duration_s is not None:
            row["step_duration_s"] = f.step_duration_s
        rows.append(row)
    return {"robot": plan.robot, "step_duration_s": plan.step_duration_s, "footsteps": rows}


def save_plan(plan: FootstepPlan, path: str | Path) -> Path:
    """The plan's JSON, one footstep a line."""
    data = plan_to_json(plan)
    head = json.dumps({k: data[k] for k in ("robot", "step_duration_s")})[:-1]
    rows = ",\n".join("  " + json.dumps(row) for row in data["footsteps"])
    return write_text_atomic(path, f'{head}, "footsteps": [\n{rows}\n]}}\n')


def _check_keys(row: dict, known: tuple[str, ...], required: tuple[str, ...], where: str, what: str) -> None:
    unknown = [k for k in row if k not in known]
    if unknown:
        raise PlanError(f"{where}: unknown key {unknown[0]!r}; {what} has {', '.join(known)}")
    missing = [k for k in required if k not in row]
    if missing:
        raise PlanError(f"{where}: no {missing[0]!r}")


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlanError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise PlanError(f"{where}: {value} is not a finite number")
    return float(value)


# --- what the robot and the policy can walk ------------------------------------------------------

def check_format(plan: FootstepPlan, source: str = "plan") -> None:
    """PlanError unless every number is finite, every duration positive and the feet alternate, right first."""
    if not math.isfinite(plan.step_duration_s) or plan.step_duration_s <= 0:
        raise PlanError(f"{source}: step_duration_s {plan.step_duration_s}: must be a finite number > 0")
    if not plan.footsteps:
        raise PlanError(f"{source}: footsteps: expected at least one footstep")
    for i, f in enumerate(plan.footsteps):
        where = f"{source}: footsteps[{i}]"
        if f.foot not in FEET:
            raise PlanError(f"{where}: foot {f.foot!r}: must be 'right' or 'left'")
        if f.foot != FEET[i % 2]:
            raise PlanError(f"{where}: a {f.foot} footstep where the {FEET[i % 2]} foot's is due: the feet "
                            f"alternate, right first")
        for key, value in (("x", f.x_m), ("y", f.y_m), ("yaw", f.yaw_rad), ("step_duration_s", f.step_duration_s)):
            if value is not None and not math.isfinite(value):
                raise PlanError(f"{where}: {key} {value} is not a finite number")
        if f.step_duration_s is not None and f.step_duration_s <= 0:
            raise PlanError(f"{where}: step_duration_s {f.step_duration_s:g}: must be > 0")


def check_feasible(plan: FootstepPlan, robot, ranges=None, source: str = "plan") -> None:
    """PlanError, naming the footstep, unless `robot` (a RobotSpec) can walk the plan (module
    docstring). With `ranges`, a policy's CommandRanges (controller.py) filled for the robot, every
    step duration and every command the plan gives must also be one the policy was trained for."""
    from footfall.robot.kinematics import foot_yaw_limits_rad  # reads the model: only when a plan is checked

    check_format(plan, source)
    if plan.robot != robot.name:
        raise PlanError(f"{source}: a plan for robot {plan.robot!r}, not {robot.name!r}")
    width, steps = robot.nominal_width_m, robot.steps
    yaw_limits = foot_yaw_limits_rad(robot)
    stance = (0.0, width / 2, 0.0)  # the left sole at the start
    for i, f in enumerate(plan.footsteps):
        where, other = f"{source}: footsteps[{i}] ({f.foot})", FEET[(i + 1) % 2]
        side = 1.0 if f.foot == "left" else -1.0
        dx, dy = _rotate(f.x_m - stance[0], f.y_m - stance[1], -stance[2])
        if side * dy < steps.min_width_m - _SLACK:
            raise PlanError(f"{where}: the feet cross: {side * dy:.3f} m to the {f.foot} of the {other} footstep "
                            f"in its frame, less than the robot's minimum width w_min = {steps.min_width_m:g} m")
        reach = math.hypot(dx, dy - side * width)
        if reach > steps.l_max_m + _SLACK:
            raise PlanError(f"{where}: {reach:.3f} m from its nominal foothold beside the {other} footstep, beyond "
                            f"the robot's reach l_max = {steps.l_max_m:g} m")
        turn = _wrap(f.yaw_rad - stance[2])
        lo, hi = yaw_limits[FEET.index(other)]  # the stance hip turns by -turn under the base
        if not lo - _SLACK <= -turn <= hi + _SLACK:
            raise PlanError(f"{where}: turns {turn:+.3f} rad from the {other} footstep, beyond the {other} hip "
                            f"yaw's limits [{-hi:g}, {-lo:g}] rad")
        stance = (f.x_m, f.y_m, f.yaw_rad)
    if ranges is not None:
        _check_commands(plan, width, ranges, source)


def _check_commands(plan: FootstepPlan, width: float, ranges, source: str) -> None:
    lo, hi = ranges.step_duration_s
    if not lo - _SLACK <= plan.step_duration_s <= hi + _SLACK:
        raise PlanError(f"{source}: step_duration_s {plan.step_duration_s:g} s is outside the policy's trained "
                        f"range [{lo:g}, {hi:g}] s")
    for i, (vx, vy, t_d, _, yaw_rate) in enumerate(swing_commands(plan, width)[1:-1]):
        where = f"{source}: footsteps[{i}] ({plan.footsteps[i].foot})"
        if not lo - _SLACK <= t_d <= hi + _SLACK:
            raise PlanError(f"{where}: step_duration_s {t_d:g} s is outside the policy's trained range "
                            f"[{lo:g}, {hi:g}] s")
        for name, v, (v_lo, v_hi) in (("v_x", vx, ranges.vx_mps), ("v_y", vy, ranges.vy_mps)):
            if not v_lo - _SLACK <= v <= v_hi + _SLACK:
                raise PlanError(f"{where}: its step needs {name} = {v:.3f} m/s (the LS reading, docs/plans.md), "
                                f"outside the policy's trained range [{v_lo:g}, {v_hi:g}] m/s")
        w_lo, w_hi = ranges.yaw_rate_radps or (0.0, 0.0)
        if ranges.turning and not w_lo - _SLACK <= yaw_rate <= w_hi + _SLACK:
            raise PlanError(f"{where}: its turn needs a yaw rate of {yaw_rate:.3f} rad/s, outside the policy's "
                            f"trained range [{w_lo:g}, {w_hi:g}] rad/s")


def _rotate(x: float, y: float, yaw: float) -> tuple[float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    return c * x - s * y, s * x + c * y


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# --- walking it --------------------------------------------------------------------------------

def swing_commands(plan: FootstepPlan, nominal_width_m: float) -> list[tuple[float, float, float, float, float]]:
    """(v_x m/s, v_y m/s, T_d s, heading rad relative to the initial one at touchdown, yaw rate rad/s)
    of each swing: swing 0 (the left foot in place), swing i + 1 onto footsteps[i] (the LS reading,
    module docstring; the yaw rate turns the heading from the stance foot's to the footstep's over
    T_d), and last the steps in place after the plan."""
    rows = [(0.0, 0.0, plan.step_duration_s, 0.0, 0.0)]
    stance = (0.0, nominal_width_m / 2, 0.0)
    for i, f in enumerate(plan.footsteps):
        t_d, side = plan.swing_duration_s(i), 1.0 if f.foot == "left" else -1.0
        dx, dy = _rotate(f.x_m - stance[0], f.y_m - stance[1], -f.yaw_rad)
        rows.append((dx / t_d, (dy - side * nominal_width_m) / t_d, t_d, f.yaw_rad,
                     _wrap(f.yaw_rad - stance[2]) / t_d))
        stance = (f.x_m, f.y_m, f.yaw_rad)
    return rows + [(0.0, 0.0, rows[-1][2], rows[-1][3], 0.0)]


def start_commands(plan: FootstepPlan, num_envs: int) -> tuple[Tensor, Tensor]:
    """The first swing's (v_x, v_y) (N, 2) m/s and T_d (N,) s: a rollout's commands at the start."""
    return torch.zeros(num_envs, 2), torch.full((num_envs,), plan.step_duration_s)


class PlanPlanner(StepPlanner):
    """A plan's footsteps in order, for N robots, each walking it from where it stands at its reset:
    its right sole plus half the nominal width to its left is the start frame's origin, and the
    heading commanded then is its initial heading."""

    name = "plan"
    reading = "a footstep plan's footsteps in order"

    def __init__(self, plan: FootstepPlan, robot, num_envs: int, device: str | torch.device = "cpu",
                 yaw_rate_radps: tuple[float, float] | None = None):
        """yaw_rate_radps: the trained yaw-rate range of a policy trained to turn; each turn is then
        commanded as a yaw rate within it (`commands`). None: the heading command is the footstep's
        from its liftoff."""
        check_feasible(plan, robot)
        self.footstep_plan = plan
        self.yaw_rate_radps = yaw_rate_radps if yaw_rate_radps and any(yaw_rate_radps) else None
        self.half_width_m = robot.nominal_width_m / 2
        start_left = (0.0, self.half_width_m, 0.0)
        steps = [(f.x_m, f.y_m, f.yaw_rad) for f in plan.footsteps]
        last = {f.foot: (f.x_m, f.y_m, f.yaw_rad) for f in plan.footsteps}  # each foot's last
        f64 = dict(dtype=torch.float64, device=device)  # the plan's numbers as written
        self._footholds = torch.tensor([start_left, *steps], **f64)  # swing k's, start frame
        self._final = torch.tensor([last["right"], last.get("left", start_left)], **f64)  # [RIGHT, LEFT]
        self._commands = torch.tensor(swing_commands(plan, robot.nominal_width_m), **f64)
        # the side of swing k's footstep (+1 left, -1 right): swing 0 the left foot in place
        self._side = torch.tensor([1.0] + [1.0 if f.foot == "left" else -1.0 for f in plan.footsteps], **f64)
        self.origin_xy = torch.zeros(num_envs, 2, **f64)  # each robot's start frame, world
        self.start_yaw = torch.zeros(num_envs, **f64)

    @property
    def turning(self) -> bool:
        return self.yaw_rate_radps is not None

    def plan(self, inp: PlannerInput) -> Tensor:
        ids, k = inp.env_ids, inp.steps_taken
        if ids is None or k is None:
            raise ValueError("PlanPlanner needs the rows' env_ids and steps_taken (FootstepController gives them)")
        first = k == 0
        if first.any():  # at the reset, standing, the right foot in stance: the start frame
            yaw = inp.heading[first].to(torch.float64)
            half = torch.stack([torch.zeros_like(yaw), torch.full_like(yaw, self.half_width_m)], -1)
            right = inp.stance_foot_pos[first, :2].to(torch.float64)
            self.origin_xy[ids[first]] = right + from_heading_frame(half, yaw)
            self.start_yaw[ids[first]] = yaw
        count = len(self.footstep_plan.footsteps)
        local = self._footholds[k.clamp(max=count)]
        local = torch.where((k > count).unsqueeze(-1), self._final[inp.swing_is_left.long()], local)
        yaw0 = self.start_yaw[ids]
        xy = self.origin_xy[ids] + from_heading_frame(local[:, :2].contiguous(), yaw0)
        return torch.cat([xy, (yaw0 + local[:, 2]).unsqueeze(-1)], -1).to(inp.stance_foot_pos.dtype)

    def commands(self, env_ids: Tensor, steps_taken: Tensor, stance_xy: Tensor,
                 base_yaw: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """The commands of each robot's swing that starts now, its steps_taken (M,) the touchdowns so
        far, from where the robot is: the stance foot's sole point (M, 2) m and the base's yaw (M,)
        rad, world. (v_x, v_y) (M, 2) m/s is the LS reading (module docstring) of the footstep from
        the stance foot where it landed, in the footstep's heading frame, as LS plans from the
        stance foot in training (zero while stepping in place); T_d (M,) s; the heading (M,) rad,
        world, now, and the yaw rate (M,) rad/s, as FootstepController.set_command takes them.
        Turning, the heading starts at the base's and turns to the footstep's by touchdown, at a yaw
        rate within the trained range: a turn the robot lagged on is caught up; without turning it
        is the footstep's from liftoff."""
        count = len(self.footstep_plan.footsteps)
        k = steps_taken.clamp(max=len(self._commands) - 1)
        row = self._commands[k]
        t_d, yaw = row[:, 2], self.start_yaw[env_ids] + row[:, 3]
        target = self.origin_xy[env_ids] + from_heading_frame(self._footholds[steps_taken.clamp(max=count), :2],
                                                              self.start_yaw[env_ids])
        step = to_heading_frame(target - stance_xy.to(torch.float64), yaw)
        vel = (step - torch.stack([torch.zeros_like(t_d), self._side[k.clamp(max=count)] * 2 * self.half_width_m],
                                  -1)) / t_d.unsqueeze(-1)
        walking = (steps_taken >= 1) & (steps_taken <= count)
        vel = torch.where(walking.unsqueeze(-1), vel, torch.zeros_like(vel))
        if self.turning:
            base_yaw = base_yaw.to(torch.float64)
            lo, hi = self.yaw_rate_radps
            yaw_rate = wrap_angle(yaw - base_yaw) / t_d
            return vel.float(), t_d.float(), base_yaw.float(), yaw_rate.clamp(lo, hi).float()
        return vel.float(), t_d.float(), yaw.float(), torch.zeros_like(t_d).float()


def command_swing(planner, ctrl, ids: Tensor, state) -> None:
    """At a touchdown of robots ids, the plan's commands for the swing that starts (`PlanPlanner.commands`,
    or a planner that forwards to it), set on the controller `ctrl` from the robot state `state`."""
    stance = ctrl.stance_foot[ids]
    ctrl.set_command(ids, *planner.commands(ids, ctrl.steps_taken[ids], state.foot_pos[ids, stance, :2],
                                            yaw_of(state.base_quat[ids])))
