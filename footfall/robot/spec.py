"""A robot as the walking task sees it: `RobotSpec`, read from one TOML file, `robot.toml`
(docs/robots.md), that names the robot's model file (found beside it or elsewhere: robot/locate.py).
The model file holds the dynamics; the description holds the facts a model cannot: which joints
the policy drives and in what order, their gains, the legs, the sole, the nominal pose, the mirror
map, the joints held still, the footstep geometry, the motor constants and where the model comes from.
What the model says (the hips: robot/kinematics.py) is read from it, not typed, when first asked;
the values a robot may leave out are BRUCE's, scaled to it (robot/scaling.py). Both know a robot by
the attributes they read, and import nothing of this module.

Every field is checked on loading; an error names the file and the field in one line. The
description's hash goes into every checkpoint, so a policy runs only on the robot it learnt.
"""

from __future__ import annotations

import functools
import hashlib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from footfall.errors import RobotError
from footfall.robot.locate import find_model
from footfall.robot.model_xml import model_names, read_model
from footfall.robot.scaling import BASE_HEIGHT, LENGTH, REFERENCE_ROBOT, SPEED, Scale, scale_between

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
DESCRIPTION_FILE = "robot.toml"
AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0), "-z": (2, -1.0)}


@dataclass(frozen=True)
class Joint:
    name: str
    limit_rad: tuple[float, float]
    nominal_rad: float
    kp_nm_per_rad: float
    kd_nms_per_rad: float
    armature_kgm2: float
    torque_limit_nm: float


@dataclass(frozen=True)
class Leg:
    side: str  # "right" or "left"
    joints: tuple[str, ...]  # hip to ankle
    knee_body: str
    foot_body: str


Vector = tuple[float, float, float]


@dataclass(frozen=True)
class Sole:
    """The foot's sole in the foot body's frame: a plane `depth_m` below the ankle (the frame's
    origin) along `down`, reaching `toe_m` ahead and `heel_m` behind along `forward`, `width_m`
    across. `down` and `forward` are perpendicular unit vectors of any direction: the sole's frame
    (x forward, y left, z up) may be rotated in the foot body's."""

    down: Vector
    forward: Vector
    depth_m: float
    toe_m: float
    heel_m: float
    width_m: float

    @property
    def left(self) -> Vector:
        """up x forward, up = -down: the sole frame's y axis."""
        (dx, dy, dz), (fx, fy, fz) = self.down, self.forward
        return (dz * fy - dy * fz, dx * fz - dz * fx, dy * fx - dx * fy)

    def vector(self, down_m: float, forward_m: float) -> Vector:
        """A point in the foot body's frame, from its distances along the down and forward axes."""
        return tuple(down_m * d + forward_m * f for d, f in zip(self.down, self.forward))

    @property
    def point_m(self) -> Vector:
        """The point reported as the foot's position: under the ankle, on the sole."""
        return self.vector(self.depth_m, 0.0)


@dataclass(frozen=True)
class Steps:
    l_max_m: float  # the longest step, ankle to ankle
    nominal_width_m: float  # lateral separation of the feet at the nominal pose
    min_width_m: float
    reach_m: float  # the span a gap-crossing step clears


# The values a description may leave out, where in the file each is, and what kind of quantity it
# is: left out, it is BRUCE's scaled to the robot as that kind (robot/scaling.py).
SCALED = {
    "walking_base_height_m": ("walking_base_height_m", BASE_HEIGHT),
    "min_base_height_m": ("terminations.min_base_height_m", BASE_HEIGHT),
    "min_knee_height_m": ("terminations.min_knee_height_m", LENGTH),
    "max_push_velocity_mps": ("pushes.max_velocity_mps", SPEED),
    "l_max_m": ("steps.l_max_m", LENGTH),
    "min_width_m": ("steps.min_width_m", LENGTH),
    "reach_m": ("steps.reach_m", LENGTH),
}


@dataclass(frozen=True)
class Source:
    """Where the model's files are published: `{base_url}/{commit}/{folder}/{file}`, each of `files`
    with its sha256; `optional` files (visual meshes) are fetched where the source has them."""

    base_url: str
    commit: str
    folder: str
    files: tuple[tuple[str, str], ...]  # (path relative to the folder, sha256)
    optional: tuple[str, ...]

    def url(self, file: str) -> str:
        return "/".join(part.strip("/") for part in (self.base_url, self.commit, self.folder, file) if part)


