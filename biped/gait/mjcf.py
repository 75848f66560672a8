"""biped's own reader of the MJCF subset that describes a walking robot (no mujoco import):
one free root, a tree of bodies with at most one hinge each, ``<inertial>`` on every body,
box soles of class ``sole`` (or ``foot``), ``<position>`` actuators.  Anything else that
would change the kinematics or the masses is refused with one line naming the file, the
line, the element and the rule; the subset in full: docs/gait.md#the-robot-file."""

from __future__ import annotations

import xml.parsers.expat
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped.gait.errors import ModelFileError
from biped.gait.rotation import quat_to_matrix

__all__ = ["BoxSpec", "JointSpec", "LinkSpec", "ModelSpec", "ActuatorSpec", "read_mjcf",
           "SOLE_CLASSES"]

SOLE_CLASSES: tuple[str, ...] = ("sole", "foot")
_REFUSED_ORIENTATIONS = ("euler", "axisangle", "xyaxes", "zaxis")
_REFUSED_ELEMENTS = ("include", "frame", "replicate", "attach")


@dataclass(frozen=True)
class BoxSpec:
    """A sole box in its link's frame: centre, rotation, half sizes (metres)."""

    name: str
    pos: np.ndarray
    rot: np.ndarray
    half_size: np.ndarray


@dataclass(frozen=True)
class JointSpec:
    """A hinge in its link's frame: unit axis, a point on the axis, range (rad) or None;
    its viscous damping (N*m*s/rad), armature (reflected rotor inertia, kg*m^2) and dry
    friction (N*m)."""

    name: str
    axis: np.ndarray
    pos: np.ndarray
    range_rad: tuple[float, float] | None
    damping: float = 0.0
    armature: float = 0.0
    frictionloss: float = 0.0


@dataclass(frozen=True)
class ActuatorSpec:
    """A position servo on a joint: torque = kp (target - q) - kv q', limited to
    ``forcerange`` (N*m; None: unlimited)."""

    name: str
    joint: str
    kp: float
    kv: float
    forcerange: tuple[float, float] | None


@dataclass(frozen=True)
class LinkSpec:
    """One body: its frame relative to the parent's (``pos``, ``rot``), its joint, its
    mass, centre of mass and inertia tensor about that centre (link frame), its soles."""

    name: str
    parent: int
    pos: np.ndarray
    rot: np.ndarray
    joint: JointSpec | None
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    soles: tuple[BoxSpec, ...]


@dataclass(frozen=True)
class ModelSpec:
    """The robot as read: links in depth-first order (a parent before its children)."""

    file: str
    name: str
    links: tuple[LinkSpec, ...]
    actuators: tuple[ActuatorSpec, ...] = ()


