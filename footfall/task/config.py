"""Typed configuration of the walking task, with the paper's defaults."""

from __future__ import annotations

import math

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar

from footfall.controller.controller import ControllerConfig
from footfall.controller.loop import Terminations
from footfall.errors import ConfigError
from footfall.planners import PLANNERS
from footfall.robot.scaling import LENGTH, MASS, SPEED, FromRobot, described, for_robot, scaled
from footfall.robot.spec import RobotSpec, load_robot
from footfall.sim.physics import PhysicsConfig
from footfall.validation import FRACTION, NON_NEGATIVE, ORDERED, POSITIVE, at_least, check_config, one_of, within

_PUSH_BOUND_HELP = ("m/s per axis, at most the robot description's pushes.max_velocity_mps (BRUCE: 5, 3.4x what "
                    "its longest step catches); beyond it a robot can only fall")

# The model PPO trains on, against the robot's description: 10x its rotor inertia (UCLA's MJCF
# of BRUCE), 5/8 of its stiffness and 0.8 of its damping (BRUCE: kp 25 N m/rad, kd 0.8 N m s/rad).
# With them a policy learns to walk in fewer samples, and each sample costs half the physics
# (docs/notes/2026-12-13-time-to-walk-levers.md). The gains go with the policy everywhere; the
# PyBullet evaluation keeps the description's rotor inertia: every policy is checked on the robot
# as built (docs/task.md lists both).
TRAINING_ARMATURE_SCALE = 10.0
TRAINING_KP_SCALE = 0.625
TRAINING_KD_SCALE = 0.8


def training_physics() -> PhysicsConfig:
    """10 ms physics steps; gains and armature from the robot (`TaskConfig.physics_for`)."""
    return PhysicsConfig(timestep_s=0.01)


@dataclass
class RewardWeights:
    """Table 1 of the paper. Each is multiplied by the policy period, as in the baseline."""

    joint_torques: float = 1e-4
    joint_torque_limits: float = 0.01
    joint_velocity: float = 1e-3
    joint_limits: float = 10.0
    action_smoothness_1: float = 0.1
    action_smoothness_2: float = 0.005
    base_roll_pitch_velocity: float = 0.01
    base_height: float = 3.0
    base_tilting: float = 1.0
    base_heading: float = 3.0
    velocity_tracking: float = 4.0
    hip_joint_regularization: float = 1.0
    contact_schedule: float = 9.0
    termination: float = 1.0
    """Baseline's -1 per non-timeout termination (not in Table 1, not scaled by the period)."""

    DOMAINS: ClassVar = {"*": (NON_NEGATIVE,)}  # magnitudes: each term's sign is its own


@dataclass
class RewardParams(FromRobot):
    """The shapes of the reward terms, each named by the term that reads it (mjlab's reward-term
    params): targets, kernel scales and soft limits. The baseline's values unless noted; a length
    or a speed is BRUCE's, scaled to another robot (robot/scaling.py)."""

    base_height_target_m: float | None = described("walking_base_height_m")
    """The robot description's walking height (BRUCE: 0.40 m)."""
    velocity_error_scale_mps: float | None = scaled(0.03, SPEED)
    """Velocity tracking rewards exp(-(e / (scale + |v_cmd|))^2 / sigma). The baseline's 1.0 suits
    the MIT Humanoid's 2 m/s: at BRUCE's 0.5 m/s a 0.35 m/s error still earns 0.80 of the reward
    (0.17 at 0.03). The scale matters most when stepping in place: at 0.1 a 2 cm/s drift keeps 0.85
    of the reward and policies that land every footstep within 1 cm drifted 0.5-0.6 m in 20 s;
    at 0.03 it keeps 0.17 (docs/notes/2026-12-12-drift-investigations.md)."""
    footstep_error_scale_m: float | None = scaled(0.25, LENGTH)
    """The contact-schedule reward scales with 3 exp(-(d / scale) / sigma) of the stance foot's
    distance d to its target. The baseline's 1 m leaves 0.67 of the reward for a 10 cm miss; at
    0.25 m (BRUCE's steps are a quarter of the MIT Humanoid's) 0.20."""
    heading_error_scale_rad: float = math.pi / 2
    """base_heading rewards exp(-(|e| / scale) / sigma) of the heading error e (the baseline's pi / 2:
    0.47 of the reward left at a 0.3 rad lag)."""
    footstep_yaw_m_per_rad: float = 0.0
    """contact_schedule's d adds this many metres per radian of the stance foot's heading error to
    its target's: a footstep is then its place and its heading, as a plan gives it. 0 (the
    baseline's): the place alone."""
    smoothness_period_s: float = 0.1
    """Both action-smoothness terms divide the squared set-point differences by this period squared:
    the baseline's code divides by (dt * decimation)^2 = (0.1 s)^2 (its dt is the policy period)."""
    tilt_scale: float = 0.2
    """base_tilting: exp(-(|g_xy| / scale)^2 / sigma) of the horizontal gravity in the base frame."""
    torque_soft_limit: float = 0.8
    """joint_torque_limits: penalise torque above this share of the actuator limit."""
    joint_soft_limit: float = 0.9
    """joint_limits: penalise joint positions outside this share of each joint's range."""
    contact_peak: float = 3.0
    """contact_schedule: the reward of a scheduled stance foot exactly on its target."""
    contact_phase_smoothing: float = 0.2
    """contact_schedule: width of the smoothed square wave sin / sqrt(sin^2 + w^2) of the phase."""

    DOMAINS: ClassVar = {"*": (POSITIVE,), "footstep_yaw_m_per_rad": (NON_NEGATIVE,),
                         "torque_soft_limit": (within(0.0, 1.0),),
                         "joint_soft_limit": (within(0.0, 1.0),)}


