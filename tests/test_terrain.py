"""Terrain parity between the simulators, the height-map sensor and gap-aware footsteps."""

import math

import numpy as np
import pytest
import torch

from footfall.cli import main
from footfall.planners import LinearStepPlanner, LSConfig, PlannerInput
from footfall.geometry import from_heading_frame
from footfall.robot.spec import load_robot

BRUCE = load_robot("bruce")
from footfall.planners.gap_aware import GapAwareConfig, GapAwarePlanner
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.sim.pybullet_backend import PyBulletSim
from footfall.terrain import Terrain, TerrainError, flat, gaps, lanes, rough
from footfall.terrain.heightmap import HeightMap, HeightMapConfig, HeightMapError, grid_points, sense

ROUGH = rough(0.04, block_m=0.1, seed=3, length_m=3.0, width_m=2.0)
GAPS = gaps((0.1, 0.25), first_x_m=0.5, spacing_m=0.8, depth_m=0.3, width_m=1.0, length_m=3.0)


# --- generators ---------------------------------------------------------------------------------

def test_rough_terrain_is_seeded_bounded_and_flat_at_the_start():
    again = rough(0.04, block_m=0.1, seed=3, length_m=3.0, width_m=2.0)
    np.testing.assert_array_equal(ROUGH.heights_m, again.heights_m)
    assert not np.array_equal(ROUGH.heights_m, rough(0.04, block_m=0.1, seed=4, length_m=3.0, width_m=2.0).heights_m)
    assert np.abs(ROUGH.heights_m).max() <= 0.04 and ROUGH.heights_m.std() > 0.01
    assert ROUGH.height_at(np.array([[0.0, 0.0], [0.1, 0.5]])).tolist() == [0.0, 0.0]


def test_gap_courses_put_trenches_where_asked():
    xs = np.array([0.45, 0.55, 0.62, 1.25, 1.35, 1.5, 1.6])
    z = GAPS.height_at(np.stack([xs, np.zeros_like(xs)], -1))
    np.testing.assert_allclose(z, [0.0, -0.3, 0.0, 0.0, -0.3, -0.3, 0.0])  # 0.5-0.6 and 1.3-1.55


@pytest.mark.parametrize("make, message", [
    (lambda: rough(-0.01), "non-negative"),
    (lambda: flat(cell_m=0.0), "resolution must be positive"),
    (lambda: gaps((0.5,), spacing_m=0.4), "narrower than the spacing"),
    (lambda: gaps((0.3,), first_x_m=1.0, length_m=1.5), "beyond the course"),
    (lambda: gaps((0.0,)), "positive"),
    (lambda: HeightMapConfig(resolution_m=0.0), "resolution must be positive"),
    (lambda: HeightMapConfig(noise_m=-0.01), "non-negative"),
])
def test_settings_that_make_no_sense_are_refused(make, message):
    with pytest.raises((TerrainError, HeightMapError), match=message):
        make()


# --- both simulators load the same ground -------------------------------------------------------

@pytest.mark.parametrize("terrain", [ROUGH, GAPS], ids=["rough", "gaps"])
def test_mujoco_and_pybullet_report_the_same_ground_height(terrain):
    rng = np.random.default_rng(0)
    (x0, y0), (sx, sy) = terrain.origin_xy, terrain.size_xy_m
    pts = rng.uniform([x0 + 0.05, y0 + 0.05], [x0 + sx - 0.05, y0 + sy - 0.05], size=(1, 300, 2))
    mj = MujocoBatch(BRUCE, 1, terrain=terrain, num_threads=1).ground_heights(torch.tensor(pts)).numpy()
    pb = PyBulletSim(BRUCE, 1, terrain=terrain).ground_heights(torch.tensor(pts)).numpy()
    assert not np.isnan(mj).any() and not np.isnan(pb).any()
    # the two triangulations differ only on the 1-2 cm ramps between features
    assert np.mean(np.abs(mj - pb) < 1e-3) > 0.95 and np.abs(mj - pb).max() < 0.05
    on_feature = np.abs(mj - terrain.height_at(pts)) < 1e-3
    assert on_feature.mean() > 0.75  # and both are the generator's heights off the ramps


# --- the height-map sensor ----------------------------------------------------------------------