LIPM_HOLD_LATERAL_GAIN = -0.125
"""BRUCE's: its CoM swings over a narrow foot, so LIPM's hold steps beyond the anchor
(docs/notes/2026-12-18-lipm-lateral-hold.md). A gain carries no size, so another robot's is not
scaled: it is measured and declared (`[hold]`, docs/robots.md)."""


@dataclass(frozen=True)
class RobotSpec:
    name: str
    description_path: Path  # the robot.toml
    model_path: Path
    total_mass_kg: float
    base_body: str
    nominal_base_height_m: float
    joints: tuple[Joint, ...]  # policy order
    legs: tuple[Leg, Leg]  # right, left
    mirror_index: tuple[int, ...]  # joint k's counterpart on the other leg
    mirror_sign: tuple[float, ...]  # -1 where a joint's angle changes sign in the mirror image
    locked_rad: tuple[tuple[str, float], ...]  # (joint, angle): model joints outside the legs, held still
    sole: Sole
    nominal_width_m: float  # lateral separation of the feet at the nominal pose
    declared: tuple[tuple[str, float], ...]  # the `SCALED` values the file gives, by attribute
    torque_constant_nm_per_a: float
    winding_resistance_ohm: float
    digest: str  # sha256 of the description file and the model's files (an MJCF's includes too)
    supersedes: tuple[str, ...] = ()
    """Digests of earlier versions of the description that describe the same robot: a policy trained
    on one of them runs on this one."""
    lipm_hold_lateral_gain: float = LIPM_HOLD_LATERAL_GAIN
    """Across the heading, the share of the feet's error from the held position that LIPM's position
    hold takes back per step (< 0: it steps beyond the anchor, as a pendulum needs)."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    @property
    def nominal_pose_rad(self) -> tuple[float, ...]:
        return tuple(j.nominal_rad for j in self.joints)

    @property
    def kp_nm_per_rad(self) -> tuple[float, ...]:
        return tuple(j.kp_nm_per_rad for j in self.joints)

    @property
    def kd_nms_per_rad(self) -> tuple[float, ...]:
        return tuple(j.kd_nms_per_rad for j in self.joints)

    @property
    def armature_kgm2(self) -> tuple[float, ...]:
        return tuple(j.armature_kgm2 for j in self.joints)

    @property
    def torque_limit_nm(self) -> tuple[float, ...]:
        return tuple(j.torque_limit_nm for j in self.joints)

    @property
    def foot_bodies(self) -> tuple[str, str]:
        return (self.legs[0].foot_body, self.legs[1].foot_body)

    @property
    def knee_bodies(self) -> tuple[str, str]:
        return (self.legs[0].knee_body, self.legs[1].knee_body)

    @property
    def scale(self) -> Scale:
        """This robot against BRUCE: what each kind of BRUCE's quantities is multiplied by (robot/scaling.py)."""
        return scale_between(self, reference_robot())

    def scaled_value(self, attribute: str) -> float:
        """A `SCALED` value: the file's, else BRUCE's scaled to this robot."""
        declared = dict(self.declared)
        if attribute in declared:
            return declared[attribute]
        ref = reference_robot()
        field, kind = SCALED[attribute]
        reference = dict(ref.declared).get(attribute)
        if reference is None:  # the rule scales BRUCE's: its description gives every one
            raise RobotError(f"{ref.description_path}: {field}: missing (the reference robot's description gives "
                             f"every value another robot may leave out)")
        return self.scale(kind, reference)

    @property
    def walking_base_height_m(self) -> float:
        """The base-height reward's target: a little lower than the nominal, knees bent."""
        return self.scaled_value("walking_base_height_m")

    @property
    def min_base_height_m(self) -> float:
        return self.scaled_value("min_base_height_m")

    @property
    def min_knee_height_m(self) -> float:
        return self.scaled_value("min_knee_height_m")

    @property
    def max_push_velocity_mps(self) -> float:
        """The largest push worth asking for, as the base's velocity change."""
        return self.scaled_value("max_push_velocity_mps")

    @property
    def max_push_impulse_ns(self) -> float:
        return self.max_push_velocity_mps * self.total_mass_kg

    @property
    def steps(self) -> Steps:
        return Steps(self.scaled_value("l_max_m"), self.nominal_width_m, self.scaled_value("min_width_m"),
                     self.scaled_value("reach_m"))

    @property
    def hip_m(self) -> tuple[Vector, Vector]:
        """(right, left): each hip in the base frame at the nominal pose, read from the model."""
        from footfall.robot.kinematics import hips_m

        return hips_m(self)

    @property
    def leg_length_m(self) -> float:
        """Hip to sole at the nominal pose: the length of Froude scaling (robot/scaling.py)."""
        return self.nominal_base_height_m + self.hip_m[0][2]