@dataclass
class Randomization(FromRobot):
    """Domain randomisation: BRUCE's (the baseline's MIT Humanoid figures scaled by mass), scaled to
    another robot (robot/scaling.py): the added mass in proportion to its mass, the pushes as a speed."""

    friction: tuple[float, float] = (0.5, 1.25)
    added_base_mass_kg: tuple[float, float] | None = scaled((-0.2, 0.4), MASS)
    kp_scale: tuple[float, float] = (0.85, 1.15)
    kd_scale: tuple[float, float] = (0.85, 1.15)
    motor_strength: tuple[float, float] = (0.9, 1.1)
    push_interval_s: float = 2.5
    push_velocity_mps: float | None = scaled(0.5, SPEED)
    """Every push_interval_s the base's xy velocity gets U[-v, v] added (the baseline's figures; with
    0.3 m/s every 3 s LIPM never learnt to walk from scratch, docs/notes/2026-12-13-lipm-from-scratch.md)."""
    observation_noise: bool = True

    DOMAINS: ClassVar = {"friction": (POSITIVE, ORDERED), "added_base_mass_kg": (ORDERED,),
                         "kp_scale": (POSITIVE, ORDERED), "kd_scale": (NON_NEGATIVE, ORDERED),
                         "motor_strength": (POSITIVE, ORDERED), "push_interval_s": (POSITIVE,),
                         "push_velocity_mps": (NON_NEGATIVE,)}
    HELP: ClassVar = {"push_velocity_mps": _PUSH_BOUND_HELP}


@dataclass
class TerrainCurriculum(FromRobot):
    """Rough-ground or gap training, beyond the paper (whose policies train on flat ground). With
    levels > 0 the robots train on lanes side by side: `kind` "rough", lane k of blocks at
    +-max_amplitude_m (k + 1) / levels; "gaps", lane k crossed by trenches max_gap_m (k + 1) / levels
    wide every gap_spacing_m, with the height map and gap-aware footsteps in the controller (the
    evaluation's). A robot starts at level 0, moves up a lane after an episode in which it walked
    promote_distance_m without falling, and down one after a fall (legged_gym's curriculum). The
    lengths are BRUCE's, scaled to another robot (robot/scaling.py)."""

    levels: int = 0  # 0: flat ground
    kind: str = "rough"
    max_amplitude_m: float | None = scaled(0.04, LENGTH)
    block_m: float | None = scaled(0.1, LENGTH)
    max_gap_m: float | None = scaled(0.30, LENGTH)
    gap_spacing_m: float | None = scaled(1.0, LENGTH)
    lane_width_m: float | None = scaled(2.0, LENGTH)
    promote_distance_m: float | None = scaled(2.0, LENGTH)
    seed: int = 0

    DOMAINS: ClassVar = {"levels": (NON_NEGATIVE,), "kind": (one_of("rough", "gaps"),),
                         "max_amplitude_m": (NON_NEGATIVE,), "block_m": (POSITIVE,), "max_gap_m": (POSITIVE,),
                         "gap_spacing_m": (POSITIVE,), "lane_width_m": (POSITIVE,), "promote_distance_m": (POSITIVE,)}

    def terrain(self):
        """The training ground of this curriculum filled for its robot; None for flat ground."""
        from footfall.terrain import gap_lanes, lanes

        if self.levels <= 0:
            return None
        share = [(k + 1) / self.levels for k in range(self.levels)]
        if self.kind == "gaps":
            return gap_lanes(tuple(self.max_gap_m * f for f in share), self.lane_width_m, self.gap_spacing_m)
        return lanes(tuple(self.max_amplitude_m * f for f in share), self.lane_width_m, self.block_m, self.seed)


