"""Left-right symmetry (controller/symmetry.py): an involution that maps the observation of a state
onto the observation of its mirror image, built in the simulator."""

import math

import types

import torch

from footfall.controller.controller import FootstepController
from footfall.controller.observations import obs_dim, terms, observe
from footfall.controller.symmetry import augment_with_mirror, mirror_action, mirror_observation
from footfall.planners import LSConfig, make_planner
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
from footfall.sim.mujoco_batch import MujocoBatch


def _quat(roll: float, pitch: float, yaw: float) -> torch.Tensor:
    cr, sr, cp, sp, cy, sy = (f(a / 2) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return torch.tensor([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                         cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def test_mirroring_twice_is_the_identity():
    obs = torch.randn(5, obs_dim(BRUCE.num_joints))
    actions = torch.randn(5, BRUCE.num_joints)
    torch.testing.assert_close(mirror_observation(mirror_observation(obs, BRUCE), BRUCE), obs)
    torch.testing.assert_close(mirror_action(mirror_action(actions, BRUCE), BRUCE), actions)
    assert not torch.allclose(mirror_observation(obs, BRUCE), obs)


def test_the_nominal_pose_is_its_own_mirror_image():
    nominal = torch.tensor([BRUCE.nominal_pose_rad])
    torch.testing.assert_close(mirror_action(nominal, BRUCE), nominal)


def test_augmentation_appends_the_mirror_image():
    from tensordict import TensorDict

    obs = TensorDict({"policy": torch.randn(3, obs_dim(BRUCE.num_joints)), "critic": torch.randn(3, obs_dim(BRUCE.num_joints))}, batch_size=[3])
    aug_obs, aug_act = augment_with_mirror(env=types.SimpleNamespace(robot=BRUCE), obs=obs,
                                           actions=torch.randn(3, BRUCE.num_joints))
    assert aug_obs.batch_size[0] == 6 and aug_act.shape == (6, BRUCE.num_joints)
    torch.testing.assert_close(aug_obs["critic"][3:], mirror_observation(obs["critic"], BRUCE))


def test_the_mirrored_observation_is_the_observation_of_the_mirrored_robot():
    """Robot 1 is robot 0 reflected across the world's x-z plane, from pose and velocity to gait
    phase and footstep targets; after one control period of physics the observation of robot 1 is
    the mirror of robot 0's."""
    gen = torch.Generator().manual_seed(3)
    sim = MujocoBatch(BRUCE, 2, 0.02)
    offsets = 0.15 * torch.randn(1, BRUCE.num_joints, generator=gen)
    joints0 = torch.tensor([BRUCE.nominal_pose_rad]) + offsets
    joints = torch.cat([joints0, mirror_action(joints0, BRUCE)])
    base = torch.tensor([[0.05, 0.03, 0.43], [0.05, -0.03, 0.43]])
    q0 = _quat(0.06, 0.04, 0.3)
    quat = torch.stack([q0, q0 * torch.tensor([1.0, -1.0, 1.0, -1.0])])  # reflected rotation
    ids = torch.arange(2)
    sim.set_state(ids, base, quat, joints)
    sim.add_base_velocity(ids, torch.tensor([[0.2, 0.15], [0.2, -0.15]]))
    targets = torch.cat([joints0 + 0.1, mirror_action(joints0 + 0.1, BRUCE)])
    sim.step(targets)
    state = sim.state()

    ctrl = FootstepController(BRUCE, 2, make_planner("ls", LSConfig().for_robot(BRUCE)))
    ctrl.set_command(ids, torch.tensor([[0.3, 0.1], [0.3, -0.1]]), torch.tensor([0.3, 0.3]),
                     heading=torch.tensor([0.3, -0.3]))
    ctrl.reset(ids, state)
    ctrl.phase[:] = torch.tensor([0.1, 0.6])  # robot 0 in right stance, robot 1 in left stance
    ctrl.targets[0] = torch.tensor([[0.10, -0.05, 0.25], [0.22, 0.11, 0.35]])
    mirrored = ctrl.targets[0].flip(0) * torch.tensor([1.0, -1.0, -1.0])
    ctrl.targets[1] = mirrored
    obs = observe(state, ctrl)

    expected = mirror_observation(obs[:1], BRUCE)[0]
    # Both sides' links differ by up to 1 % in mass (bruce.md), so one period of dynamics
    # agrees to about a millimetre and a few per cent of the speeds, not to machine precision.
    start = 0
    for t in terms(BRUCE.num_joints):
        got, want = obs[1, start:start + t.dim], expected[start:start + t.dim]
        dynamic = t.name in ("base_lin_vel_world", "base_ang_vel", "joint_vel")
        assert torch.allclose(got, want, atol=0.02 if dynamic else 2e-3, rtol=0.03 if dynamic else 0.0), \
            (t.name, got, want)
        start += t.dim
    assert (obs[0] - obs[1]).abs().max() > 0.1  # the two robots are not simply the same


def _trainer(tmp_path, name, **ppo):
    from footfall.task.config import TaskConfig
    from footfall.training.ppo_config import PPOConfig
    from footfall.training.train import Trainer

    task = TaskConfig(num_envs=8, num_threads=1)
    cfg = PPOConfig(num_steps_per_env=8, num_mini_batches=2, num_learning_epochs=2, mixed_precision="false", **ppo)
    return Trainer(task, cfg, tmp_path / name)


def test_the_lean_update_learns_bit_for_bit_what_rsl_rls_symmetry_does(tmp_path):
    """Skipping rsl_rl's logging-only actor pass changes the cost, not the learning."""
    from rsl_rl.extensions import Symmetry

    lean = _trainer(tmp_path, "lean", symmetry_critic=True)
    plain = _trainer(tmp_path, "plain", symmetry_critic=True)
    s = plain.alg.symmetry
    plain.alg.symmetry = Symmetry(s.env, s.data_augmentation_func, True, False, 0.0)
    for trainer in (lean, plain):
        torch.manual_seed(0)
        trainer.learn(2, log=lambda _: None)
    for a, b in zip(lean.alg.actor.state_dict().values(), plain.alg.actor.state_dict().values()):
        assert torch.equal(a, b)


def test_with_the_critic_on_the_original_half_the_mirrored_rows_get_the_original_values(tmp_path):
    from tensordict import TensorDict

    trainer = _trainer(tmp_path, "half", symmetry_critic=False)
    critic, sym = trainer.alg.critic, trainer.alg.symmetry
    obs = trainer.env.get_observations()
    batch = type("Batch", (), {})()
    batch.observations, batch.actions = obs, torch.zeros(8, 10)
    for key in ("old_actions_log_prob", "values", "advantages", "returns"):
        setattr(batch, key, torch.zeros(8, 1))
    sym.augment_batch(batch, 8)
    values = critic(batch.observations)
    assert values.shape == (16, 1) and torch.equal(values[8:], values[:8])
    assert isinstance(batch.observations, TensorDict) and batch.observations.batch_size[0] == 16
    full = critic(batch.observations)  # outside an update step: every row its own value
    assert not torch.equal(full[8:], full[:8])


def test_the_mirror_loss_reuses_the_ppo_means_and_matches_rsl_rls_definition(tmp_path):
    trainer = _trainer(tmp_path, "loss", symmetry_augmentation=False, symmetry_loss_coef=1.0)
    actor, sym = trainer.alg.actor, trainer.alg.symmetry
    obs = trainer.env.get_observations()
    batch = type("Batch", (), {"observations": obs})()
    actor(obs, stochastic_output=True)
    assert float(sym.compute_loss(actor, batch, 8).detach()) > 0  # a random network is not symmetric
    mirrored = actor(obs.apply(lambda o: mirror_observation(o, BRUCE)))
    expected = torch.nn.functional.mse_loss(mirrored, mirror_action(actor.output_mean, BRUCE))
    actor(obs, stochastic_output=True)
    torch.testing.assert_close(sym.compute_loss(actor, batch, 8), expected)