def robot_path(name_or_path: str | Path) -> Path:
    """A robot's description file: a shipped robot by name, a description file or its folder."""
    candidate = ROBOTS_DIR / str(name_or_path) / DESCRIPTION_FILE
    if "/" not in str(name_or_path) and candidate.is_file():
        return candidate
    path = Path(name_or_path)
    if path.is_dir():
        path = path / DESCRIPTION_FILE
    if not path.is_file():
        shipped = sorted(p.parent.name for p in ROBOTS_DIR.glob(f"*/{DESCRIPTION_FILE}"))
        raise RobotError(f"--robot {name_or_path}: no such robot description (shipped: {', '.join(shipped)})")
    return path


def _read(name_or_path: str | Path) -> tuple[Path, dict, "_Fields"]:
    path = robot_path(name_or_path)
    try:
        raw = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise RobotError(f"{path}: not a TOML file ({err})") from None
    f = _Fields(path)
    _check_keys(f, raw)
    return path, raw, f


def load_robot(name_or_path: str | Path = "bruce") -> RobotSpec:
    path, raw, f = _read(name_or_path)
    return _parse(f, raw, path)


@functools.lru_cache(maxsize=1)
def reference_robot() -> RobotSpec:
    """BRUCE, the robot every default is of (robot/scaling.py)."""
    return load_robot(REFERENCE_ROBOT)


def robot_source(name_or_path: str | Path) -> tuple[str, Source | None]:
    """(the robot's name, where its model's files are published), read without the model file."""
    _, raw, f = _read(name_or_path)
    return _name(f, raw), _source(f, raw)


def _name(f: "_Fields", raw: dict) -> str:
    """The robot's name: a folder's name in the model's search path and the cache (robot/locate.py)."""
    name = f.get(raw, "name", "name", str)
    if not name or name.startswith(".") or not all(c.isalnum() or c in "_-." for c in name):
        f.fail("name", f"{name!r} must be letters, digits, _, - and . (it names a folder), not starting with .")
    return name


