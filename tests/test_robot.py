"""The BRUCE model against its data sheet, and MuJoCo against PyBullet on the same URDF."""

import numpy as np
import pytest
import torch

from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.sim.mujoco_model import build_model
from footfall.sim.pybullet_backend import PyBulletSim
from footfall.controller.loop import Terminations, fallen


@pytest.fixture(scope="module")
def pybullet_sim():
    sim = PyBulletSim(BRUCE, 1)
    yield sim
    sim.close()


def test_total_mass_matches_data_sheet():
    model = build_model(BRUCE)
    mass = model.body_subtreemass[model.body("base_link").id]
    assert mass == pytest.approx(BRUCE.total_mass_kg, rel=0.01)


def test_leg_segment_lengths_and_hip_width():
    sim = MujocoBatch(BRUCE, 1, num_threads=1)
    xpos = sim._xpos[0].numpy()
    m = sim.model
    hip, knee, ankle = (xpos[m.body(f"{n}_link_r").id] for n in ("hip_pitch", "knee_pitch", "ankle_pitch"))
    # at the nominal pose the segments are rotated but keep their lengths
    assert np.linalg.norm(knee - hip) == pytest.approx(0.204949, abs=1e-5)
    assert np.linalg.norm(ankle - knee) == pytest.approx(0.199881, abs=1e-5)
    hip_l = xpos[m.body("hip_pitch_link_l").id]
    assert np.linalg.norm(hip_l - hip) == pytest.approx(0.151712, abs=1e-5)


def test_nominal_pose_puts_soles_where_the_data_sheet_says():
    s = MujocoBatch(BRUCE, 1, num_threads=1).state()
    feet_in_base = s.foot_pos[0] - s.base_pos[0]
    np.testing.assert_allclose(feet_in_base.numpy(), [[0.04, -0.07, -0.42], [0.04, 0.07, -0.42]], atol=1e-3)
    # CoM height of the model-based controller: 0.355-0.365 m
    assert 0.35 < float(s.com_pos[0, 2]) < 0.37


def test_mujoco_and_pybullet_agree_on_mass_and_feet(pybullet_sim):
    assert pybullet_sim._masses.sum() == pytest.approx(build_model(BRUCE).body_subtreemass[1], rel=1e-6)
    gen = torch.Generator().manual_seed(0)
    lo = torch.tensor([j.limit_rad[0] for j in BRUCE.joints if j.limit_rad])
    hi = torch.tensor([j.limit_rad[1] for j in BRUCE.joints if j.limit_rad])
    mj = MujocoBatch(BRUCE, 5, num_threads=1)
    ids = torch.arange(5)
    q = lo + (hi - lo) * torch.rand(5, BRUCE.num_joints, generator=gen)
    base = torch.tensor([[0.1, -0.2, 1.0]]).repeat(5, 1)
    quat = torch.nn.functional.normalize(torch.randn(5, 4, generator=gen), dim=-1)
    mj.set_state(ids, base, quat, q)
    for i in range(5):
        pybullet_sim.set_state(torch.tensor([0]), base[i:i + 1], quat[i:i + 1], q[i:i + 1])
        pb, m = pybullet_sim.state(), mj.state()
        np.testing.assert_allclose(pb.foot_pos[0].numpy(), m.foot_pos[i].numpy(), atol=1e-3)
        np.testing.assert_allclose(pb.com_pos[0].numpy(), m.com_pos[i].numpy(), atol=1e-3)
        np.testing.assert_allclose(pb.knee_height[0].numpy(), m.knee_height[i].numpy(), atol=1e-3)
        np.testing.assert_allclose(pb.foot_yaw[0].numpy(), m.foot_yaw[i].numpy(), atol=1e-3)


def _stand(sim, seconds=5.0):
    targets = torch.tensor(BRUCE.nominal_pose_rad)[None].repeat(sim.num_envs, 1)
    start = sim.state().base_pos.clone()
    for _ in range(int(seconds / sim.control_dt_s)):
        sim.step(targets)
    s = sim.state()
    return s, start


@pytest.mark.parametrize("backend", ["mujoco", "pybullet"])
def test_robot_stands_under_pd_at_nominal_pose_for_5_s(backend, pybullet_sim):
    sim = MujocoBatch(BRUCE, 1, num_threads=1) if backend == "mujoco" else pybullet_sim
    if backend == "pybullet":
        sim.set_state(torch.tensor([0]), torch.tensor([[0.0, 0.0, BRUCE.nominal_base_height_m]]),
                      torch.tensor([[1.0, 0, 0, 0]]), torch.tensor([BRUCE.nominal_pose_rad]))
    s, start = _stand(sim)
    assert not fallen(s, Terminations().for_robot(BRUCE)).any()
    assert float(torch.linalg.norm(s.base_pos[0, :2] - start[0, :2])) < 0.03
    assert float(s.base_pos[0, 2]) > 0.40
    assert float(s.base_lin_vel.abs().max()) < 0.01  # still, not sliding
    # both feet carry the weight: about m g between them
    assert float(s.foot_force_z.sum()) == pytest.approx(BRUCE.total_mass_kg * 9.81, rel=0.05)
