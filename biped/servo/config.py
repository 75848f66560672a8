"""The robot's servo configuration (``config/servos.yaml``): find, read, validate, describe.

Which file (:func:`locate_config`): ``--config``, else ``$BIPED_CONFIG``, else
``./config/servos.yaml``, else the OP3 config packaged in ``biped/robots/`` (copies of the
repository's ``config/`` files, so that a plain install finds its default).

Every rule broken raises :class:`biped.errors.ConfigError` naming the file, the line and
the key (``servos[3].id``), the rule and what would be valid.  The file's layout is
documented in the comments of ``config/servos.yaml``; in short:

- ``name``: the robot's name (text, optional).
- ``bus``: ``port`` (device path), ``baudrate`` (bit/s, one the SDK can open and every servo
  supports), ``protocol`` (1.0 or 2.0).
- ``proportions``: a name known to :mod:`biped.synthesis.proportions` ("op3", "human") or a mapping
  of its lengths in metres.
- ``rest_pose``: skeleton dof -> degrees (clinical signs); dofs left out are 0.
- ``not_driven``: skeleton dofs the robot lacks.  Every dof is either followed by a servo or
  listed here.
- ``servos``: list of ``{joint, id, model, dof, sign, offset, min, max, speed_limit}``;
  joint angle (deg, from the servo's zero position) = ``sign * dof_angle + offset``;
  ``min``/``max`` bound the joint angle; ``speed_limit`` in deg/s.
- ``imu``: optional ``{id, model}``, the IMU on the servo bus (the OP3's OpenCR board, id
  200, model ``OpenCR``); it also switches the servos' power on.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from biped.synthesis import skeleton
from biped.errors import ConfigError, InputError, UsageError
from biped.protocol.packets import MAX_ID
from biped.synthesis.proportions import Proportions, load_proportions
from biped.imu.opencr import IMU_MODELS, DeviceSpec, imu_model_by_name
from biped.servo.models import BAUD_CODES, ModelSpec, model_by_name, model_names
from biped.yamlio import YamlList, YamlMap, read_yaml

__all__ = ["BusConfig", "ImuSpec", "ServoSpec", "RobotConfig", "ConfigSource", "default_config_path",
           "locate_config", "load_config", "packaged_config", "packaged_config_names",
           "SDK_BAUDRATES", "TOP_KEYS", "SERVO_KEYS", "BUS_KEYS"]

# dynamixel_sdk.PortHandler.getCFlagBaud accepts exactly these (SDK 4.x); anything else
# makes setupPort fail.  Kept here as data so a config check needs no serial port.
SDK_BAUDRATES: tuple[int, ...] = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000,
                                  576000, 921600, 1000000, 1152000, 2000000, 2500000,
                                  3000000, 3500000, 4000000)

TOP_KEYS = ("name", "bus", "proportions", "body", "rest_pose", "not_driven", "servos", "imu")
IMU_KEYS = ("id", "model")
BUS_KEYS = ("port", "baudrate", "protocol")
SERVO_KEYS = ("joint", "id", "model", "dof", "sign", "offset", "min", "max", "speed_limit")
_JOINT_RE = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class BusConfig:
    port: str
    baudrate: int
    protocol: float


@dataclass(frozen=True)
class ServoSpec:
    """One servo of the config.  Angles in degrees, the servo's own angle from its zero
    position (``model.zero_position``); ``speed_limit_dps`` in deg/s."""

    joint: str
    id: int
    model: ModelSpec
    dof: str | None
    sign: int
    offset_deg: float
    min_deg: float
    max_deg: float
    speed_limit_dps: float
    rest_deg: float
    line: int
    offset_line: int | None = None

    @property
    def min_position(self) -> int:
        return int(self.model.position_of(self.min_deg))

    @property
    def max_position(self) -> int:
        return int(self.model.position_of(self.max_deg))

    @property
    def rest_position(self) -> int:
        return int(self.model.position_of(self.rest_deg))


@dataclass(frozen=True)
class ImuSpec:
    """The IMU on the servo bus: a device at ``id`` of ``model`` (the OP3's OpenCR)."""

    id: int
    model: DeviceSpec
    line: int = 0

    @property
    def switches_power(self) -> bool:
        """Whether it switches the servos' power (an OpenCR does, at its address 24)."""
        return self.model.name == "OpenCR"


@dataclass(frozen=True)
class RobotConfig:
    path: Path | None
    name: str
    bus: BusConfig
    proportions: Proportions
    servos: tuple[ServoSpec, ...]
    not_driven: tuple[str, ...]
    rest_pose: Mapping[str, float]
    source: ConfigSource | None = None  # how the file was chosen (None: parsed from text)
    body: Path | None = None  # the robot's mass and kinematic model (MJCF), if it has one
    imu: ImuSpec | None = None  # the IMU on the bus (the OP3's OpenCR), if it has one

    def servo(self, joint_or_id: str | int) -> ServoSpec:
        """The servo with this joint name or Dynamixel id; KeyError listing the valid ones."""
        for s in self.servos:
            if (isinstance(joint_or_id, str) and s.joint == joint_or_id) or (
                    not isinstance(joint_or_id, str) and s.id == joint_or_id):
                return s
        raise KeyError(f"no servo {joint_or_id!r}; joints: "
                       + ", ".join(s.joint for s in self.servos))

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(s.id for s in self.servos)


class ConfigSource(Enum):
    """Where the config file's path came from, in the order they are tried."""

    OPTION = "--config"
    ENV = "$BIPED_CONFIG"
    LOCAL = "./config/servos.yaml"
    PACKAGED = "the packaged OP3 config"


# The robot configs shipped inside the package (copies of the repository's config/ files,
# which a test keeps identical), so that a plain, non-editable install finds its default.
PACKAGED_DIR = Path(__file__).resolve().parents[1] / "robots"
DEFAULT_ROBOT = "op3"


def packaged_config_names() -> tuple[str, ...]:
    """Names of the packaged robot configs (``op3``, ``bioloid-ax12``, ...)."""
    return tuple(sorted(p.stem for p in PACKAGED_DIR.glob("*.yaml")))


def packaged_config(name: str = DEFAULT_ROBOT) -> Path:
    """The packaged config called ``name``; UsageError listing the names if there is none."""
    path = PACKAGED_DIR / f"{name}.yaml"
    if not path.is_file():
        raise UsageError(f"no packaged robot config {name!r}; valid: "
                         + ", ".join(packaged_config_names()), key="--example")
    return path


def locate_config(path: str | os.PathLike[str] | None = None) -> tuple[Path, ConfigSource]:
    """The config to read and why: ``path`` (``--config``), else ``$BIPED_CONFIG``, else
    ``./config/servos.yaml`` if it exists, else the packaged OP3 config."""
    if path is not None:
        return Path(path), ConfigSource.OPTION
    env = os.environ.get("BIPED_CONFIG")
    if env:
        return Path(env), ConfigSource.ENV
    local = Path("config") / "servos.yaml"
    if local.is_file():
        return local, ConfigSource.LOCAL
    return packaged_config(DEFAULT_ROBOT), ConfigSource.PACKAGED


def default_config_path() -> Path:
    """The config used when no ``--config`` is given (see :func:`locate_config`)."""
    return locate_config(None)[0]


# --- YAML with line numbers: biped.yamlio ---------------------------------------------------

_Map, _Seq = YamlMap, YamlList


def _read_yaml(text: str, file: str) -> Any:
    tree = read_yaml(text, file=file, error=ConfigError)
    if tree is None:
        raise ConfigError("the file is empty; valid: a mapping with keys "
                          + ", ".join(TOP_KEYS), file=file, line=1)
    return tree


# --- typed getters ------------------------------------------------------------------------


class _Ctx:
    def __init__(self, file: str) -> None:
        self.file = file

    def err(self, message: str, line: int | None, key: str | None = None) -> ConfigError:
        return ConfigError(message, file=self.file, line=line, key=key)

    def mapping(self, value: Any, line: int, key: str, allowed: tuple[str, ...] | None,
                required: tuple[str, ...] = ()) -> _Map:
        if not isinstance(value, _Map):
            raise self.err(f"must be a mapping, not {_kind(value)}; valid: "
                           + (f"a mapping with keys {', '.join(allowed)}" if allowed
                              else "a mapping of key: value lines"),
                           line, key)
        if allowed is not None:
            for k in value:
                if k not in allowed:
                    near = difflib.get_close_matches(k, allowed, n=1)
                    hint = f"did you mean {near[0]!r}? " if near else ""
                    raise self.err(f"unknown key; {hint}valid: {', '.join(allowed)}",
                                   value.lines[k], _join(key, k))
        for k in required:
            if k not in value:
                raise self.err(f"missing key {k!r}; valid: a mapping with the keys "
                               f"{', '.join(required)}" + (
                                   f" (optional: {', '.join(a for a in allowed if a not in required)})"
                                   if allowed and len(allowed) > len(required) else ""),
                               value.line, key or None)
        return value

    def number(self, m: _Map, k: str, where: str, *, integer: bool = False) -> float:
        v = m[k]
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok:
            kind = "a whole number" if integer else "a number"
            example = "12" if integer else "12 or -7.5"
            raise self.err(f"must be {kind}, not {_kind(v)} {v!r}; valid: {kind} such as "
                           f"{example}", m.lines[k], _join(where, k))
        if not integer and not math.isfinite(v):
            raise self.err(f"must be a finite number, not {v!r}; valid: a number such as "
                           "12 or -7.5", m.lines[k], _join(where, k))
        return int(v) if integer else float(v)

    def text(self, m: _Map, k: str, where: str) -> str:
        v = m[k]
        if not isinstance(v, str) or not v.strip():
            raise self.err(f"must be text, not {_kind(v)} {v!r}; valid: a word or name",
                           m.lines[k], _join(where, k))
        return v.strip()

    def dof(self, name: Any, line: int, key: str) -> str:
        if not isinstance(name, str) or name not in skeleton.DOF_INDEX:
            near = difflib.get_close_matches(str(name), skeleton.DOFS, n=1)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise self.err(f"unknown degree of freedom {name!r}; {hint}valid: <object>.<axis> "
                           "of biped.synthesis.skeleton.DOFS, e.g. right_thigh.x, left_shin.x, head.z",
                           line, key)
        return name


def _join(where: str, k: str) -> str:
    return f"{where}.{k}" if where else k


def _kind(v: Any) -> str:
    if v is None:
        return "empty"
    if isinstance(v, bool):
        return "true/false"
    return {_Map: "a mapping", _Seq: "a list", str: "text", int: "a whole number",
            float: "a number"}.get(type(v), type(v).__name__)


# --- the loader ---------------------------------------------------------------------------


def load_config(path: str | Path | None = None) -> RobotConfig:
    """Read and validate a servo config: ``path``, or the default (:func:`locate_config`)
    when it is None.  A file that cannot be read names where its path came from when that
    was ``$BIPED_CONFIG``."""
    p, source = locate_config(path)
    file = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or str(err)
        if source is ConfigSource.ENV:
            raise ConfigError(f"cannot read the file named by $BIPED_CONFIG: {reason}; valid: "
                              "a readable YAML file, or BIPED_CONFIG unset", file=file) from None
        raise ConfigError(f"cannot read the file: {reason}; valid: a readable YAML file",
                          file=file) from None
    config = parse_config(text, file=file, path=p)
    return dataclasses.replace(config, source=source)


def parse_config(text: str, *, file: str = "<config>", path: Path | None = None) -> RobotConfig:
    """Validate the text of a servo config; ``file`` names it in errors."""
    c = _Ctx(file)
    top = c.mapping(_read_yaml(text, file), 1, "", TOP_KEYS,
                    required=("bus", "proportions", "servos"))

    name = c.text(top, "name", "") if "name" in top else (path.stem if path else "robot")
    bus = _bus(c, top)
    proportions = _proportions(c, top)

    rest_pose: dict[str, float] = {}
    rest_lines: dict[str, int] = {}
    if "rest_pose" in top and top["rest_pose"] is not None:
        rp = c.mapping(top["rest_pose"], top.lines["rest_pose"], "rest_pose", None)
        for dof in rp:
            c.dof(dof, rp.lines[dof], f"rest_pose.{dof}")
            deg = c.number(rp, dof, "rest_pose")
            lo, hi = skeleton.JOINT_LIMITS[dof]
            if not lo <= deg <= hi:
                raise c.err(f"{deg:g} deg is outside the skeleton's range of {dof}; "
                            f"valid: {lo:g}..{hi:g}", rp.lines[dof], f"rest_pose.{dof}")
            rest_pose[dof], rest_lines[dof] = deg, rp.lines[dof]

    not_driven: list[str] = []
    nd_line = top.lines.get("not_driven", top.line)
    if "not_driven" in top and top["not_driven"] is not None:
        nd = top["not_driven"]
        if not isinstance(nd, _Seq):
            raise c.err(f"must be a list of skeleton dofs, not {_kind(nd)}; valid: "
                        "[pelvis.x, head.y, ...]", nd_line, "not_driven")
        for i, dof in enumerate(nd):
            c.dof(dof, nd.lines[i], f"not_driven[{i}]")
            if dof in not_driven:
                raise c.err(f"{dof} is listed twice; valid: each dof once", nd.lines[i],
                            f"not_driven[{i}]")
            not_driven.append(dof)

    servos = _servos(c, top, bus, rest_pose, rest_lines)

    followed = {s.dof for s in servos if s.dof is not None}
    for i, dof in enumerate(not_driven):
        if dof in followed:
            who = next(s for s in servos if s.dof == dof)
            raise c.err(f"{dof} is followed by servo {who.joint!r} (line {who.line}) and also "
                        "listed as not driven; valid: one or the other",
                        top["not_driven"].lines[i], f"not_driven[{i}]")
    missing = [d for d in skeleton.DOFS if d not in followed and d not in not_driven]
    if missing:
        raise c.err(f"{len(missing)} skeleton dof(s) neither followed by a servo nor listed "
                    f"as not driven: {', '.join(missing)}; valid: give each a servo or add it "
                    "to not_driven", nd_line, "not_driven")

    body = _body(c, top, path, servos)
    imu = _imu(c, top, bus, servos)
    return RobotConfig(path=path, name=name, bus=bus, proportions=proportions,
                       servos=tuple(servos), not_driven=tuple(not_driven),
                       rest_pose=MappingProxyType(rest_pose), body=body, imu=imu)


def _imu(c: _Ctx, top: _Map, bus: BusConfig, servos) -> ImuSpec | None:
    """``imu: {id, model}``: a known IMU model on the bus's protocol and baud rate, at an id
    no servo has."""
    if "imu" not in top or top["imu"] is None:
        return None
    m = c.mapping(top["imu"], top.lines["imu"], "imu", IMU_KEYS, required=IMU_KEYS)
    sid = c.number(m, "id", "imu", integer=True)
    top_id = MAX_ID[bus.protocol]
    if not 0 <= sid <= top_id:
        raise c.err(f"{sid} is out of range for Protocol {bus.protocol:g}; valid: 0..{top_id}",
                    m.lines["id"], "imu.id")
    other = next((s for s in servos if s.id == sid), None)
    if other is not None:
        raise c.err(f"id {sid} is servo {other.joint!r}'s (line {other.line}); valid: an id "
                    "no servo has (the OP3's OpenCR is 200)", m.lines["id"], "imu.id")
    name = c.text(m, "model", "imu")
    model = imu_model_by_name(name)
    if model is None:
        from biped.imu.opencr import imu_model_hint

        raise c.err(f"unknown IMU model {name!r}; {imu_model_hint(name)}valid: "
                    + ", ".join(IMU_MODELS), m.lines["model"], "imu.model")
    if model.protocol != bus.protocol:
        raise c.err(f"{model.name} speaks Protocol {model.protocol:g} but the bus is Protocol "
                    f"{bus.protocol:g}; valid: an IMU of the bus's protocol, or no imu",
                    m.lines["model"], "imu.model")
    if model.baud_code(bus.baudrate) is None:
        raise c.err(f"{model.name} cannot run at {bus.baudrate} baud (bus.baudrate); valid: "
                    + ", ".join(map(str, sorted(BAUD_CODES[model.series]))),
                    m.lines["model"], "imu.model")
    return ImuSpec(id=int(sid), model=model, line=m.line)


def _bus(c: _Ctx, top: _Map) -> BusConfig:
    b = c.mapping(top["bus"], top.lines["bus"], "bus", BUS_KEYS, required=BUS_KEYS)
    port = c.text(b, "port", "bus")
    baud = c.number(b, "baudrate", "bus", integer=True)
    if baud not in SDK_BAUDRATES:
        raise c.err(f"{baud} baud cannot be opened by dynamixel_sdk's PortHandler; valid: "
                    + ", ".join(map(str, SDK_BAUDRATES)), b.lines["baudrate"], "bus.baudrate")
    proto = c.number(b, "protocol", "bus")
    if proto not in (1.0, 2.0):
        raise c.err(f"protocol {proto:g} does not exist; valid: 1.0 or 2.0",
                    b.lines["protocol"], "bus.protocol")
    return BusConfig(port=port, baudrate=baud, protocol=proto)


def _body(c: _Ctx, top: _Map, path: Path | None, servos) -> Path | None:
    """``body:``: a packaged robot model by name (``op3`` is ``biped/robots/op3.xml``) or an
    MJCF file, relative to the config's own folder; every servo's joint must be one of its
    joints (the balanced gait is planned on it, the simulation runs it)."""
    if "body" not in top or top["body"] is None:
        return None
    line = top.lines["body"]
    value = top["body"]
    if not isinstance(value, str) or not value.strip():
        raise c.err(f"must be a name or a file, not {_kind(value)}; valid: "
                    + ", ".join(packaged_body_names()) + ", or an MJCF file", line, "body")
    value = value.strip()
    if value in packaged_body_names():
        file = PACKAGED_DIR / f"{value}.xml"
    else:
        file = Path(value).expanduser()
        if not file.is_absolute() and path is not None:
            file = path.resolve().parent / file
        if not file.is_file():
            raise c.err(f"{value}: no such file; valid: " + ", ".join(packaged_body_names())
                        + ", or an MJCF file (relative to this config)", line, "body")
    from biped.gait.body import load_body

    try:
        joints = set(load_body(file).joint_names)
    except InputError as err:
        raise c.err(f"{value}: {err.message}", line, "body") from None
    missing = [s.joint for s in servos if s.joint not in joints]
    if missing:
        raise c.err(f"{value} has no joint {', '.join(missing)}; valid: the body's joints "
                    f"({', '.join(sorted(joints))})", line, "body")
    return file


def packaged_body_names() -> tuple[str, ...]:
    """Names of the robot models packaged in ``biped/robots/`` (``op3``)."""
    return tuple(sorted(p.stem for p in PACKAGED_DIR.glob("*.xml")))


def _proportions(c: _Ctx, top: _Map) -> Any:
    value, line = top["proportions"], top.lines["proportions"]
    if isinstance(value, _Map):
        raw: Any = dict(value)
    elif isinstance(value, str) and value.strip():
        raw = value.strip()
    else:
        raise c.err(f"must be a name or a mapping, not {_kind(value)}; valid: a name such as "
                    "op3 or human, or a mapping of lengths in metres", line, "proportions")
    try:
        return load_proportions(raw, file=c.file)
    except InputError as err:
        key = err.key or "proportions"
        if not key.startswith("proportions"):
            key = f"proportions.{key}"
        sub = None
        if isinstance(value, _Map) and err.key:
            sub = value.lines.get(err.key.split(".")[-1])
        raise c.err(err.message, err.line if err.line and err.file == c.file else (sub or line),
                    key) from None
    except (KeyError, TypeError, ValueError) as err:
        raise c.err(f"{err}; valid: a known name or a mapping of lengths", line,
                    "proportions") from None


def _servos(c: _Ctx, top: _Map, bus: BusConfig, rest_pose: Mapping[str, float],
            rest_lines: Mapping[str, int]) -> list[ServoSpec]:
    seq = _servo_list(c, top)
    out: list[ServoSpec] = []
    by_id: dict[int, ServoSpec] = {}
    by_joint: dict[str, ServoSpec] = {}
    for i, entry in enumerate(seq):
        w = f"servos[{i}]"
        m = c.mapping(entry, seq.lines[i], w, SERVO_KEYS,
                      required=tuple(k for k in SERVO_KEYS if k != "offset"))
        joint = _joint(c, m, w, by_joint)
        sid = _servo_id(c, m, w, bus, by_id)
        model = _model(c, m, w, bus)
        dof = c.dof(m["dof"], m.lines["dof"], f"{w}.dof") if m["dof"] is not None else None
        sign = c.number(m, "sign", w, integer=True)
        if sign not in (1, -1):
            raise c.err(f"{sign} is not a sign; valid: 1 or -1", m.lines["sign"], f"{w}.sign")
        offset, lo, hi = _limits(c, m, w, model)
        speed = _speed_limit(c, m, w, model)
        if dof is not None:
            _check_room_for_dof(c, m, w, dof, sign, offset, lo, hi)
        rest = _rest_angle(c, m, w, joint, dof, sign, offset, lo, hi, rest_pose, rest_lines)
        spec = ServoSpec(joint=joint, id=sid, model=model, dof=dof, sign=sign,
                         offset_deg=offset, min_deg=lo, max_deg=hi, speed_limit_dps=speed,
                         rest_deg=rest, line=m.line, offset_line=m.lines.get("offset"))
        by_id[sid], by_joint[joint] = spec, spec
        out.append(spec)
    return out


def _servo_list(c: _Ctx, top: _Map) -> _Seq:
    seq, line = top["servos"], top.lines["servos"]
    valid = "valid: a list of {" + ", ".join(SERVO_KEYS) + "}"
    if not isinstance(seq, _Seq):
        raise c.err(f"must be a list of servos, not {_kind(seq)}; {valid}", line, "servos")
    if not seq:
        raise c.err(f"is an empty list; {valid} with at least one servo", line, "servos")
    return seq


def _joint(c: _Ctx, m: _Map, w: str, by_joint: Mapping[str, ServoSpec]) -> str:
    joint = c.text(m, "joint", w)
    if not _JOINT_RE.match(joint):
        raise c.err(f"{joint!r} is not a valid joint name; valid: lower-case letters, "
                    "digits and _ (e.g. r_hip_pitch)", m.lines["joint"], f"{w}.joint")
    if joint in by_joint:
        raise c.err(f"two servos on joint {joint!r} (the other on line "
                    f"{by_joint[joint].line}); valid: one servo per joint",
                    m.lines["joint"], f"{w}.joint")
    return joint


def _servo_id(c: _Ctx, m: _Map, w: str, bus: BusConfig, by_id: Mapping[int, ServoSpec]) -> int:
    sid = c.number(m, "id", w, integer=True)
    top_id = MAX_ID[bus.protocol]
    if not 0 <= sid <= top_id:
        raise c.err(f"{sid} is out of range for Protocol {bus.protocol:g}; valid: 0..{top_id}",
                    m.lines["id"], f"{w}.id")
    if sid in by_id:
        raise c.err(f"duplicate id {sid} (also joint {by_id[sid].joint!r} on line "
                    f"{by_id[sid].line}); valid: each id once", m.lines["id"], f"{w}.id")
    return int(sid)


def _limits(c: _Ctx, m: _Map, w: str, model: ModelSpec) -> tuple[float, float, float]:
    """(offset, min, max) in degrees: min < max within the model's range, offset between."""
    offset = c.number(m, "offset", w) if "offset" in m else 0.0
    lo, hi = c.number(m, "min", w), c.number(m, "max", w)
    for k, v in (("min", lo), ("max", hi)):
        if not model.min_deg <= v <= model.max_deg:
            raise c.err(f"{v:g} deg is outside the range of {model.name}; valid: "
                        f"{model.min_deg:g}..{model.max_deg:g}", m.lines[k], f"{w}.{k}")
    if lo >= hi:
        raise c.err(f"min {lo:g} must be below max {hi:g}; valid: min < max",
                    m.lines["min"], f"{w}.min")
    if not lo <= offset <= hi:
        raise c.err(f"offset {offset:g} deg is outside the limits; valid: {lo:g}..{hi:g}",
                    m.lines.get("offset", m.line), f"{w}.offset")
    return offset, lo, hi


def _speed_limit(c: _Ctx, m: _Map, w: str, model: ModelSpec) -> float:
    speed = c.number(m, "speed_limit", w)
    if speed <= 0:
        raise c.err(f"{speed:g} deg/s is not a speed limit; valid: a number > 0 (deg/s, "
                    f"{model.name} turns at most {model.max_velocity_dps:g} deg/s)",
                    m.lines["speed_limit"], f"{w}.speed_limit")
    return speed


def _check_room_for_dof(c: _Ctx, m: _Map, w: str, dof: str, sign: int, offset: float,
                        lo: float, hi: float) -> None:
    """The skeleton's range of ``dof``, through sign and offset, must overlap min..max."""
    slo, shi = skeleton.JOINT_LIMITS[dof]
    a, b = sorted((sign * slo + offset, sign * shi + offset))
    if max(a, lo) >= min(b, hi):
        raise c.err(f"limits {lo:g}..{hi:g} leave no room for {dof}, whose range "
                    f"{slo:g}..{shi:g} maps to {a:g}..{b:g}; valid: limits that overlap "
                    "it", m.lines["min"], f"{w}.min")


def _rest_angle(c: _Ctx, m: _Map, w: str, joint: str, dof: str | None, sign: int,
                offset: float, lo: float, hi: float, rest_pose: Mapping[str, float],
                rest_lines: Mapping[str, int]) -> float:
    """The joint angle of the rest pose (its dof's angle through sign and offset), which
    must lie within min..max; the error gives the dof's valid range, lower bound first."""
    rest = offset + (sign * rest_pose.get(dof, 0.0) if dof is not None else 0.0)
    if not lo <= rest <= hi:
        dlo, dhi = sorted(((lo - offset) * sign, (hi - offset) * sign))
        raise c.err(f"the rest pose puts joint {joint!r} at {rest:g} deg, outside its limits; "
                    f"valid: {dof} between {_deg(dlo)} and {_deg(dhi)}",
                    rest_lines.get(dof, m.line),
                    f"rest_pose.{dof}" if dof in rest_lines else f"{w}.offset")
    return rest


def _deg(x: float) -> str:
    """``x`` as ``%g``, never ``-0``."""
    return f"{x + 0.0:g}"  # + 0.0 turns -0.0 into 0.0


def _model(c: _Ctx, m: _Map, w: str, bus: BusConfig) -> ModelSpec:
    name = c.text(m, "model", w)
    line = m.lines["model"]
    try:
        model = model_by_name(name, bus.protocol)
    except InputError:
        near = difflib.get_close_matches(name.upper(), model_names(), n=1)
        hint = f"did you mean {near[0]!r}? " if near else ""
        raise c.err(f"unknown model {name!r}; {hint}valid: " + ", ".join(model_names()),
                    line, f"{w}.model") from None
    if model.protocol != bus.protocol:
        same = [n for n in model_names() if model_by_name(n).protocol == bus.protocol]
        raise c.err(f"{model.name} speaks Protocol {model.protocol:g} but the bus is Protocol "
                    f"{bus.protocol:g}; valid on this bus: " + ", ".join(same), line, f"{w}.model")
    if model.baud_code(bus.baudrate) is None:
        raise c.err(f"{model.name} cannot run at {bus.baudrate} baud (bus.baudrate); valid: "
                    + ", ".join(map(str, model.baudrates())), line, f"{w}.model")
    return model