@dataclass
class PushCurriculum(FromRobot):
    """Pushes that grow as each robot survives them, up to the push test's impulses (beyond the
    paper). With levels > 0 a robot at level k is pushed with U[-v_k, v_k] m/s per axis, v_k
    from randomization.push_velocity_mps at level 0 to max_velocity_mps at the top; it moves up a
    level after an episode that ran to its time limit and down one after a fall (the terrain
    curriculum's rule)."""

    levels: int = 0  # 0: off, every push at randomization.push_velocity_mps
    max_velocity_mps: float | None = scaled(1.5, SPEED)
    """A 7 N s push, the test's largest, changes BRUCE's 4.65 kg by 1.5 m/s (another robot: scaled)."""

    DOMAINS: ClassVar = {"levels": (NON_NEGATIVE,), "max_velocity_mps": (NON_NEGATIVE,)}
    HELP: ClassVar = {"max_velocity_mps": _PUSH_BOUND_HELP}

    def velocities(self, base_mps: float) -> list[float]:
        """v_k per level, m/s."""
        if self.levels <= 1:
            return [base_mps] if self.levels == 0 else [self.max_velocity_mps]
        return [base_mps + (self.max_velocity_mps - base_mps) * k / (self.levels - 1) for k in range(self.levels)]


@dataclass
class CommandCurriculum:
    """Commanded velocities start at `start_scale` of their ranges and grow by `step` whenever the
    episodes that just ended without a fall earned at least `promote_at` of the velocity-tracking
    reward's maximum on average (legged_gym's command curriculum, as one scale for all robots).
    Small steps first: a policy learns to land on footsteps a few centimetres ahead before 15 cm."""

    enabled: bool = False
    start_scale: float = 0.3
    step: float = 0.1
    promote_at: float = 0.7

    DOMAINS: ClassVar = {"start_scale": (POSITIVE, within(0, 1)), "step": (POSITIVE,), "promote_at": (FRACTION,)}