class _Fields:
    """Reads typed fields out of the parsed file, naming the field in every error."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, field: str, rule: str):
        raise RobotError(f"{self.path}: {field}: {rule}")

    def get(self, table: dict, key: str, field: str, kind=float, default=None):
        if key not in table:
            if default is not None:
                return default
            self.fail(field, "missing")
        value = table[key]
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                self.fail(field, f"{value!r} is not a finite number")
            return float(value)
        if not isinstance(value, kind):
            self.fail(field, f"{value!r} is not a {kind.__name__}")
        return value

    def positive(self, table: dict, key: str, field: str, default=None) -> float:
        value = self.get(table, key, field, default=default)
        if value <= 0:
            self.fail(field, f"{value:g} must be > 0")
        return value

    def vector(self, table: dict, key: str, field: str, size: int) -> tuple[float, ...]:
        value = self.get(table, key, field, list)
        if len(value) != size:
            self.fail(field, f"needs {size} numbers, got {len(value)}")
        return tuple(self.get({"v": v}, "v", field) for v in value)


_GAINS = {"kp_nm_per_rad", "kd_nms_per_rad", "armature_kgm2", "torque_limit_nm"}
_KNOWN = {
    "": {"name", "model", "total_mass_kg", "base_body", "nominal_base_height_m", "walking_base_height_m",
         "joint_defaults", "joints", "mirror", "legs", "sole", "locked_rad", "steps", "terminations", "pushes",
         "motors", "source", "supersedes", "hold"},
    "joint_defaults": _GAINS, "joints": _GAINS | {"name", "limit_rad", "nominal_rad"}, "mirror": {"pairs", "negated"},
    "legs": {"side", "joints", "knee_body", "foot_body"},
    "sole": {"down_axis", "forward_axis", "quat_wxyz", "depth_m", "toe_m", "heel_m", "width_m"},
    "steps": {"l_max_m", "nominal_width_m", "min_width_m", "reach_m"},
    "terminations": {"min_base_height_m", "min_knee_height_m"}, "pushes": {"max_velocity_mps"},
    "motors": {"torque_constant_nm_per_a", "winding_resistance_ohm"}, "hold": {"lipm_lateral_gain"},
    "source": {"base_url", "commit", "folder", "files", "optional"},
}
_NAMED = {"locked_rad"}  # tables keyed by the model's names, not by fields


def _check_keys(f: _Fields, raw: dict) -> None:
    """A key this format does not have is a typo: refused, not ignored."""
    tables = [("", raw)] + [(k, v) for k, v in raw.items() if isinstance(v, dict) and k not in _NAMED]
    tables += [(f"{k}[{i}]", t) for k, v in raw.items() if isinstance(v, list) for i, t in enumerate(v)
               if isinstance(t, dict)]
    for where, table in tables:
        for key in table:
            known = _KNOWN.get(where.split("[")[0], set())
            if key not in known:
                f.fail(f"{where}.{key}" if where else key, "not a field of a robot description (docs/robots.md)")


def _parse(f: _Fields, raw: dict, path: Path) -> RobotSpec:
    name = _name(f, raw)
    source = _source(f, raw)
    model = f.get(raw, "model", "model", str)
    fetch_as = None if source is None else name if path.parent.parent == ROBOTS_DIR else str(path)
    model_path = find_model(path, name, model, fetch_as)
    defaults = f.get(raw, "joint_defaults", "joint_defaults", dict, default={})
    joints = []
    for k, table in enumerate(f.get(raw, "joints", "joints", list)):
        joint_name = f.get(table, "name", f"joints[{k}].name", str)
        where = f"joints[{k}] ({joint_name})"
        value = {**defaults, **table}
        limit = f.vector(value, "limit_rad", f"{where}.limit_rad", 2)
        if limit[0] >= limit[1]:
            f.fail(f"{where}.limit_rad", "lower must be < upper")
        nominal = f.get(value, "nominal_rad", f"{where}.nominal_rad")
        if not limit[0] <= nominal <= limit[1]:
            f.fail(f"{where}.nominal_rad", f"{nominal:g} is outside limit_rad")
        joints.append(Joint(joint_name, limit, nominal, f.positive(value, "kp_nm_per_rad", f"{where}.kp_nm_per_rad"),
                            f.get(value, "kd_nms_per_rad", f"{where}.kd_nms_per_rad"),
                            f.get(value, "armature_kgm2", f"{where}.armature_kgm2"),
                            f.positive(value, "torque_limit_nm", f"{where}.torque_limit_nm")))
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        f.fail("joints", "a joint is listed twice")
    legs = []
    raw_legs = f.get(raw, "legs", "legs", list)
    if [f.get(t, "side", f"legs[{k}].side", str) for k, t in enumerate(raw_legs)] != ["right", "left"]:
        f.fail("legs", "needs two legs, side = \"right\" then side = \"left\"")
    for k, table in enumerate(raw_legs):
        chain = tuple(f.get(table, "joints", f"legs[{k}].joints", list))
        for joint in chain:
            if joint not in names:
                f.fail(f"legs[{k}].joints", f"{joint!r} is not in joints")
        legs.append(Leg(table["side"], chain, f.get(table, "knee_body", f"legs[{k}].knee_body", str),
                        f.get(table, "foot_body", f"legs[{k}].foot_body", str)))
    if sorted(legs[0].joints + legs[1].joints) != sorted(names):
        f.fail("legs", "the two legs' joints must be the joints, each once")
    mirror_index, mirror_sign = _mirror(f, f.get(raw, "mirror", "mirror", dict), names, legs)
    locked_raw = f.get(raw, "locked_rad", "locked_rad", dict, default={})
    locked = {joint: f.get(locked_raw, joint, f"locked_rad.{joint}") for joint in locked_raw}
    for joint in locked:
        if joint in names:
            f.fail(f"locked_rad.{joint}", "a driven joint cannot be locked")
    sole = _sole(f, f.get(raw, "sole", "sole", dict))
    nominal = f.positive(raw, "nominal_base_height_m", "nominal_base_height_m")
    nominal_width = f.positive(f.get(raw, "steps", "steps", dict), "nominal_width_m", "steps.nominal_width_m")
    declared = _declared(f, raw, nominal, nominal_width)
    motors = f.get(raw, "motors", "motors", dict)
    hold = f.get(raw, "hold", "hold", dict, default={})
    lateral_gain = f.get(hold, "lipm_lateral_gain", "hold.lipm_lateral_gain", default=LIPM_HOLD_LATERAL_GAIN)
    if not -1 < lateral_gain < 1:
        f.fail("hold.lipm_lateral_gain", f"{lateral_gain:g} must be within (-1, 1)")
    tree, model_files = read_model(model_path)
    _check_names(f, model_path, model_names(tree), raw.get("base_body"), names, legs, list(locked))
    # the model file alone hashes as before includes were followed
    digest = hashlib.sha256(b"\0".join([path.read_bytes()] + [p.read_bytes() for p in model_files])).hexdigest()
    return RobotSpec(
        name=name, description_path=path, model_path=model_path,
        total_mass_kg=f.positive(raw, "total_mass_kg", "total_mass_kg"),
        base_body=f.get(raw, "base_body", "base_body", str),
        nominal_base_height_m=nominal,
        joints=tuple(joints), legs=tuple(legs), mirror_index=mirror_index, mirror_sign=mirror_sign,
        locked_rad=tuple(locked.items()),
        sole=sole, nominal_width_m=nominal_width, declared=declared,
        torque_constant_nm_per_a=f.positive(motors, "torque_constant_nm_per_a", "motors.torque_constant_nm_per_a"),
        winding_resistance_ohm=f.get(motors, "winding_resistance_ohm", "motors.winding_resistance_ohm"),
        digest=digest, supersedes=_supersedes(f, raw), lipm_hold_lateral_gain=lateral_gain)


def _unit(f: _Fields, v: tuple[float, ...], field: str) -> Vector:
    norm = math.sqrt(sum(x * x for x in v))
    if norm < 1e-9:
        f.fail(field, "is the zero vector")
    return tuple(x / norm for x in v)


def _direction(f: _Fields, table: dict, key: str) -> Vector:
    """An axis of the foot body's frame ("+x" ... "-z") or any direction (3 numbers), as a unit vector."""
    field = f"sole.{key}"
    if isinstance(table.get(key), list):
        return _unit(f, f.vector(table, key, field, 3), field)
    value = f.get(table, key, field, str)
    if value not in AXES:
        f.fail(field, f"{value!r} is not one of {', '.join(AXES)} or 3 numbers")
    i, sign = AXES[value]
    return tuple(sign if k == i else 0.0 for k in range(3))


