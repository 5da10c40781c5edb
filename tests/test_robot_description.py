"""Robot descriptions (robot/spec.py): BRUCE as one, the MJCF-only test biped as another, the
checks that refuse a bad one, the policy's record of its robot, and the walking bar's scale."""

import math
import shutil
from pathlib import Path

import pytest
import torch

from footfall.cli import main
from footfall.controller.policy import checkpoint_robot, load_policy, policy_from_checkpoint, read_checkpoint, robot_record
from footfall.errors import PolicyError, RobotError
from footfall.evaluation.walking_bar import COMMANDS, bar_commands, run_check, walking_bar
from footfall.policies import SHIPPED, resolve
from footfall.robot.scaling import Scale
from footfall.robot.spec import load_robot
from footfall.evaluation.robot_check import compare_models, mujoco_model, pybullet_model

BIPED = Path(__file__).parent / "data" / "biped"
BRUCE = load_robot("bruce")

# An LS policy trained before robot descriptions existed (shipped as ls_gaps until 2026-12-22; its
# metadata has no robot record), kept to pin that the description changed no physics: its walking-bar
# rows (mean v_x [m/s], footstep error [m], drift [m]) over 6 s in MuJoCo, computed with the code
# before robot descriptions existed (the parent of commit 7c2d272, which brought them).
BEFORE_ROBOTS = Path(__file__).parent / "data" / "policies" / "ls_gaps_before_robots" / "policy.pt"
BEFORE = {"stand": (-0.019521875, 0.0053975, 0.07934),
          "vx0.5": (0.43934, 0.01573125, 1.75796),
          "left0.2": (-0.013690625, 0.011111875, 0.65612)}


def test_a_policy_walks_as_before_the_robot_description():
    rows = {r["command"]: r for r in run_check(str(BEFORE_ROBOTS), seconds=6.0)["results"]}
    for command, before in BEFORE.items():
        r = rows[command]
        assert (r["mean_vx_mps"], r["footstep_error_mean_m"], r["drift_m"]) == pytest.approx(before, abs=1e-6)
        assert not r["fell"] and r["steps"] == 16


def test_policies_from_before_robots_were_recorded_are_bruce():
    policy = load_policy(BEFORE_ROBOTS)
    assert "robot" not in policy.meta and policy.robot == BRUCE


def _biped_copy(tmp_path: Path, replace: tuple[str, str] | None = None) -> Path:
    folder = tmp_path / "biped"
    shutil.copytree(BIPED, folder)
    if replace is not None:
        text = (folder / "robot.toml").read_text()
        assert replace[0] in text
        (folder / "robot.toml").write_text(text.replace(*replace))
    return folder