def test_height_map_rays_see_the_ground_through_the_robot_and_turn_with_the_heading():
    sim = MujocoBatch(BRUCE, 2, terrain=GAPS, num_threads=1)
    cfg = HeightMapConfig(length_m=0.4, width_m=0.2, forward_offset_m=0.2, resolution_m=0.05)
    center = torch.tensor([[0.3, 0.0], [0.3, 0.0]])
    heading = torch.tensor([0.0, math.pi / 2])
    hm = sense(sim.ground_heights, torch.tensor([0, 1]), center, heading, cfg)
    assert hm.heights_m.shape == (2, *cfg.shape) == (2, 9, 5)
    # heading 0: the grid reaches 0.4 m ahead, into the gap at 0.5-0.6; heading 90 deg: sideways
    ahead = hm.lookup(torch.tensor([[[0.55, 0.0]], [[0.3, 0.3]]]))
    torch.testing.assert_close(ahead, torch.tensor([[-0.3], [0.0]]))
    assert hm.heights_m[0, 0, 2] == 0.0  # right under the robot: the ground, not the robot
    pts = grid_points(cfg, center, heading)
    torch.testing.assert_close(pts[1, -1] - center[1], from_heading_frame(torch.tensor([[0.4, 0.1]]), heading[1:])[0])
    assert torch.isnan(hm.lookup(torch.tensor([[[2.0, 0.0]], [[2.0, 0.0]]]))).all()  # outside the map
    noisy = sense(sim.ground_heights, torch.tensor([0]), center[:1], heading[:1],
                  HeightMapConfig(noise_m=0.01), torch.Generator().manual_seed(0))
    clean = sense(sim.ground_heights, torch.tensor([0]), center[:1], heading[:1], HeightMapConfig())
    noise = noisy.heights_m - clean.heights_m
    assert noise.abs().max() <= 0.01 and noise.std() > 0.004


# --- gap-aware footsteps on synthetic height maps -----------------------------------------------

def _map(gap_from_x: float, gap_to_x: float, heading: float = 0.0) -> HeightMap:
    """A map around a base at the origin, ground 0 except a trench gap_from..gap_to (heading frame)."""
    cfg = HeightMapConfig(length_m=2.0, width_m=0.6, forward_offset_m=0.6, resolution_m=0.01)
    nx, ny = cfg.shape
    x = cfg.forward_offset_m - cfg.length_m / 2 + cfg.resolution_m * torch.arange(nx)
    z = torch.where((x >= gap_from_x) & (x <= gap_to_x), -0.3, 0.0)[:, None].expand(nx, ny)
    return HeightMap(z[None].clone(), torch.zeros(1, 2), torch.tensor([heading]), cfg)


def _plan(height_map, vx=0.6, step_s=0.25, heading=0.0):
    stance = torch.cat([from_heading_frame(torch.tensor([[0.0, -0.07]]), torch.tensor([heading])),
                        torch.zeros(1, 1)], -1)
    inp = PlannerInput(com_pos=torch.tensor([[0.0, 0.0, 0.36]]), base_lin_vel=torch.zeros(1, 3),
                       stance_foot_pos=stance, swing_is_left=torch.tensor([True]),
                       cmd_vel=torch.tensor([[vx, 0.0]]), heading=torch.tensor([heading]),
                       step_duration_s=torch.tensor([step_s]), step_vel=torch.zeros(1, 2),
                       prev_step_vel=torch.zeros(1, 2), height_map=height_map)
    planner = GapAwarePlanner(LinearStepPlanner(LSConfig(regulator=False).for_robot(BRUCE)), G)
    return planner.plan(inp)[0], LinearStepPlanner(LSConfig(regulator=False).for_robot(BRUCE)).plan(inp)[0]


G = GapAwareConfig().for_robot(BRUCE)
HEEL, TOE = G.heel_m + G.edge_margin_m, G.toe_m + G.edge_margin_m  # 0.055 and 0.07 m


def test_a_footstep_on_solid_ground_is_not_moved():
    moved, planned = _plan(_map(0.5, 0.7))  # planned at x = 0.15, the trench far ahead
    torch.testing.assert_close(moved, planned)


def test_a_footstep_in_a_gap_moves_to_the_nearer_edge_with_margin():
    # planned at x = 0.15. Trench 0.12-0.30: the near side is nearer (within a map cell of the edge
    # less the margin)
    moved, _ = _plan(_map(0.12, 0.30))
    assert moved[0] == pytest.approx(0.12 - TOE, abs=0.021) and moved[0] + TOE <= 0.12 + 1e-6
    # trench 0.05-0.16: the far side is nearer
    moved, _ = _plan(_map(0.05, 0.16))
    assert moved[0] == pytest.approx(0.16 + HEEL, abs=0.021) and moved[0] - HEEL >= 0.16 - 1e-6
    assert moved[1] == pytest.approx(0.07)  # lateral foothold untouched: the feet never cross