def _sole(f: _Fields, table: dict) -> Sole:
    """The sole's frame from `quat_wxyz` (the sole frame, x forward and z up, in the foot body's
    frame) or from `down_axis` and `forward_axis`."""
    if "quat_wxyz" in table:
        if "down_axis" in table or "forward_axis" in table:
            f.fail("sole.quat_wxyz", "give quat_wxyz or down_axis and forward_axis, not both")
        w, x, y, z = _unit(f, f.vector(table, "quat_wxyz", "sole.quat_wxyz", 4), "sole.quat_wxyz")
        forward = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))
        up = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
        down = tuple(-u for u in up)
    else:
        down, forward = _direction(f, table, "down_axis"), _direction(f, table, "forward_axis")
        along = sum(d * v for d, v in zip(down, forward))
        if abs(along) > 1e-3:  # 0.06 deg from perpendicular: what a model file's rounded numbers allow
            f.fail("sole.forward_axis", "must be perpendicular to sole.down_axis")
        # exactly perpendicular (an axis pair stays as it is: 0 along)
        forward = _unit(f, tuple(v - along * d for v, d in zip(forward, down)), "sole.forward_axis")
    return Sole(down, forward, *(f.positive(table, k, f"sole.{k}") for k in ("depth_m", "toe_m", "heel_m", "width_m")))


def _declared(f: _Fields, raw: dict, nominal_m: float, nominal_width_m: float) -> tuple[tuple[str, float], ...]:
    """The `SCALED` values the file gives, each positive and within its domain."""
    out = {}
    for attribute, (field, _) in SCALED.items():
        *tables, key = field.split(".")
        if tables and tables[0] not in raw:
            continue
        table = f.get(raw, tables[0], tables[0], dict) if tables else raw
        if key in table:
            out[attribute] = f.positive(table, key, field)
    walking, fallen = out.get("walking_base_height_m"), out.get("min_base_height_m")
    if walking is not None and walking > nominal_m:
        f.fail("walking_base_height_m", f"{walking:g} must be at most nominal_base_height_m {nominal_m:g}")
    if fallen is not None and fallen >= nominal_m:
        f.fail("terminations.min_base_height_m", f"{fallen:g} must be below nominal_base_height_m {nominal_m:g}")
    if out.get("min_width_m", 0.0) > nominal_width_m:
        f.fail("steps.min_width_m", f"{out['min_width_m']:g} must be at most steps.nominal_width_m {nominal_width_m:g}")
    return tuple(out.items())