BROKEN = {
    "a missing joint": (('[[joints]]\nname = "ankle_r"\nlimit_rad = [-1.0, 1.0]\nnominal_rad = 0.0\n', ""),
                        "legs[0].joints: 'ankle_r' is not in joints"),
    "a joint the model lacks": (('"knee_r"', '"knee_x"'),
                                "joints[2].name: 'knee_x' is not a joint of biped.xml"),
    "a mirror map that is not an involution": (('["knee_r", "knee_l"], ["ankle_r", "ankle_l"]',
                                                '["knee_r", "knee_l"], ["ankle_r", "knee_l"]'),
                                               "mirror.pairs[3]: 'knee_l' is paired twice: the map is not an involution"),
    "a foot body that does not exist": (('foot_body = "foot_r"', 'foot_body = "toe_r"'),
                                        "legs[0].foot_body: 'toe_r' is not a body of biped.xml"),
    "a sole axis that is no axis": (('down_axis = "-z"', 'down_axis = "down"'), "sole.down_axis: 'down' is not one of"),
    "a misspelt field": (("kp_nm_per_rad = 200.0", "kp_nm_per_radian = 200.0"),
                         "joint_defaults.kp_nm_per_radian: not a field of a robot description"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_description_is_a_one_line_error_naming_its_field(case, tmp_path, capsys):
    replace, message = BROKEN[case]
    folder = _biped_copy(tmp_path, replace)
    with pytest.raises(RobotError, match=message.replace("[", r"\[").replace("]", r"\]")) as err:
        load_robot(folder)
    assert "\n" not in str(err.value)
    capsys.readouterr()
    assert main(["robot", "check", str(folder)]) == 2
    err_text = capsys.readouterr().err
    assert err_text.count("\n") == 1 and message in err_text


def test_an_unknown_robot_is_a_one_line_error(capsys):
    assert main(["robot", "check", "no_such_robot"]) == 2
    assert "no such robot description (shipped: berkeley_humanoid, bruce)" in capsys.readouterr().err


@pytest.mark.parametrize("robot", [BRUCE, load_robot(BIPED)], ids=["bruce-urdf", "biped-mjcf"])
def test_mujoco_and_pybullet_build_the_same_model_of_every_body_and_joint(robot):
    """Every body's mass, centre of mass and principal inertia, every joint's axis, limits and
    origin: one model file (an MJCF converted for PyBullet), one model in both simulators."""
    mj, bullet = mujoco_model(robot), pybullet_model(robot)
    assert mj.bodies.keys() == bullet.bodies.keys() and len(mj.joints) >= robot.num_joints
    assert compare_models(robot, mj, bullet) == []


def test_robot_check_passes_the_biped_and_names_what_is_wrong(tmp_path, capsys):
    assert main(["robot", "check", str(BIPED)]) == 0
    assert "test_biped: ready to train" in capsys.readouterr().out
    heavy = _biped_copy(tmp_path, ("total_mass_kg = 9.6", "total_mass_kg = 12.0"))
    assert main(["robot", "check", str(heavy)]) == 1
    assert "wrong: total_mass_kg 12: the model weighs 9.600 kg" in capsys.readouterr().out


def test_a_policy_runs_only_on_the_robot_and_description_it_learnt(tmp_path):
    ckpt = read_checkpoint(resolve("ls"))
    with pytest.raises(PolicyError, match="trained for robot 'bruce', not 'test_biped'"):
        policy_from_checkpoint(ckpt, "ls", load_robot(BIPED))
    meta = {**ckpt["meta"], "robot": {"name": "bruce", "description": "x", "digest": "0" * 64}}
    with pytest.raises(PolicyError, match="trained on another description of bruce .*: its model or robot.toml changed"):
        checkpoint_robot(meta, "ls")
    meta["robot"]["digest"] = BRUCE.digest
    assert checkpoint_robot(meta, "ls") == BRUCE


def test_a_shipped_robot_is_recorded_by_name_so_shipped_policies_hold_on_every_install():
    assert robot_record(BRUCE) == {"name": "bruce", "description": "bruce", "digest": BRUCE.digest}
    assert robot_record(load_robot(BIPED))["description"] == str(BIPED.resolve())  # not shipped: its folder
    for name in SHIPPED:
        record = read_checkpoint(resolve(name))["meta"].get("robot", {})
        assert not Path(str(record.get("description", ""))).is_absolute(), name


def test_the_mirror_map_is_derived_from_the_description():
    names = BRUCE.joint_names
    assert [names[k] for k in BRUCE.mirror_index] == [n[:-1] + {"r": "l", "l": "r"}[n[-1]] for n in names]
    assert [names[k] for k, s in enumerate(BRUCE.mirror_sign) if s < 0] == ["hip_yaw_r", "hip_roll_r",
                                                                           "hip_yaw_l", "hip_roll_l"]


def test_the_walking_bar_scales_by_froude_number():
    assert BRUCE.scale == Scale() and bar_commands(BRUCE.scale) == COMMANDS
    scale = Scale(4.0)  # legs four times as long: speeds and step durations twice, lengths four times
    assert [c[1:] for c in bar_commands(scale)] == [(2 * vx, 2 * vy, 2 * t_d) for _, vx, vy, t_d in COMMANDS]
    rows = [{"command": name, "vx_mps": vx, "vy_mps": vy, "step_duration_s": t_d, "fell": False,
             "fall_time_s": math.inf, "step_vx_mae_mps": 0.09, "footstep_error_mean_m": 0.07, "drift_m": 0.7}
            for name, vx, vy, t_d in bar_commands(scale)]
    checks = {c["key"]: c for c in walking_bar({"planner": "ls", "results": rows, "leg_length_ratio": 4.0})}
    assert checks["velocity_mae_mps"]["criterion"] == "step velocity MAE at 1 m/s, T_d 0.5 s [m/s]"
    assert checks["velocity_mae_mps"]["limit"] == pytest.approx(0.10) and checks["velocity_mae_mps"]["passed"]
    assert checks["footstep_error_m"]["limit"] == pytest.approx(0.08) and checks["footstep_error_m"]["passed"]
    assert checks["stand_drift_m"]["limit"] == pytest.approx(0.8) and checks["stand_drift_m"]["passed"]
    assert not walking_bar({"planner": "ls", "results": rows})[-1]["passed"]  # at BRUCE's scale: too far
    assert load_robot(BIPED).scale.length_ratio == pytest.approx((0.48 - 0.02) / (0.42 - 0.039765))


def test_an_mjcf_joint_a_urdf_cannot_hold_is_refused(tmp_path):
    from footfall.robot.pybullet_model import source_urdf

    folder = _biped_copy(tmp_path)
    xml = (folder / "biped.xml").read_text().replace('<joint name="knee_r" class="leg" range="-2.0 0.1"/>',
                                                     '<joint name="knee_r" class="leg" range="-2.0 0.1" pos="0 0 0.01"/>')
    (folder / "biped.xml").write_text(xml)
    with pytest.raises(RobotError, match="joint 'knee_r' is away from its body's origin"):
        source_urdf(load_robot(folder))


def test_another_robot_trains_and_its_checkpoint_names_it(tmp_path, capsys):
    """The MJCF-only biped, four joints a leg, through `footfall train --robot PATH`: its own
    observation size and gains, and a policy that runs on it and on nothing else."""
    run = tmp_path / "run"
    args = ["train", "--robot", str(BIPED), "--run-dir", str(run), "--iterations", "1", "--num-envs", "4",
            "--num-threads", "1", "--ppo.num-steps-per-env", "4", "--ppo.num-mini-batches", "1",
            "--ppo.num-learning-epochs", "1", "--check-every", "0"]
    assert main(args) == 0
    biped = load_robot(BIPED)
    meta = read_checkpoint(run / "checkpoint.pt")["meta"]
    assert meta["robot"] == {"name": "test_biped", "description": str(BIPED.resolve()), "digest": biped.digest}
    assert meta["obs_dim"] == 33 + 2 * 8 and meta["joints"] == list(biped.joint_names)
    assert list(meta["task"]["physics"]["kp_nm_per_rad"]) == [125.0] * 8  # 5/8 of the description's 200
    policy = load_policy(run / "checkpoint.pt")
    assert policy.robot == biped and policy.act(torch.zeros(3, meta["obs_dim"])).shape == (3, 8)
    with pytest.raises(PolicyError, match="trained for robot 'test_biped', not 'bruce'"):
        load_policy(run / "checkpoint.pt", BRUCE)


def test_train_refuses_an_unknown_robot_in_one_line_and_writes_nothing(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--robot", str(tmp_path / "nowhere"), "--run-dir", str(run), "--iterations", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such robot description" in err and not run.exists()
