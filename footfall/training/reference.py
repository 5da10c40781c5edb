"""docs/task.md, written from the code: the walking task and its training defaults in one place.

`python -m footfall.training.reference > docs/task.md` writes it again; tests/test_task_reference.py
fails when the committed file is not what the code gives. Every figure below is read from the
configs, the observation layout, the reward terms and the robot description; the words beside
them (frames, formulas) are kept here, keyed by name, and the test fails when a term is added
without its words.
"""

from __future__ import annotations

from footfall.controller.observations import obs_dim, terms
from footfall.planners import PLANNERS
from footfall.robot.spec import RobotSpec, load_robot
from footfall.sim.backends import PYBULLET_TIMESTEP_S
from footfall.task import rewards as R
from footfall.task.config import TaskConfig
from footfall.training.ppo_config import PPOConfig

# Table 1 of the paper (its reward weights), to stand beside the code's.
PAPER_TABLE_1 = {
    "joint_torques": 1e-4, "joint_torque_limits": 0.01, "joint_velocity": 1e-3, "joint_limits": 10.0,
    "action_smoothness_1": 0.1, "action_smoothness_2": 0.005, "base_roll_pitch_velocity": 0.01,
    "base_height": 3.0, "base_tilting": 1.0, "base_heading": 3.0, "velocity_tracking": 4.0,
    "hip_joint_regularization": 1.0, "contact_schedule": 9.0,
}

# Each observation term: what it is, its frame and its units.
OBSERVATION = {
    "base_height": ("the base's height z", "world", "m"),
    "base_lin_vel_world": ("the base's linear velocity (x, y, z)", "world", "m/s"),
    "base_heading": ("the base's yaw", "world", "rad"),
    "base_ang_vel": ("the base's angular velocity (x, y, z)", "base", "rad/s"),
    "projected_gravity": ("the unit gravity vector", "base", "-"),
    "right_foot": ("the right sole point less the base position (x, y, z); its yaw less the base's", "base", "m, rad"),
    "left_foot": ("the left sole point, as the right", "base", "m, rad"),
    "right_step_target": ("the right foot's target on the ground (x, y, 0) less the base; its heading less "
                          "the base's yaw", "base", "m, rad"),
    "left_step_target": ("the left foot's target, as the right", "base", "m, rad"),
    "velocity_command": ("the commanded (v_x, v_y) and yaw rate omega (0 without turning)", "world", "m/s, rad/s"),
    "step_duration_command": ("the commanded step duration T_d", "-", "s"),
    "phase_sin_cos": ("sin and cos of 2 pi phi, phi the gait phase in [0, 1)", "-", "-"),
    "joint_pos": ("joint angles, policy order", "joint", "rad"),
    "joint_vel": ("joint velocities, policy order", "joint", "rad/s"),
}

# Each reward term's formula; p is the task's RewardParams, a the policy's action, s the action
# scale, tau the joint torques, q the joint angles, sigma the kernels' width.
REWARD_FORMULAS = {
    "joint_torques": lambda p: "-sum tau^2",
    "joint_torque_limits": lambda p: f"-sum max(abs(tau) - {p.torque_soft_limit:g} tau_max, 0)",
    "joint_velocity": lambda p: "-sum qdot^2",
    "joint_limits": lambda p: f"-sum max(abs(q - q_mid) - {p.joint_soft_limit:g} q_half_range, 0)",
    "action_smoothness_1": lambda p: f"-sum (s (a_t - a_t-1))^2 / ({p.smoothness_period_s:g} s)^2",
    "action_smoothness_2": lambda p: f"-sum (s (a_t - 2 a_t-1 + a_t-2))^2 / ({p.smoothness_period_s:g} s)^2",
    "base_roll_pitch_velocity": lambda p: "-(omega_x^2 + omega_y^2), base frame",
    "base_height": lambda p: f"exp(-(z_target - z)^2 / sigma), z_target {p.base_height_target_m:g} m",
    "base_tilting": lambda p: f"exp(-(abs(g_xy) / {p.tilt_scale:g})^2 / sigma)",
    "base_heading": lambda p: (f"exp(-(abs(heading_cmd - yaw) / {p.heading_error_scale_rad:.4g} rad) / sigma)"
                               + (" (pi / 2)" if abs(p.heading_error_scale_rad - 1.5708) < 1e-4 else "")),
    "velocity_tracking": lambda p: (f"sum over x, y of exp(-(e / ({p.velocity_error_scale_mps:g} m/s + "
                                    f"abs(v_cmd)))^2 / sigma), world frame"),
    "hip_joint_regularization": lambda p: "mean over the mirror-negated joints (hip yaw, roll) of exp(-q^2 / sigma)",
    "contact_schedule": lambda p: (f"(c_R - c_L) sin(2 pi phi) / sqrt(sin^2 + {p.contact_phase_smoothing:g}^2) "
                                   f"{p.contact_peak:g} exp(-(d / {p.footstep_error_scale_m:g} m) / sigma), d the "
                                   f"stance sole's distance to its target"),
}


