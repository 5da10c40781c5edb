"""Step-to-step stability of a planner reading on two walker models that land exactly on its targets.

Neither model is a trained policy (which balances with its ankles and its whole body); they
bracket what a reading asks of one:
- "lipm": a point-foot linear inverted pendulum at the CoM height, the swing foot placed on the
  target at the end of each step of T_d. Its speed follows where the foot lands relative to the
  CoM (Raibert's premise): a footstep that ignores the CoM lets the pendulum run away by e^(w T_d)
  per step.
- "kinematic": a body that moves with the steps it takes, its CoM midway between the two feet at
  every switch, so at the mean of the last two step lengths / T_d (what a policy that tracks
  footsteps and nothing else would do).

`walk` runs the planner's own `plan` (one code path with training and evaluation), batched over
step durations, on a robot's geometry (`Walker.of`); `step_contraction` reads off how fast a speed
error dies out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from footfall.planners.base import PlannerInput, StepPlanner
from footfall.robot.scaling import LENGTH
from footfall.robot.spec import RobotSpec

COM_HEIGHT_M = 0.43
"""BRUCE's CoM above its soles in its walking pose: the pendulum's length; another robot's is it
scaled as a length (robot/scaling.py)."""
GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class Walker:
    """The walker models' geometry, of one robot."""

    com_height_m: float
    width_m: float  # the feet's lateral separation
    hip_y_m: float  # each hip's lateral offset from the CoM

    @classmethod
    def of(cls, robot: RobotSpec) -> Walker:
        """The robot's: its CoM height scaled from BRUCE's, its feet's width, its hips from the model."""
        return cls(robot.scale(LENGTH, COM_HEIGHT_M), robot.steps.nominal_width_m, robot.hip_m[1][1])


def walk(planner: StepPlanner, model: str, step_duration_s: Tensor, cmd_vx_mps: float, walker: Walker,
         steps: int = 40, vx_error_mps: float = 0.05) -> Tensor:
    """Per-step mean forward velocity (N, steps) m/s, float64, for N step durations (N,) s, from the
    symmetric gait at the command with the base vx_error_mps too fast at the first step."""
    width_m, com_height_m, hip_y_m = walker.width_m, walker.com_height_m, walker.hip_y_m
    n = len(step_duration_s)
    t = step_duration_s.double()  # float64: the errors die out below float32's resolution
    w = math.sqrt(GRAVITY_MPS2 / com_height_m)
    ch, sh = torch.cosh(w * t), torch.sinh(w * t)
    length = cmd_vx_mps * t
    # The periodic LIPM gait: CoM -L/2 behind the new stance foot, +L/2 ahead at the next switch.
    r = torch.stack([-length / 2, torch.full((n,), width_m / 2, dtype=t.dtype)], -1)  # CoM - stance foot, right stance
    v = torch.stack([length / 2 * (1 + ch) * w / sh, width_m / 2 * (1 - ch) * w / sh], -1)
    if model == "kinematic":
        v = torch.stack([torch.full((n,), cmd_vx_mps, dtype=t.dtype), torch.zeros(n, dtype=t.dtype)], -1)
    v[:, 0] += vx_error_mps
    stance = torch.zeros(n, 2, dtype=t.dtype)
    com = stance + r
    swing_left = torch.ones(n, dtype=torch.bool)
    step_vel, prev_step_vel = v.clone(), v.clone()
    cmd = torch.tensor([[cmd_vx_mps, 0.0]], dtype=t.dtype).expand(n, 2)
    hip = torch.tensor([[0.0, -hip_y_m], [0.0, hip_y_m]], dtype=t.dtype)  # the CoM under the hips, right and left
    out = []
    zeros = torch.zeros(n, 1, dtype=t.dtype)
    for _ in range(steps):
        swing_hip = com + torch.where(swing_left.unsqueeze(-1), hip[1], hip[0])
        inp = PlannerInput(
            com_pos=torch.cat([com, zeros + com_height_m], -1), base_lin_vel=torch.cat([v, zeros], -1),
            stance_foot_pos=torch.cat([stance, zeros], -1), swing_is_left=swing_left, cmd_vel=cmd,
            heading=torch.zeros(n, dtype=t.dtype), step_duration_s=t, step_vel=step_vel, prev_step_vel=prev_step_vel,
            swing_hip_pos=torch.cat([swing_hip, zeros + com_height_m], -1))
        target = planner.plan(inp)[:, :2]
        if model == "lipm":
            r = com - stance
            new_com = stance + r * ch.unsqueeze(-1) + v * (sh / w).unsqueeze(-1)
            v = r * (w * sh).unsqueeze(-1) + v * ch.unsqueeze(-1)
        elif model == "kinematic":
            new_com = (stance + target) / 2
            v = (new_com - com) / t.unsqueeze(-1)
        else:
            raise ValueError(f"unknown walker model {model!r}; choose lipm or kinematic")
        prev_step_vel, step_vel = step_vel, (new_com - com) / t.unsqueeze(-1)
        com, stance, swing_left = new_com, target, ~swing_left
        out.append(step_vel[:, 0])
    return torch.stack(out, -1)


def step_contraction(step_vx: Tensor) -> Tensor:
    """(N,) per-step factor by which the change of speed from step to step (summed over two steps,
    as left and right steps may differ) shrinks over the second half of the walk: < 1 converges to
    a gait, > 1 runs away (inf or nan once the walk overflowed)."""
    diff = (step_vx[:, 1:] - step_vx[:, :-1]).abs()
    change = diff[:, 1:] + diff[:, :-1]
    k = change.shape[1]
    first, last = change[:, k // 2], change[:, -1]
    ratio = torch.where(first < 1e-12, torch.zeros_like(first), last / first.clamp(min=1e-12))  # settled: 0
    return ratio ** (1.0 / (k - 1 - k // 2))


def main() -> None:
    """`python -m footfall.planners.stability`: each LS reading on both walkers at 0.5 m/s."""
    from footfall.planners.ls import LinearStepPlanner, LSConfig
    from footfall.robot.spec import reference_robot

    bruce = reference_robot()
    t = torch.tensor([0.2, 0.25, 0.3, 0.4])
    print("reading (regulator)   walker      per-step contraction at T_d = 0.20 / 0.25 / 0.30 / 0.40 s   "
          "speed after 40 steps [m/s]")
    for reading, on in (("stance", False), ("stance", True), ("hip", True), ("com", True)):
        planner = LinearStepPlanner(LSConfig(regulator=on, regulator_reading=reading).for_robot(bruce))
        for model in ("lipm", "kinematic"):
            vx = walk(planner, model, t, 0.5, Walker.of(bruce))
            rho = " / ".join(f"{x:7.3g}" for x in step_contraction(vx).tolist())
            speed = " / ".join(f"{x:8.3g}" for x in vx[:, -2:].mean(-1).tolist())
            print(f"{reading + (' (on)' if on else ' (off)'):21s} {model:10s}  {rho}     {speed}")


if __name__ == "__main__":
    main()