def test_a_wide_gap_is_approached_to_its_edge_then_crossed_with_the_full_reach():
    """A 25 cm trench: a normal step (<= l_max) cannot cross it, so the first footstep stops
    with its toe at the edge; from there the crossing step spans it with the full reach, its heel
    just past the far edge: 0.25 + 0.085 + 2 x 0.02 = 0.375 m ankle to ankle."""
    approach, _ = _plan(_map(0.20, 0.45))  # planned at x = 0.15, its toe in the trench
    assert approach[0] + TOE <= 0.20 + 1e-6 and approach[0] == pytest.approx(0.20 - TOE, abs=0.021)
    edge = 0.0 + TOE  # now the stance toe (plus margin) is at the near edge
    cross, _ = _plan(_map(edge, edge + 0.25))
    assert cross[0] - HEEL >= edge + 0.25 - 1e-6 and cross[0] == pytest.approx(edge + 0.25 + HEEL, abs=0.021)
    assert G.l_max_m < cross[0] <= G.reach_m
    # 30 cm needs 0.425 m, beyond the reach at these margins: the robot steps in place
    stay, _ = _plan(_map(edge, edge + 0.30))
    assert stay[0] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("heading", [0.0, 2.0])
def test_a_gap_wider_than_reach_leaves_the_robot_stepping_in_place(heading):
    # the trench starts right at the stance foot's toe and is wider than l_max = 0.3 m
    moved, planned = _plan(_map(0.05 + 0.01, 0.9, heading), heading=heading)
    rel = moved[:2] - from_heading_frame(torch.tensor([[0.0, -0.07]]), torch.tensor([heading]))[0]
    assert rel.norm() < 0.2 and (moved[:2] - planned[:2]).norm() > 0.1
    local = from_heading_frame(rel[None], torch.tensor([-heading]))[0]
    assert local[0] <= 0.0 + 1e-6 and local[0] > -G.l_max_m  # not into the gap, not beyond reach