def _g(x) -> str:
    if isinstance(x, tuple):
        return ", ".join(_g(v) for v in x)
    return f"{x:g}" if isinstance(x, float) else str(x)


def _range(pair) -> str:
    return f"[{_g(pair[0])}, {_g(pair[1])}]"


def _groups(robot: RobotSpec, rows: dict[str, tuple]) -> list[tuple[str, dict[str, float]]]:
    """Joints with the same values in every row, as (joint names, {row: value}), in policy order."""
    out: list[tuple[list[str], dict]] = []
    for k, name in enumerate(robot.joint_names):
        values = {row: v[k] for row, v in rows.items()}
        if out and out[-1][1] == values:
            out[-1][0].append(name)
        else:
            out.append(([name], values))
    return [("all joints" if len(names) == robot.num_joints else ", ".join(names), values) for names, values in out]


def markdown(robot_name: str = "bruce") -> str:
    robot, ppo = load_robot(robot_name), PPOConfig()
    task = TaskConfig(robot=robot_name).for_robot(robot)
    ctrl, trained = task.controller, task.physics
    substeps = round(ctrl.control_dt_s / trained.timestep_s)
    params = task.reward_params
    r, rnd, term = ctrl.ranges, task.randomization, task.terminations
    lines = [
        "# The walking task",
        "",
        f"What `footfall train` trains on for {robot.name}, with its defaults: written from the code by",
        "`python -m footfall.training.reference > docs/task.md` (footfall/training/reference.py); a test fails when",
        "this file and the code disagree. Every setting here is a flag of `footfall train` (`--help`).",
        "",
        "## Rates and episodes",
        "",
        "| what | value | flag |",
        "|---|---|---|",
        f"| control period (policy, gait clock) | {_g(ctrl.control_dt_s)} s, {_g(1 / ctrl.control_dt_s)} Hz "
        f"| `--controller.control-dt-s` |",
        f"| physics step, training (MuJoCo) | {_g(trained.timestep_s)} s, {substeps} per control period; the PD "
        f"loop runs here | `--physics.timestep-s` |",
        "| physics step, MuJoCo evaluation | the policy's own, as trained | |",
        f"| physics step, PyBullet evaluation | {_g(PYBULLET_TIMESTEP_S)} s | |",
        f"| episode length | {_g(task.episode_length_s)} s | `--episode-length-s` |",
        f"| command resampled every | {_g(task.command_resample_s)} s | `--command-resample-s` |",
        f"| footstep planning | once per step, at each touchdown (the gait phase advances dt / (2 T_d)) | |",
        "",
        "## Commands",
        "",
        "v_x and v_y are in the heading frame. By default training keeps the heading at 0 (world x) and",
        "draws no yaw rate; with a yaw-rate range (LS only) the heading command integrates the yaw rate, each",
        "footstep's heading advances omega T_d (planners/ls.py), and the heading reward tracks the integrated",
        "heading. With `--step-command-resample-prob P`, at that share of touchdowns the command is drawn anew",
        "and the swing that starts is planned for it: footsteps whose length, width and heading change step by",
        "step, as a footstep plan's do (docs/plans.md); `--heading-jump-rad J` turns the heading command by",
        "U(-J, J) at each such draw, so that the robot learns to turn to a heading it does not face (a plan's last",
        "footsteps, a goal's heading). Together they are the plan sampler the footstep-plan policy `ls_plans` trains",
        "on (docs/plans.md). Evaluation refuses commands outside the ranges a policy was trained for.",
        "",
        "| command | range | flag |",
        "|---|---|---|",
        f"| v_x | {_range(r.vx_mps)} m/s | `--controller.ranges.vx-mps` |",
        f"| v_y | {_range(r.vy_mps)} m/s | `--controller.ranges.vy-mps` |",
        f"| step duration T_d | {_range(r.step_duration_s)} s | `--controller.ranges.step-duration-s` |",
        f"| yaw rate omega | {_range(r.yaw_rate_radps)} rad/s | `--controller.ranges.yaw-rate-radps` |",
        f"| no turn, with a yaw-rate range | {_g(task.zero_yaw_rate_prob)} of the commands | `--zero-yaw-rate-prob` |",
        f"| command drawn anew at a touchdown | {_g(task.step_command_resample_prob)} of the touchdowns | "
        f"`--step-command-resample-prob` |",
        f"| heading turned at such a draw, U(-J, J) | J = {_g(task.heading_jump_rad)} rad | `--heading-jump-rad` |",
        f"| zero command (step in place) | {_g(task.zero_command_prob)} of the commands | `--zero-command-prob` |",
        f"| v_y = 0 | {_g(task.forward_only_prob)} of the rest | `--forward-only-prob` |",
        f"| episodes start moving at the command | {str(task.start_at_command).lower()} | `--start-at-command` |",
        "",
        "## Observation",
        "",
        f"{obs_dim(robot.num_joints)} floats, in this order (footfall/controller/observations.py, `terms`). The actor",
        "sees each with uniform noise of the half-width given, the critic without.",
        "",
        "| term | size | what | frame | units | noise |",
        "|---|---|---|---|---|---|",
    ]
    for t in terms(robot.num_joints):
        what, frame, units = OBSERVATION[t.name]
        lines.append(f"| `{t.name}` | {t.dim} | {what} | {frame} | {units} | {_g(t.noise)} |")
    lines += [
        "",
        "A real robot must measure `base_height` and `base_lin_vel_world` in the world frame: a state",
        "estimator's job ([deploy.md](deploy.md)).",
        "",
        "## Actions",
        "",
        f"{robot.num_joints} floats, one per joint in policy order (the order of robot.toml's `[[joints]]`):",
        ", ".join(robot.joint_names) + ".",
        f"Each is clipped to +-{_g(ctrl.action_clip)} (`--controller.action-clip`); the joint set-point is the "
        "nominal pose plus",
        f"{_g(ctrl.action_scale_rad)} rad x action (`--controller.action-scale-rad`), tracked by PD at the "
        "physics rate:",
        "tau = kp (q_set - q) - kd qdot, clipped at the joint's torque limit.",
        "",
        "## Gains and armature",
        "",
        "Training runs on a softer, heavier-rotor model of the robot than its description: the PD gains",
        "go with the policy everywhere, and PyBullet keeps the description's rotor inertia (folded into",
        "the links), so every policy is also checked on the robot as built.",
        "",
        "| joints | | kp [N m/rad] | kd [N m s/rad] | armature [kg m^2] | torque limit [N m] |",
        "|---|---|---|---|---|---|",
    ]
    described = {"kp": robot.kp_nm_per_rad, "kd": robot.kd_nms_per_rad, "armature": robot.armature_kgm2,
                 "tau": robot.torque_limit_nm}
    training = {"kp": trained.kp_nm_per_rad, "kd": trained.kd_nms_per_rad, "armature": trained.armature_kgm2,
                "tau": robot.torque_limit_nm}
    for (names, d), (_, t) in zip(_groups(robot, described), _groups(robot, training)):
        lines.append(f"| {names} | robot.toml | {_g(d['kp'])} | {_g(d['kd'])} | {_g(d['armature'])} | {_g(d['tau'])} |")
        lines.append(f"| | training, MuJoCo | {_g(t['kp'])} | {_g(t['kd'])} | {_g(t['armature'])} | {_g(t['tau'])} |")
        lines.append(f"| | PyBullet | {_g(t['kp'])} | {_g(t['kd'])} | {_g(d['armature'])} | {_g(t['tau'])} |")
    lines += [
        "",
        "The training factors are `TRAINING_KP_SCALE`, `TRAINING_KD_SCALE` and `TRAINING_ARMATURE_SCALE`",
        "(footfall/task/config.py); `--physics.kp-nm-per-rad`, `--physics.kd-nms-per-rad` and",
        "`--physics.armature-kgm2` set them per joint.",
        "",
        "## Rewards",
        "",
        "Each step's reward is the sum of weight x term x the control period, clipped at zero",
        f"(`--only-positive-rewards`, {str(task.only_positive_rewards).lower()}); a fall then costs the `termination` "
        "weight. sigma is",
        f"{_g(R.SIGMA)}; footfall/task/rewards.py has each term (`TERMS`), `--rewards.NAME` its weight.",
        "",
        "| term | weight | paper, Table 1 | formula |",
        "|---|---|---|---|",
    ]
    for name in R.TERMS:
        lines.append(f"| `{name}` | {_g(getattr(task.rewards, name))} | {_g(PAPER_TABLE_1[name])} | "
                     f"{REWARD_FORMULAS[name](params)} |")
    lines += [
        f"| `termination` | {_g(task.rewards.termination)} | not in Table 1 | -1 on a fall (not a time-out), "
        f"not x the period |",
        "",
        "## Randomisation, pushes and falls",
        "",
        "| what | value | flag |",
        "|---|---|---|",
        f"| ground friction | U{_range(rnd.friction)} | `--randomization.friction` |",
        f"| added base mass | U{_range(rnd.added_base_mass_kg)} kg | `--randomization.added-base-mass-kg` |",
        f"| kp, kd factors (per joint) | U{_range(rnd.kp_scale)}, U{_range(rnd.kd_scale)} "
        f"| `--randomization.kp-scale`, `--randomization.kd-scale` |",
        f"| motor strength (per robot) | U{_range(rnd.motor_strength)} | `--randomization.motor-strength` |",
        f"| push | base xy velocity += U[-{_g(rnd.push_velocity_mps)}, {_g(rnd.push_velocity_mps)}] m/s every "
        f"{_g(rnd.push_interval_s)} s | `--randomization.push-velocity-mps` |",
        f"| fall | base below {_g(term.min_base_height_m)} m, a knee below {_g(term.min_knee_height_m)} m, "
        f"abs(g_x) or abs(g_y) > {_g(term.max_gravity_xy)}, speed > {_g(term.max_lin_vel_mps)} m/s or "
        f"{_g(term.max_ang_vel_radps)} rad/s | `--terminations.*` |",
        "",
        "## Planners",
        "",
        "Registered in footfall/planners/__init__.py; `--planner NAME`, each one's fields `--NAME.*`.",
        "",
        "| planner | class | walking-bar velocity MAE limit | training defaults |",
        "|---|---|---|---|",
    ]
    for name, entry in PLANNERS.items():
        own = ", ".join(f"{k} {_g(v).lower()}" for k, v in entry.training_defaults.items()) or "the config's"
        lines.append(f"| `{name}` | `{entry.planner_class.__name__}`, `{entry.config_class.__name__}` | "
                     f"{_g(entry.bar_velocity_mae_mps)} m/s | {own} |")
    batch = task.num_envs * ppo.num_steps_per_env
    lines += [
        "",
        "## Training defaults (PPO, rsl_rl)",
        "",
        "| setting | value | flag |",
        "|---|---|---|",
        f"| environments x steps per iteration | {task.num_envs} x {ppo.num_steps_per_env} = {batch} samples "
        f"| `--num-envs`, `--ppo.num-steps-per-env` |",
        f"| iterations | {ppo.max_iterations} ({_g(round(batch * ppo.max_iterations / 1e6, 1))} M samples) "
        f"| `--ppo.max-iterations`, `--iterations` |",
    ]
    rows = [("actor hidden layers", "hidden_dims"), ("critic hidden layers", "critic_hidden_dims"),
            ("activation", "activation"), ("initial action noise std", "init_noise_std"),
            ("learning rate (start)", "learning_rate"), ("learning-rate schedule", "schedule"),
            ("KL target until the walking bar is passed", "desired_kl"),
            ("KL target after", "walking_desired_kl"), ("epochs per iteration", "num_learning_epochs"),
            ("mini-batches per epoch", "num_mini_batches"), ("clip", "clip_param"), ("entropy", "entropy_coef"),
            ("gamma", "gamma"), ("lambda", "lam"), ("value loss", "value_loss_coef"),
            ("max grad norm", "max_grad_norm"), ("left-right mirror appended to each mini-batch",
                                                  "symmetry_augmentation"),
            ("bf16 update", "mixed_precision"), ("checkpoint every", "save_interval")]
    for label, name in rows:
        value = getattr(ppo, name)
        shown = " x ".join(map(str, value)) if isinstance(value, tuple) else _g(value)
        shown = shown.lower() if isinstance(value, bool) else shown
        lines.append(f"| {label} | {shown} | `--ppo.{name.replace('_', '-')}` |")
    lines += [f"| seed | {task.seed} | `--seed` |", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown(), end="")
