"""Models loaded as their files are: found beside the description, on FOOTFALL_ROBOT_PATH or in the
user cache; `<include>`s followed; absent visual meshes dropped and absent collision meshes refused;
joints outside the legs locked at their angles; a sole turned in its foot frame (the Berkeley
Humanoid's, read from Menagerie's unchanged MJCF in ../shared/robots); a mirror map that leaves a
leg joint unpaired refused."""

import shutil
import struct
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from footfall.cli import main
from footfall.errors import RobotError
from footfall.evaluation.robot_check import compare_models, mujoco_model, pybullet_model
from footfall.robot.spec import ROBOTS_DIR, load_robot
from footfall.sim.mujoco_batch import MujocoBatch
from footfall.sim.mujoco_model import build_model
from footfall.sim.pybullet_backend import PyBulletSim

BIPED = Path(__file__).parent / "data" / "biped"


@pytest.fixture
def nowhere(tmp_path, monkeypatch):
    """No model anywhere but beside the description: an empty robot path and an empty cache."""
    monkeypatch.setenv("FOOTFALL_ROBOT_PATH", str(tmp_path / "robot_path"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path


def _biped(tmp_path: Path, toml: tuple[str, str] | None = None, xml: tuple[str, str] | None = None) -> Path:
    folder = tmp_path / "biped"
    shutil.copytree(BIPED, folder)
    for name, replace in (("robot.toml", toml), ("biped.xml", xml)):
        if replace is not None:
            text = (folder / name).read_text()
            assert replace[0] in text
            (folder / name).write_text(text.replace(*replace))
    return folder


def _one_line_exit_2(capsys, args: list[str], message: str) -> None:
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


# --- where a model is found -------------------------------------------------------------------------

def test_a_model_is_found_beside_its_description_then_on_the_robot_path_then_in_the_cache(nowhere, monkeypatch):
    description = nowhere / "description"
    description.mkdir()
    shutil.copy(BIPED / "robot.toml", description)
    on_path = [nowhere / "a", nowhere / "b"]
    cache = nowhere / "cache" / "footfall" / "robots" / "test_biped"
    monkeypatch.setenv("FOOTFALL_ROBOT_PATH", ":".join(map(str, on_path)))
    places = [description, on_path[1] / "test_biped", cache]  # the first robot path folder holds none
    for place in places:
        place.mkdir(parents=True, exist_ok=True)
        shutil.copy(BIPED / "biped.xml", place)
    for place in places:
        robot = load_robot(description)
        assert robot.model_path == place / "biped.xml" and robot.description_path == description / "robot.toml"
        (place / "biped.xml").unlink()


def test_a_model_not_found_is_one_line_naming_where_it_looked_and_the_command_that_gets_it(nowhere, capsys):
    cache = nowhere / "cache" / "footfall" / "robots" / "berkeley_humanoid"
    for args in (["robot", "check", "berkeley_humanoid"],
                 ["train", "--robot", "berkeley_humanoid", "--run-dir", str(nowhere / "run"), "--iterations", "1"]):
        _one_line_exit_2(capsys, args, f"{ROBOTS_DIR / 'berkeley_humanoid' / 'robot.toml'}: model berkeley_humanoid.xml "
                         f"is neither beside it, nor in a berkeley_humanoid/ folder of FOOTFALL_ROBOT_PATH "
                         f"({nowhere / 'robot_path'}), nor in the cache {cache}: "
                         f"`footfall robot fetch berkeley_humanoid` gets it")
    assert not (nowhere / "run").exists()
    (BIPED_COPY := nowhere / "mine").mkdir()
    shutil.copy(BIPED / "robot.toml", BIPED_COPY)  # no [source]: nothing to fetch
    _one_line_exit_2(capsys, ["robot", "check", str(BIPED_COPY)], "put it in one of those places")


def test_the_cache_honours_xdg_cache_home(monkeypatch, tmp_path):
    from footfall.robot.locate import cache_dir

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir("x") == tmp_path / "footfall" / "robots" / "x"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_dir("x") == Path.home() / ".cache" / "footfall" / "robots" / "x"


# --- includes and meshes ----------------------------------------------------------------------------

def _split_into_includes(folder: Path) -> None:
    """The biped with its defaults and its left leg in included files, one of them nested."""
    text = (folder / "biped.xml").read_text()
    defaults = text[text.index("  <default>"):text.index("\n  </default>\n") + len("\n  </default>\n")]
    leg = text[text.index('      <body name="hip_l"'):text.index("    </body>\n  </worldbody>")]
    foot = leg[leg.index('            <body name="foot_l"'):leg.index("          </body>\n        </body>\n      </body>")]
    (folder / "parts").mkdir()
    (folder / "parts" / "defaults.xml").write_text(f"<mujoco>\n{defaults}</mujoco>\n")
    (folder / "parts" / "left_foot.xml").write_text(f"<mujoco>\n{foot}</mujoco>\n")
    # MuJoCo reads every include relative to the main file's folder, a nested one too
    (folder / "parts" / "left_leg.xml").write_text(
        "<mujoco>\n" + leg.replace(foot, '<include file="parts/left_foot.xml"/>\n') + "</mujoco>\n")
    (folder / "biped.xml").write_text(text.replace(defaults, '  <include file="parts/defaults.xml"/>\n')
                                      .replace(leg, '<include file="parts/left_leg.xml"/>\n'))


def test_included_files_are_followed_when_names_are_checked_and_hashed(tmp_path, capsys):
    whole = load_robot(BIPED)
    folder = _biped(tmp_path)
    _split_into_includes(folder)
    robot = load_robot(folder)  # the left leg's joints and bodies are in the included files
    assert robot.joint_names == whole.joint_names
    assert compare_models(robot, mujoco_model(robot), pybullet_model(robot)) == []
    np.testing.assert_array_equal(build_model(robot).body_mass, build_model(whole).body_mass)
    foot = folder / "parts" / "left_foot.xml"
    foot.write_text(foot.read_text().replace('mass="0.3"', 'mass="0.31"'))
    assert load_robot(folder).digest != robot.digest  # an included file is part of the model
    foot.write_text(foot.read_text().replace('name="ankle_l"', 'name="ankle_x"'))
    _one_line_exit_2(capsys, ["robot", "check", str(folder)], "joints[7].name: 'ankle_l' is not a joint of biped.xml")


def _tetrahedron_stl(path: Path) -> None:
    corners = [(0, 0, 0), (0.05, 0, 0), (0, 0.05, 0), (0, 0, 0.05)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    data = b"\0" * 80 + struct.pack("<I", len(faces))
    for face in faces:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *corners[k]) for k in face) + b"\0\0"
    path.write_bytes(data)


_SHELL_MESH = ('<compiler angle="radian"/>', '<compiler angle="radian" meshdir="meshes"/>\n'
               '  <asset><mesh name="shell" file="shell.stl"/></asset>')


@pytest.mark.parametrize("present", [False, True], ids=["absent", "present"])
def test_a_visual_mesh_is_dropped_where_its_file_is_absent_and_the_physics_stays(tmp_path, present):
    visual = ('<geom type="sphere" size="0.03" pos="0 0 0.2" contype="0" conaffinity="0"/>',
              '<geom type="mesh" mesh="shell" contype="0" conaffinity="0" density="0" group="2"/>')
    folder = _biped(tmp_path)
    text = (folder / "biped.xml").read_text().replace(*_SHELL_MESH).replace(*visual)
    (folder / "biped.xml").write_text(text)
    if present:
        (folder / "meshes").mkdir()
        _tetrahedron_stl(folder / "meshes" / "shell.stl")
    robot = load_robot(folder)
    model = build_model(robot)
    assert model.nmesh == int(present)
    np.testing.assert_array_equal(model.body_mass, build_model(load_robot(BIPED)).body_mass)
    assert compare_models(robot, mujoco_model(robot), pybullet_model(robot)) == []


def test_a_collision_mesh_whose_file_is_absent_is_an_error_naming_it(tmp_path, capsys):
    folder = _biped(tmp_path)
    text = (folder / "biped.xml").read_text().replace(*_SHELL_MESH).replace(
        '<geom type="box" size="0.08 0.12 0.08" pos="0 0 0.06"/>', '<geom type="mesh" mesh="shell"/>')
    (folder / "biped.xml").write_text(text)
    _one_line_exit_2(capsys, ["robot", "check", str(folder)],
                     f"collision mesh 'shell': its file {folder / 'meshes' / 'shell.stl'} does not exist")
    (folder / "meshes").mkdir()
    _tetrahedron_stl(folder / "meshes" / "shell.stl")
    _one_line_exit_2(capsys, ["robot", "check", str(folder)],  # MuJoCo collides with it, a URDF for PyBullet cannot
                     "body 'pelvis' collides with a mesh geom; the URDF for PyBullet holds primitives only")


# --- joints outside the legs ------------------------------------------------------------------------

_ARM = ('      <body name="hip_r"', '      <body name="arm" pos="0 -0.14 0.1" quat="0.9 0.3 0 0.1">\n'
        '        <inertial pos="0 0 -0.1" mass="0.6" diaginertia="0.004 0.004 0.0005"/>\n'
        '        <joint name="shoulder" axis="0 1 1" range="-2 2"/>\n'
        '        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02"/>\n'
        '      </body>\n      <body name="hip_r"')


def _arm_pose(xml: Path, angle: float | None) -> tuple[np.ndarray, np.ndarray]:
    """The arm body's position and orientation in the pelvis frame, the shoulder at `angle`."""
    m = mujoco.MjSpec.from_file(str(xml))
    for a in list(m.actuators):
        m.delete(a)
    model = m.compile()
    d = mujoco.MjData(model)
    if angle is not None:
        d.qpos[model.joint("shoulder").qposadr[0]] = angle
    mujoco.mj_kinematics(model, d)
    pelvis, arm = model.body("pelvis").id, model.body("arm").id
    rot = d.xmat[pelvis].reshape(3, 3)
    return rot.T @ (d.xpos[arm] - d.xpos[pelvis]), rot.T @ d.xmat[arm].reshape(3, 3)


def test_a_joint_neither_driven_nor_locked_is_refused(tmp_path, capsys):
    folder = _biped(tmp_path, xml=_ARM)
    _one_line_exit_2(capsys, ["robot", "check", str(folder)],
                     "joint 'shoulder' is neither driven ([[joints]]) nor locked (locked_rad): it would hang loose")
    for toml, message in ((("[mirror]", "[locked_rad]\nknee_r = 0.5\n\n[mirror]"), "locked_rad.knee_r: a driven joint"),
                          (("[mirror]", "[locked_rad]\nelbow = 0.5\n\n[mirror]"), "locked_rad.elbow: 'elbow' is not a joint")):
        _one_line_exit_2(capsys, ["robot", "check", str(_biped(tmp_path / message[:14], toml, _ARM))], message)


@pytest.mark.parametrize("kind", ["mjcf", "mjcf, pivot off the body's origin", "urdf"])
def test_a_locked_joint_holds_its_body_where_the_joint_put_it_in_both_simulators(tmp_path, kind):
    from footfall.robot.mjcf_to_urdf import mjcf_to_urdf

    arm = _ARM if "pivot" not in kind else (_ARM[0], _ARM[1].replace('axis="0 1 1"', 'axis="0 1 1" pos="0 0.02 0.05"'))
    folder = _biped(tmp_path, ("[mirror]", "[locked_rad]\nshoulder = 0.7\n\n[mirror]"), arm)
    expected = _arm_pose(folder / "biped.xml", 0.7)
    if kind == "urdf":  # the same robot as a URDF with a revolute shoulder: PyBullet reads the file itself
        (folder / "biped.urdf").write_text(mjcf_to_urdf(mujoco.MjSpec.from_file(str(folder / "biped.xml")),
                                                        folder / "biped.xml"))
        toml = folder / "robot.toml"
        toml.write_text(toml.read_text().replace('model = "biped.xml"', 'model = "biped.urdf"'))
    robot = load_robot(folder)
    assert robot.locked_rad == (("shoulder", 0.7),)
    mj, bullet = mujoco_model(robot), pybullet_model(robot)
    assert "shoulder" not in mj.joints and "shoulder" not in bullet.joints
    assert compare_models(robot, mj, bullet) == []
    arm = mj.bodies["arm"]  # at the zero configuration with the base at the origin
    np.testing.assert_allclose(arm.pos_m, expected[0], atol=1e-7)
    got = np.zeros(9)
    mujoco.mju_quat2Mat(got, arm.quat_wxyz)
    np.testing.assert_allclose(got.reshape(3, 3), expected[1], atol=1e-7)
    assert not np.allclose(expected[1], _arm_pose(folder / "biped.xml", None)[1])  # the angle turned it


# --- the mirror map ---------------------------------------------------------------------------------

UNPAIRED = {
    "bruce without its hip-yaw pair": ("bruce", ('pairs = [["hip_yaw_r", "hip_yaw_l"], ', "pairs = ["),
                                       "mirror.pairs: 'hip_yaw_r' is not paired: every leg joint needs its counterpart "
                                       "on the other leg"),
    "the biped pairing one leg's joints": ("biped", ('["knee_r", "knee_l"], ["ankle_r", "ankle_l"]',
                                                     '["knee_r", "ankle_r"], ["knee_l", "ankle_l"]'),
                                           "mirror.pairs[2]: pairs two joints of the right leg"),
}


@pytest.mark.parametrize("case", list(UNPAIRED))
def test_a_mirror_map_that_leaves_a_leg_joint_unpaired_is_refused(case, tmp_path, capsys):
    robot, replace, message = UNPAIRED[case]
    folder = tmp_path / robot
    shutil.copytree(ROBOTS_DIR / "bruce" if robot == "bruce" else BIPED, folder)
    text = (folder / "robot.toml").read_text()
    assert replace[0] in text
    (folder / "robot.toml").write_text(text.replace(*replace))
    _one_line_exit_2(capsys, ["robot", "check", str(folder)], message)


# --- the sole's frame -------------------------------------------------------------------------------

SOLE_ERRORS = {
    "axes not perpendicular": (('forward_axis = "+x"', "forward_axis = [1.0, 0.0, -0.1]"),
                               "sole.forward_axis: must be perpendicular to sole.down_axis"),
    "a quaternion and axes": (('down_axis = "-z"', 'down_axis = "-z"\nquat_wxyz = [1.0, 0.0, 0.0, 0.0]'),
                              "sole.quat_wxyz: give quat_wxyz or down_axis and forward_axis, not both"),
    "a zero quaternion": (('down_axis = "-z"\nforward_axis = "+x"', "quat_wxyz = [0, 0, 0, 0]"),
                          "sole.quat_wxyz: is the zero vector"),
}


@pytest.mark.parametrize("case", list(SOLE_ERRORS))
def test_a_sole_frame_that_is_no_frame_is_refused(case, tmp_path):
    replace, message = SOLE_ERRORS[case]
    with pytest.raises(RobotError, match=message.replace("[", r"\[")):
        load_robot(_biped(tmp_path, replace))


def test_a_sole_as_a_quaternion_or_as_any_axis_pair_is_the_same_sole(tmp_path, berkeley):
    folder = tmp_path / "berkeley"
    folder.mkdir()
    text = (ROBOTS_DIR / "berkeley_humanoid" / "robot.toml").read_text()
    quat = "quat_wxyz = [0.45452, -0.541675, -0.541675, -0.45452]"
    assert quat in text
    # the foot box's own axes in the ankle frame, as a model file rounds them: long axis forward, normal up
    (folder / "robot.toml").write_text(text.replace(quat, "down_axis = [0.0, -0.98481, 0.17365]\n"
                                                          "forward_axis = [0.0, 0.17365, 0.98481]"))
    by_axes = load_robot(folder)
    np.testing.assert_allclose(by_axes.sole.down, berkeley.sole.down, atol=2e-5)
    np.testing.assert_allclose(by_axes.sole.forward, berkeley.sole.forward, atol=2e-5)
    assert by_axes.model_path == berkeley.model_path  # found on the robot path, not beside its toml


def test_the_berkeley_soles_are_the_bottoms_of_its_foot_boxes_flat_and_forward_at_the_nominal_pose(berkeley):
    """The description's sole against the unchanged MJCF's own foot box (class foot1), at the
    model's home keyframe: the soles' middles are the boxes' bottom faces' middles, on the ground,
    the feet head forward."""
    raw = mujoco.MjSpec.from_file(str(berkeley.model_path))
    for geom in [g for g in raw.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH]:
        raw.delete(geom)
    for mesh in list(raw.meshes):
        raw.delete(mesh)
    rm = raw.compile()
    rd = mujoco.MjData(rm)
    mujoco.mj_resetDataKeyframe(rm, rd, rm.key("home").id)
    rd.qpos[2] = berkeley.nominal_base_height_m
    mujoco.mj_kinematics(rm, rd)
    sim = MujocoBatch(berkeley, 1, num_threads=1)
    state = sim.state()
    sole = berkeley.sole
    for k, foot in enumerate(berkeley.foot_bodies):
        box = next(g for g in range(rm.ngeom) if rm.geom_bodyid[g] == rm.body(foot).id
                   and rm.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX)
        axes = rd.geom_xmat[box].reshape(3, 3)
        bottom = rd.geom_xpos[box] - rm.geom_size[box][2] * axes[:, 2]
        middle = state.foot_pos[0, k].numpy() + (sole.toe_m - sole.heel_m) / 2 * axes[:, 0]
        np.testing.assert_allclose(middle, bottom, atol=2e-4)  # the description's numbers have 4 digits
        assert abs(bottom[2]) < 5e-4  # on the ground at the nominal base height
        assert 2 * rm.geom_size[box][0] == pytest.approx(sole.toe_m + sole.heel_m, abs=1e-4)
        assert 2 * rm.geom_size[box][1] == pytest.approx(sole.width_m)
    assert torch.all(state.foot_yaw.abs() < 0.01)  # the hip rotation's 0.071 rad leaves the feet nearly straight
    assert state.foot_force_z.shape == (1, 2)


def test_the_berkeley_humanoid_loads_as_its_file_is_the_same_in_both_simulators(berkeley, capsys):
    mj, bullet = mujoco_model(berkeley), pybullet_model(berkeley)
    assert len(mj.bodies) == 13 and compare_models(berkeley, mj, bullet) == []
    assert sum(b.mass_kg for b in mj.bodies.values()) == pytest.approx(berkeley.total_mass_kg, abs=1e-3)
    gen = torch.Generator().manual_seed(0)
    lo, hi = (torch.tensor([j.limit_rad[i] for j in berkeley.joints]) for i in (0, 1))
    q = lo + (hi - lo) * torch.rand(4, berkeley.num_joints, generator=gen)
    quat = torch.nn.functional.normalize(torch.randn(4, 4, generator=gen), dim=-1)
    base = torch.tensor([[0.1, -0.2, 1.0]]).repeat(4, 1)
    mjs, pbs = MujocoBatch(berkeley, 4, num_threads=1), PyBulletSim(berkeley, 4)
    try:
        for sim in (mjs, pbs):
            sim.set_state(torch.arange(4), base, quat, q)
        a, b = mjs.state(), pbs.state()
        for field in ("foot_pos", "foot_yaw", "com_pos", "knee_height"):
            np.testing.assert_allclose(getattr(a, field).numpy(), getattr(b, field).numpy(), atol=1e-3)
    finally:
        pbs.close()


def test_footfall_robot_check_calls_the_berkeley_humanoid_ready_to_train(berkeley, capsys):
    assert main(["robot", "check", "berkeley_humanoid"]) == 0
    out = capsys.readouterr().out
    assert "berkeley_humanoid: 13 bodies, 12 driven joints, 16.057 kg" in out and "ready to train" in out


def test_a_policy_records_a_shipped_robot_by_name_wherever_its_model_is(berkeley, nowhere):
    from footfall.controller.policy import checkpoint_robot, robot_record
    from footfall.errors import PolicyError

    record = robot_record(berkeley)  # the model on the robot path, the description shipped
    assert record == {"name": "berkeley_humanoid", "description": "berkeley_humanoid", "digest": berkeley.digest}
    with pytest.raises(PolicyError, match="trained for robot 'berkeley_humanoid', which cannot be loaded: .*"
                                          "`footfall robot fetch berkeley_humanoid` gets it"):
        checkpoint_robot({"robot": record}, "policy.pt")  # no model anywhere now