def _is_sha256(digest) -> bool:
    return isinstance(digest, str) and len(digest) == 64 and all(c in "0123456789abcdef" for c in digest)


def _supersedes(f: _Fields, raw: dict) -> tuple[str, ...]:
    digests = f.get(raw, "supersedes", "supersedes", list, default=[])
    for digest in digests:
        if not _is_sha256(digest):
            f.fail("supersedes", f"{digest!r} is not a sha256 (64 lowercase hex digits)")
    return tuple(digests)


def _source(f: _Fields, raw: dict) -> Source | None:
    if "source" not in raw:
        return None
    table = f.get(raw, "source", "source", dict)
    files = f.get(table, "files", "source.files", dict)
    optional = f.get(table, "optional", "source.optional", list, default=[])
    for file in [*files, *optional]:
        if not isinstance(file, str) or Path(file).is_absolute() or ".." in Path(file).parts or not file:
            f.fail("source.files", f"{file!r} is not a path inside the source's folder")
    for file, digest in files.items():
        if not _is_sha256(digest):
            f.fail(f"source.files.{file}", f"{digest!r} is not a sha256 (64 lowercase hex digits)")
    if f.get(raw, "model", "model", str) not in files:
        f.fail("source.files", f"must hold the model file {raw['model']}")
    return Source(f.get(table, "base_url", "source.base_url", str), f.get(table, "commit", "source.commit", str),
                  f.get(table, "folder", "source.folder", str, default=""), tuple(files.items()), tuple(optional))


def _check_names(f: _Fields, model_path: Path, model: tuple[set[str], set[str]], base_body, joints: list[str],
                 legs: list[Leg], locked: list[str]) -> None:
    bodies, model_joints = model
    if base_body not in bodies:
        f.fail("base_body", f"{base_body!r} is not a body of {model_path.name}")
    for k, joint in enumerate(joints):
        if joint not in model_joints:
            f.fail(f"joints[{k}].name", f"{joint!r} is not a joint of {model_path.name}")
    for joint in locked:
        if joint not in model_joints:
            f.fail(f"locked_rad.{joint}", f"{joint!r} is not a joint of {model_path.name}")
    for k, leg in enumerate(legs):
        for key in ("knee_body", "foot_body"):
            if getattr(leg, key) not in bodies:
                f.fail(f"legs[{k}].{key}", f"{getattr(leg, key)!r} is not a body of {model_path.name}")


def _mirror(f: _Fields, table: dict, names: list[str], legs: list[Leg]) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """The mirror map as (index, sign) over the joints: mirrored[k] = sign[k] * joints[index[k]].
    Every joint is a leg's and pairs with its counterpart on the other leg."""
    side = {joint: leg.side for leg in legs for joint in leg.joints}
    other: dict[str, str] = {}
    for k, pair in enumerate(f.get(table, "pairs", "mirror.pairs", list)):
        if not isinstance(pair, list) or len(pair) != 2:
            f.fail(f"mirror.pairs[{k}]", "needs two joint names")
        for a, b in (pair, pair[::-1]):
            if a not in names:
                f.fail(f"mirror.pairs[{k}]", f"{a!r} is not in joints")
            if other.get(a, b) != b:
                f.fail(f"mirror.pairs[{k}]", f"{a!r} is paired twice: the map is not an involution")
            other[a] = b
        if side[pair[0]] == side[pair[1]]:
            f.fail(f"mirror.pairs[{k}]", f"pairs two joints of the {side[pair[0]]} leg")
    for name in names:
        if name not in other:
            f.fail("mirror.pairs", f"{name!r} is not paired: every leg joint needs its counterpart on the other leg")
    negated = f.get(table, "negated", "mirror.negated", list, default=[])
    for name in negated:
        if name not in names:
            f.fail("mirror.negated", f"{name!r} is not in joints")
        if other[name] not in negated:
            f.fail("mirror.negated", f"{name!r} changes sign but its counterpart {other[name]!r} does not")
    index = tuple(names.index(other[n]) for n in names)
    return index, tuple(-1.0 if n in negated else 1.0 for n in names)