@dataclass
class TaskConfig:
    planner: str = "ls"
    robot: str = "bruce"
    """The robot: a shipped description's name or a robot.toml (or its folder); docs/robots.md."""
    num_envs: int = 1024
    """Environments per iteration, each `ppo.num_steps_per_env` steps. 512 (with 1000 iterations for the
    same 12.3 M samples) take LS to the walking bar on 0.77x the samples, but the bar then flickers:
    82 % of the later checks pass against 100 % (docs/notes/2026-12-18-batch-per-iteration.md)."""
    episode_length_s: float = 10.0
    start_at_command: bool = True
    """Start every episode with the whole robot moving at its commanded velocity (reference-state
    initialisation): a robot that walks from its first step sees the footsteps of walking. For
    LIPM they are capture points of a moving CoM, which standing still never shows."""
    random_episode_start: bool = False
    """Start the first episodes at random times in [0, episode_length_s) (legged_gym, the baseline),
    so that resets spread out instead of arriving in lock-step."""
    command_resample_s: float = 5.0
    zero_command_prob: float = 0.1
    """Share of commands that ask to step in place. 0.25 takes LIPM to the walking bar on 0.94x the
    samples, but its bar then flickers on drift (docs/notes/2026-12-18-lipm-stepping-in-place.md)."""
    forward_only_prob: float = 0.5
    """Share of the rest with v_y = 0."""
    step_command_resample_prob: float = 0.0
    """The share of touchdowns at which a robot's command is drawn anew and the swing that starts is
    planned for it: step lengths, widths and headings that change step by step within the planner's
    reach, as a footstep plan's do (the footstep-plan policy trains on them). 0 keeps each command
    for command_resample_s, and draws nothing."""
    heading_jump_rad: float = 0.0
    """With turning trained and commands drawn at touchdowns, each such draw also turns the heading
    command by U(-j, j) rad: the robot is then told to face a heading it does not face, as a plan's
    last footsteps and a goal's heading tell it, and learns to turn to it at a zero yaw rate. 0 draws
    nothing."""
    random_start_heading: bool = False
    """With turning trained, start each episode facing a heading drawn uniformly in [-pi, pi) (the
    heading command the same): the observation's world-frame velocities are then seen at every
    heading, as a plan that turns a robot round walks them. False: every episode starts facing x."""
    zero_yaw_rate_prob: float = 0.25
    """With turning trained (`--controller.ranges.yaw-rate-radps`), the share of commands with no
    turn; the rest draw a yaw rate, also at a zero linear command (turning in place)."""
    reward_params: RewardParams = field(default_factory=RewardParams)
    """The shapes of the reward terms (`--reward-params.*`); their weights are `--rewards.*`."""
    only_positive_rewards: bool = True
    """Clip each step's summed reward at zero before the termination penalty (legged_gym's default).
    The baseline does not: its humanoid config sets only_positive_rewards = False, and its
    compute_reward never reads the flag. With the smoothness divisor at our policy period (0.02 s,
    25x heavier) the unclipped penalty made living cost more than falling; with today's 0.1 s
    divisor, training unclipped has not been measured."""
    planners: dict[str, Any] = field(default_factory=dict)
    """Each registered planner's config by name (`--ls.*`, `--lipm.*`: footfall/planners/__init__.py);
    a planner not given starts from its registered training defaults. The task trains with
    `planners[planner]`; checkpoints record each under its name (`record`)."""
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    physics: PhysicsConfig = field(default_factory=training_physics)
    rewards: RewardWeights = field(default_factory=RewardWeights)
    randomization: Randomization = field(default_factory=Randomization)
    terminations: Terminations = field(default_factory=Terminations)
    terrain: TerrainCurriculum = field(default_factory=TerrainCurriculum)
    command_curriculum: CommandCurriculum = field(default_factory=CommandCurriculum)
    push_curriculum: PushCurriculum = field(default_factory=PushCurriculum)
    num_threads: int = 0
    """Threads of the physics and of the PPO update; 0 = every core."""
    backend: str = "mujoco"
    """Physics: "mujoco" (MuJoCo C on every core) or "warp" (MuJoCo Warp on `device`, sim/backends.py)."""
    device: str = "cpu"
    """Where the task, its tensors and the PPO update live: "cpu", or "cuda[:k]" with the warp backend."""
    seed: int = 1

    DOMAINS: ClassVar = {
        "num_envs": (at_least(1),), "episode_length_s": (POSITIVE,), "command_resample_s": (POSITIVE,),
        "zero_command_prob": (FRACTION,), "forward_only_prob": (FRACTION,), "zero_yaw_rate_prob": (FRACTION,), "step_command_resample_prob": (FRACTION,),
        "heading_jump_rad": (within(0.0, math.pi),), "num_threads": (NON_NEGATIVE,),
    }
    HELP: ClassVar = {"robot": "NAME|PATH: a shipped robot (bruce) or a robot.toml or its folder (docs/robots.md)"}

    def __post_init__(self):
        self.planners = {**{name: entry.training_config() for name, entry in PLANNERS.items()}, **self.planners}
        clash = set(self.planners) & {f.name for f in dataclasses.fields(self)}
        if clash:  # a checkpoint records each planner's config beside the task's fields
            raise ValueError(f"a planner may not be named like a task field: {', '.join(sorted(clash))}")

    def planner_config(self):
        """The config of the planner this task trains with, as given (the robot's geometry is
        `planner_config_for`'s)."""
        return self.planners[self.planner]

    def planner_config_for(self, robot: RobotSpec):
        """The planner's config filled for the robot."""
        return self.planner_config().for_robot(robot)

    def for_robot(self, robot: RobotSpec) -> TaskConfig:
        """The task as trained on `robot`: its gains and armature, and each field left to the robot
        (the commands, rewards, pushes, terrain, falls and every planner's) filled in; a field given
        keeps its value (robot/scaling.py)."""
        return dataclasses.replace(for_robot(self, robot), physics=self.physics_for(robot),
                                   planners={name: cfg.for_robot(robot) for name, cfg in self.planners.items()})

    def record(self) -> dict:
        """The task as a checkpoint records it (`meta["task"]`): its fields as plain data, and each
        planner's config under the planner's name (`task["ls"]`), as every checkpoint has it."""
        data = dataclasses.asdict(self)
        data.update(data.pop("planners"))
        return data


    def physics_for(self, robot: RobotSpec) -> PhysicsConfig:
        """The physics settings with the robot's training gains and armature where none are given."""
        p = self.physics
        return dataclasses.replace(
            p, kp_nm_per_rad=p.kp_nm_per_rad or tuple(TRAINING_KP_SCALE * k for k in robot.kp_nm_per_rad),
            kd_nms_per_rad=p.kd_nms_per_rad or tuple(TRAINING_KD_SCALE * k for k in robot.kd_nms_per_rad),
            armature_kgm2=p.armature_kgm2 or tuple(TRAINING_ARMATURE_SCALE * a for a in robot.armature_kgm2),
        ).for_robot(robot)

    def validate(self) -> None:
        """Raise ConfigError (naming the flag) for a field outside its domain or a physics step that
        does not divide the control period (the gait clock and the physics would disagree)."""
        if self.planner not in PLANNERS:
            raise ConfigError("--planner", self.planner, f"must be one of {', '.join(PLANNERS)}")
        check_config(self)
        for name, cfg in self.planners.items():
            check_config(cfg, f"{name}.")
        robot = load_robot(self.robot)
        task = self.for_robot(robot)  # the robot's values, within their domains too
        check_config(task)
        for name, cfg in task.planners.items():
            check_config(cfg, f"{name}.")
        for flag, value in (("--randomization.push-velocity-mps", task.randomization.push_velocity_mps),
                            ("--push-curriculum.max-velocity-mps", task.push_curriculum.max_velocity_mps)):
            if value > robot.max_push_velocity_mps:
                raise ConfigError(flag, value, f"must be at most {robot.max_push_velocity_mps:g} for {robot.name} "
                                               f"(its description's pushes.max_velocity_mps)")
        if task.controller.ranges.turning and self.planner == "lipm":
            raise ConfigError("--controller.ranges.yaw-rate-radps", self.controller.ranges.yaw_rate_radps,
                              "must be 0 0 with --planner lipm (LIPM plans no turns, as in the paper)")
        if self.random_start_heading and not task.controller.ranges.turning:
            raise ConfigError("--random-start-heading", "true", "needs turning: --controller.ranges.yaw-rate-radps")
        if self.heading_jump_rad > 0 and not (task.controller.ranges.turning and self.step_command_resample_prob > 0):
            raise ConfigError("--heading-jump-rad", self.heading_jump_rad,
                              "turns the heading at the commands drawn at touchdowns: it needs "
                              "--controller.ranges.yaw-rate-radps and --step-command-resample-prob above 0")
        if self.backend not in ("mujoco", "warp"):
            raise ConfigError("--backend", self.backend, "must be mujoco or warp")
        if not (self.device == "cpu" or self.device == "cuda" or
                (self.device.startswith("cuda:") and self.device[5:].isdigit())):
            raise ConfigError("--device", self.device, "must be cpu, cuda or cuda:K")
        if self.device != "cpu" and self.backend != "warp":
            raise ConfigError("--device", self.device, "needs --backend warp (MuJoCo C runs on the CPU)")
        substeps = self.controller.control_dt_s / self.physics.timestep_s
        if abs(substeps - round(substeps)) > 1e-6 or round(substeps) < 1:
            raise ConfigError("--physics.timestep-s", self.physics.timestep_s,
                              f"must divide the control period {self.controller.control_dt_s:g} s")
        pushes = task.push_curriculum
        if pushes.levels > 0 and pushes.max_velocity_mps < task.randomization.push_velocity_mps:
            raise ConfigError("--push-curriculum.max-velocity-mps", pushes.max_velocity_mps,
                              f"must be at least --randomization.push-velocity-mps "
                              f"{task.randomization.push_velocity_mps:g}")