def test_terrain_bad_input_on_the_command_line_is_one_line(capsys):
    for argv, expected in ((["eval", "rough", "--amplitudes-m", "-0.01"], "non-negative"),
                           (["eval", "gaps", "--height-map.resolution-m", "0"], "resolution must be positive"),
                           (["eval", "gaps", "--widths-m", "0"], "positive")):
        assert main(argv + ["--out", "/nonexistent/never"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0], err


def test_terrain_dataclass_rejects_a_bad_grid():
    with pytest.raises(TerrainError):
        Terrain(np.zeros((1, 5)), 0.02, (0.0, 0.0))


# --- rough-ground training curriculum ------------------------------------------------------------

def test_training_lanes_get_rougher_and_start_on_a_flat_pad():
    t = lanes((0.01, 0.03), lane_width_m=2.0, x_range_m=(-2.0, 4.0))
    for k, amplitude in enumerate((0.01, 0.03)):
        inside = t.height_at(np.array([[x, 2.0 * k + y] for x in np.linspace(1, 3.5, 30) for y in (-0.5, 0.0, 0.5)]))
        assert np.abs(inside).max() <= amplitude + 1e-9 and np.abs(inside).max() > 0.6 * amplitude
        assert t.height_at(np.array([[0.1, 2.0 * k], [-0.2, 2.0 * k + 0.2]])).tolist() == [0.0, 0.0]


def test_gap_lanes_have_trenches_of_their_width_ahead_and_behind_a_flat_pad():
    from footfall.terrain import gap_lanes

    t = gap_lanes((0.1, 0.3), lane_width_m=2.0, spacing_m=1.0, x_range_m=(-4.0, 5.0))
    for k, width in enumerate((0.1, 0.3)):
        x = np.arange(-3.0, 4.0, 0.005)
        down = t.height_at(np.stack([x, np.full_like(x, 2.0 * k)], -1)) < -0.1
        assert not down[np.abs(x) < 0.6].any()  # the start pad
        edges = np.flatnonzero(np.diff(down.astype(int)) == 1)
        runs = [np.flatnonzero(~down[e + 1:])[0] * 0.005 for e in edges]
        assert len(runs) >= 5 and np.allclose(runs, width, atol=0.021)  # trenches width wide, both ways
        assert np.allclose(np.diff(x[edges + 1][x[edges + 1] > 0]), 1.0, atol=0.021)  # every metre


def test_gap_training_plans_footsteps_off_the_trenches():
    """On gap lanes the training task plans with the evaluation's gap-aware footsteps: the shipped
    gap policy walking at 0.6 m/s over 20 cm trenches never gets a target whose foot would stand
    over one (while it is up)."""
    from footfall.controller.loop import fallen
    from footfall.controller.policy import load_policy
    from footfall.policies import resolve
    from footfall.task.config import TaskConfig, TerrainCurriculum
    from footfall.task.env import WalkingEnv

    n = 4
    env = WalkingEnv(TaskConfig(num_envs=n, num_threads=1, start_at_command=False,
                                terrain=TerrainCurriculum(levels=2, kind="gaps", max_gap_m=0.4)))
    terrain, policy, ids = env.cfg.terrain.terrain(), load_policy(resolve("ls_gaps")), torch.arange(n)
    env.terrain_level[:] = 1  # the lane of 20 cm trenches, the first at x = 0.6-0.8 m
    env._reset(ids)
    env.ctrl.set_command(ids, torch.tensor([[0.6, 0.0]] * n), torch.full((n,), 0.25), torch.zeros(n))
    foot = np.arange(-BRUCE.sole.heel_m, BRUCE.sole.toe_m + 1e-9, 0.005)  # heel to toe: the margins absorb the map's cells
    lowest, crossed = 0.0, 0
    for _ in range(150):
        env.loop.step(policy.act(env.loop.observe()))
        up = ~fallen(env.sim.state(), env.loop.terminations)
        t = env.ctrl.targets[up, :, :2].reshape(-1, 2).numpy()
        z = terrain.height_at(np.stack([t[:, None, 0] + foot, np.repeat(t[:, 1:], len(foot), 1)], -1))
        lowest = min(lowest, float(z.min())) if len(t) else lowest
        crossed = max(crossed, int((t[:, 0] > 0.8).sum()))
    assert lowest > -0.05 and crossed > 0  # targets beyond the first trench, none in it


def test_curriculum_promotes_after_a_long_walk_and_demotes_after_a_fall():
    from types import SimpleNamespace

    from footfall.task.config import TaskConfig, TerrainCurriculum
    from footfall.task.env import WalkingEnv

    env = WalkingEnv(TaskConfig(num_envs=4, num_threads=1, terrain=TerrainCurriculum(levels=3)))
    env.terrain_level[:] = torch.tensor([0, 1, 1, 2])
    env._episode_start_xy[:] = 0.0
    walked = torch.tensor([[3.0, 0.0, 0.4], [0.5, 0.0, 0.4], [3.0, 0.0, 0.4], [3.0, 0.0, 0.4]])
    fell = torch.tensor([False, False, True, False])
    env._update_levels(torch.arange(4), fell, SimpleNamespace(base_pos=walked))
    assert env.terrain_level.tolist() == [1, 1, 0, 2]  # up; stays (too short); down (fell); top stays top
    env._reset(torch.arange(4))
    assert env.sim.state().base_pos[:, 1].tolist() == pytest.approx([2.0, 2.0, 0.0, 4.0], abs=1e-3)


def test_a_height_field_with_relief_walks_like_a_plane_on_its_flat_cells():
    """MuJoCo's native CCD tilted the feet's contact normals on height-field prisms: the shipped
    LS policy drifted 0.6 m sideways in 3 s on the flat start of a gap course (a trench 4 m
    ahead). With libccd's MPR the walk on the field's flat cells is the walk on a plane."""
    from footfall.controller.policy import load_policy
    from footfall.evaluation.rollout import make_sim, rollout
    from footfall.policies import resolve

    policy = load_policy(resolve("ls"))
    ends = []
    for terrain in (None, gaps((0.05,), first_x_m=4.0, spacing_m=1.05, width_m=4.0, length_m=6.0)):
        log = rollout(policy, make_sim("mujoco", 1, policy, terrain), torch.tensor([[0.6, 0.0]]),
                      torch.full((1,), 0.25), 3.0, 0.5)
        ends.append(log.final_xy[0])
    assert not log.fell[0] and abs(ends[1][1] - ends[0][1]) < 0.05 and abs(ends[1][0] - ends[0][0]) < 0.05