class _Reader:
    def __init__(self, path: Path, sole_classes: tuple[str, ...]):
        self.path = path
        self.file = str(path)
        self.sole_classes = sole_classes
        self.lines: dict[int, int] = {}
        self.degrees = True
        self.defaults: dict[str, dict[str, dict[str, str]]] = {}

    # ------------------------------------------------------------------ errors

    def error(self, el: ET.Element | None, rule: str) -> ModelFileError:
        if el is None:
            return ModelFileError(rule, file=self.file)
        name = el.get("name")
        what = f'<{el.tag} name="{name}">' if name else f"<{el.tag}>"
        return ModelFileError(rule, file=self.file, line=self.lines.get(id(el)), key=what)

    # ------------------------------------------------------------------ parsing

    def parse_xml(self) -> ET.Element:
        try:
            data = self.path.read_bytes()
        except OSError as e:
            raise ModelFileError(f"cannot read the model file: {e.strerror}",
                                 file=self.file) from None
        builder = ET.TreeBuilder()
        parser = xml.parsers.expat.ParserCreate()

        def start(tag: str, attrs: dict[str, str]) -> None:
            el = builder.start(tag, attrs)
            self.lines[id(el)] = parser.CurrentLineNumber

        parser.StartElementHandler = start
        parser.EndElementHandler = builder.end
        try:
            parser.Parse(data, True)
        except xml.parsers.expat.ExpatError as e:
            raise ModelFileError(f"not well-formed XML: {xml.parsers.expat.ErrorString(e.code)}",
                                 file=self.file, line=e.lineno) from None
        root = builder.close()
        if root.tag != "mujoco":
            raise self.error(root, "the root element must be <mujoco>")
        for el in root.iter():
            if el.tag in _REFUSED_ELEMENTS:
                raise self.error(el, f"<{el.tag}> is not supported; give the robot in one "
                                     "file with plain <body> elements")
        return root

    def numbers(self, el: ET.Element, attrs: dict[str, str], key: str, n: int,
                default: tuple[float, ...] | None = None) -> np.ndarray:
        text = attrs.get(key)
        if text is None:
            if default is None:
                raise self.error(el, f"'{key}' is required ({n} numbers)")
            return np.array(default, dtype=float)
        try:
            v = np.array([float(s) for s in text.split()], dtype=float)
        except ValueError:
            raise self.error(el, f"{key}=\"{text}\": not {n} numbers") from None
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise self.error(el, f"{key}=\"{text}\": must be {n} finite numbers")
        return v

    def compiler(self, root: ET.Element) -> None:
        for c in root.iter("compiler"):
            angle = c.get("angle")
            if angle is not None:
                if angle not in ("radian", "degree"):
                    raise self.error(c, f"angle=\"{angle}\": valid: radian, degree")
                self.degrees = angle == "degree"
            if c.get("inertiafromgeom", "auto") == "true":
                raise self.error(c, "inertiafromgeom=\"true\" is not supported; biped takes "
                                    "masses only from <inertial>")

    def read_defaults(self, root: ET.Element) -> None:
        self.defaults = {"main": {}}

        def walk(el: ET.Element, inherited: dict[str, dict[str, str]], top: bool) -> None:
            cls = el.get("class", "main" if top else None)
            if cls is None:
                raise self.error(el, "a nested <default> needs a class")
            own = {k: dict(v) for k, v in inherited.items()}
            for child in el:
                if child.tag == "default":
                    continue
                own.setdefault(child.tag, {}).update(child.attrib)
            self.defaults[cls] = own
            for child in el:
                if child.tag == "default":
                    walk(child, own, False)

        for d in root.findall("default"):
            walk(d, {}, True)

    def attrs(self, el: ET.Element, childclass: str | None) -> tuple[str, dict[str, str]]:
        cls = el.get("class") or childclass or "main"
        if cls not in self.defaults:
            raise self.error(el, f"class=\"{cls}\" is not defined in <default>")
        merged = dict(self.defaults[cls].get(el.tag, {}))
        merged.update(el.attrib)
        for key in _REFUSED_ORIENTATIONS:
            if key in merged:
                raise self.error(el, f"orientation by '{key}' is not supported; give quat")
        return cls, merged

    def frame(self, el: ET.Element, attrs: dict[str, str]) -> tuple[np.ndarray, np.ndarray]:
        pos = self.numbers(el, attrs, "pos", 3, (0.0, 0.0, 0.0))
        quat = self.numbers(el, attrs, "quat", 4, (1.0, 0.0, 0.0, 0.0))
        if np.linalg.norm(quat) < 1e-9:
            raise self.error(el, "quat must not be zero")
        return pos, quat_to_matrix(quat)

    # ------------------------------------------------------------------ bodies

    def bodies(self, root: ET.Element) -> list[LinkSpec]:
        worlds = root.findall("worldbody")
        if len(worlds) != 1:
            raise self.error(root, "exactly one <worldbody> is supported")
        tops = worlds[0].findall("body")
        if len(tops) != 1:
            raise self.error(worlds[0], f"{len(tops)} bodies directly under <worldbody>; "
                                        "exactly one (the robot's root) is supported")
        links: list[LinkSpec] = []
        self.body(tops[0], -1, None, links)
        return links

    def body(self, el: ET.Element, parent: int, childclass: str | None,
             links: list[LinkSpec]) -> None:
        for key in _REFUSED_ORIENTATIONS:
            if key in el.attrib:
                raise self.error(el, f"orientation by '{key}' is not supported; give quat")
        childclass = el.get("childclass") or childclass
        if childclass is not None and childclass not in self.defaults:
            raise self.error(el, f"childclass=\"{childclass}\" is not defined in <default>")
        pos, rot = self.frame(el, el.attrib)
        name = el.get("name") or f"body{len(links)}"
        free = el.findall("freejoint")
        joints = []
        for j in el.findall("joint"):
            _, ja = self.attrs(j, childclass)
            if ja.get("type", "hinge") == "free":
                free.append(j)
            else:
                joints.append((j, ja))
        if parent < 0 and not free:
            raise self.error(el, "the root body needs <freejoint/> (a walking robot is free)")
        if parent >= 0 and free:
            raise self.error(free[0], "a free joint is supported only on the root body")
        if len(joints) > 1:
            raise self.error(joints[1][0], "one joint per body is supported")
        joint = self.joint(*joints[0]) if joints else None
        mass, com, inertia = self.inertial(el)
        soles = self.soles(el, childclass)
        index = len(links)
        links.append(LinkSpec(name=name, parent=parent, pos=pos, rot=rot, joint=joint,
                              mass=mass, com=com, inertia=inertia, soles=soles))
        for child in el.findall("body"):
            self.body(child, index, childclass, links)

    def joint(self, el: ET.Element, attrs: dict[str, str]) -> JointSpec:
        kind = attrs.get("type", "hinge")
        if kind != "hinge":
            raise self.error(el, f"type=\"{kind}\" is not supported; valid: hinge")
        name = attrs.get("name")
        if not name:
            raise self.error(el, "a hinge needs a name (the gait's output is by joint name)")
        axis = self.numbers(el, attrs, "axis", 3, (0.0, 0.0, 1.0))
        norm = np.linalg.norm(axis)
        if norm < 1e-9:
            raise self.error(el, "axis must not be zero")
        pos = self.numbers(el, attrs, "pos", 3, (0.0, 0.0, 0.0))
        rng = None
        if "range" in attrs and attrs.get("limited", "auto") != "false":
            lo, hi = self.numbers(el, attrs, "range", 2)
            if self.degrees:
                lo, hi = np.radians(lo), np.radians(hi)
            if not lo < hi:
                raise self.error(el, f"range=\"{attrs['range']}\": the lower end must be "
                                     "below the upper end")
            rng = (float(lo), float(hi))
        friction = {k: self.nonnegative(el, attrs, k) for k in ("damping", "armature",
                                                                "frictionloss")}
        return JointSpec(name=name, axis=axis / norm, pos=pos, range_rad=rng, **friction)

    def nonnegative(self, el: ET.Element, attrs: dict[str, str], key: str) -> float:
        v = float(self.numbers(el, attrs, key, 1, (0.0,))[0])
        if v < 0:
            raise self.error(el, f"{key}=\"{attrs[key]}\" must not be negative")
        return v

    def actuators(self, root: ET.Element, joints: set[str]) -> tuple[ActuatorSpec, ...]:
        out: list[ActuatorSpec] = []
        seen: dict[str, str] = {}
        for section in root.findall("actuator"):
            for el in section:
                target = el.get("joint")
                if target is None or target not in joints:
                    # not a servo of one of the robot's hinges (a tendon's, a site's, or a
                    # joint the robot does not have, which its config check names): not
                    # what the servo model reads
                    continue
                if el.tag != "position":
                    raise self.error(el, f"<{el.tag}> on joint {target!r}: the gait's servo "
                                         "model needs a <position> actuator")
                if target in seen:
                    raise self.error(el, f"joint {target!r} has a second actuator (the "
                                         f"first: {seen[target]!r})")
                _, attrs = self.attrs(el, None)
                kp = float(self.numbers(el, attrs, "kp", 1, (1.0,))[0])
                if kp <= 0:
                    raise self.error(el, f"kp=\"{attrs.get('kp')}\" must be > 0")
                kv = self.nonnegative(el, attrs, "kv")
                rng = None
                if "forcerange" in attrs and attrs.get("forcelimited", "auto") != "false":
                    lo, hi = self.numbers(el, attrs, "forcerange", 2)
                    if not lo < hi:
                        raise self.error(el, f"forcerange=\"{attrs['forcerange']}\": the "
                                             "lower end must be below the upper end")
                    rng = (float(lo), float(hi))
                name = el.get("name") or f"{target}_servo"
                seen[target] = name
                out.append(ActuatorSpec(name=name, joint=target, kp=kp, kv=kv,
                                        forcerange=rng))
        return tuple(out)

    def inertial(self, body: ET.Element) -> tuple[float, np.ndarray, np.ndarray]:
        found = body.findall("inertial")
        if not found:
            raise self.error(body, "no <inertial>; biped takes masses only from <inertial>")
        el = found[0]
        for key in _REFUSED_ORIENTATIONS:
            if key in el.attrib:
                raise self.error(el, f"orientation by '{key}' is not supported; give quat")
        mass = float(self.numbers(el, el.attrib, "mass", 1)[0])
        if mass < 0:
            raise self.error(el, f"mass {mass:g} must not be negative")
        com = self.numbers(el, el.attrib, "pos", 3)
        _, rot = self.frame(el, {"quat": el.get("quat", "1 0 0 0")})
        if "diaginertia" in el.attrib:
            local = np.diag(self.numbers(el, el.attrib, "diaginertia", 3))
        elif "fullinertia" in el.attrib:
            xx, yy, zz, xy, xz, yz = self.numbers(el, el.attrib, "fullinertia", 6)
            local = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        else:
            raise self.error(el, "diaginertia or fullinertia is required")
        if np.any(np.linalg.eigvalsh(local) < 0):
            raise self.error(el, "the inertia must be positive semi-definite")
        return mass, com, rot @ local @ rot.T

    def soles(self, body: ET.Element, childclass: str | None) -> tuple[BoxSpec, ...]:
        out = []
        for g in body.findall("geom"):
            cls, ga = self.attrs(g, childclass)
            if cls not in self.sole_classes:
                continue
            kind = ga.get("type", "sphere")
            if kind != "box":
                raise self.error(g, f"a sole geom (class \"{cls}\") must be a box, not {kind}")
            if "fromto" in ga:
                raise self.error(g, "a sole box given by fromto is not supported; give pos, "
                                    "quat, size")
            pos, rot = self.frame(g, ga)
            half = self.numbers(g, ga, "size", 3)
            if np.any(half <= 0):
                raise self.error(g, "a sole box needs three positive half sizes")
            out.append(BoxSpec(name=ga.get("name") or f"{body.get('name')}_sole{len(out)}",
                               pos=pos, rot=rot, half_size=half))
        return tuple(out)


def read_mjcf(path: str | Path, sole_classes: tuple[str, ...] = SOLE_CLASSES) -> ModelSpec:
    """Read a robot from an MJCF file (the subset in this module's docstring)."""
    r = _Reader(Path(path), tuple(sole_classes))
    root = r.parse_xml()
    r.compiler(root)
    r.read_defaults(root)
    links = r.bodies(root)
    joints = {l.joint.name for l in links if l.joint is not None}
    return ModelSpec(file=r.file, name=root.get("model", Path(path).stem), links=tuple(links),
                     actuators=r.actuators(root, joints))
