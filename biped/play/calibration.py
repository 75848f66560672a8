"""``biped calibrate``: angles measured in the calibration pose become the config's ``offset``
values.

In the calibration pose (standing straight, arms hanging, feet flat, head level: see
:mod:`biped.servo.poses`) every skeleton angle is 0, so each servo's joint angle there
(``sign * 0 + offset``) is its offset: the angle read from the servo is the new offset.  The
home pose (T pose, ROBOTIS's "zero pose") is another pose: read there, the OP3's shoulder
rolls would get offset 0 instead of -90 / +90, and :func:`check_offsets` refuses it.
The config file is edited as text, only the number after each ``offset:`` key (or the
key added where it was missing), so its comments and layout stay; the result is
validated as a config before it replaces the file (temp file + ``os.replace``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence, TextIO

from biped.errors import ConfigError, UsageError
from biped.files.atomic import atomic_open

_OFFSET = re.compile(r"(\boffset\s*:\s*)([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
_SIGN = re.compile(r"(\bsign\s*:\s*[-+]?\d+)")


@dataclass(frozen=True)
class OffsetChange:
    joint: str
    id: int
    old_deg: float
    new_deg: float


def format_offset(deg: float) -> str:
    text = f"{deg:.2f}"
    return "0.00" if text in ("-0.00", "0.00") else text


def rewrite_offsets(text: str, servos: Sequence, offsets: Mapping[str, float], *, file: str = "<config>") -> str:
    """``text`` with the ``offset:`` of each servo in ``offsets`` (joint -> deg) replaced.

    Uses ``ServoSpec.offset_line`` (the line of the ``offset:`` key); a servo without the key
    gets one after its ``sign:`` (inline in a flow mapping, or as a line of its own).
    """
    lines = text.splitlines(keepends=True)
    inserts: list[tuple[int, str]] = []
    for spec in servos:
        if spec.joint not in offsets:
            continue
        value = format_offset(offsets[spec.joint])
        if spec.offset_line is not None:
            i = spec.offset_line - 1
            new, n = _OFFSET.subn(lambda m: m.group(1) + value, lines[i], count=1)
            if n != 1:
                raise ConfigError("no 'offset: NUMBER' found where the config said it was",
                                  file=file, line=spec.offset_line, key=f"{spec.joint}.offset")
            lines[i] = new
            continue
        # no offset key: add one after `sign:`, searching from the entry's first line
        for i in range(spec.line - 1, len(lines)):
            m = _SIGN.search(lines[i])
            if m is None:
                continue
            if "{" in lines[spec.line - 1]:  # a flow mapping: add the key inline
                lines[i] = lines[i][: m.end()] + f", offset: {value}" + lines[i][m.end():]
            else:
                indent = re.match(r"\s*(?:-\s+)?", lines[i]).group(0)  # type: ignore[union-attr]
                pad = " " * len(indent)
                eol = "\n" if lines[i].endswith("\n") else ""
                if not eol:
                    lines[i] += "\n"
                inserts.append((i + 1, f"{pad}offset: {value}\n"))
            break
        else:
            raise ConfigError("found no 'sign:' to put the offset after", file=file, line=spec.line,
                              key=f"{spec.joint}.offset")
    for i, line in sorted(inserts, reverse=True):
        lines.insert(i, line)
    return "".join(lines)


def measured_offsets(servos: Sequence, positions) -> list[OffsetChange]:
    """New offsets from the present positions read in the calibration pose (servo order)."""
    out = []
    for spec, pos in zip(servos, list(positions)):
        new = float(spec.model.degrees_of(int(pos)))
        out.append(OffsetChange(spec.joint, spec.id, float(spec.offset_deg), new))
    return out


#: a servo whose offset is at least this far from its zero position tells the two poses apart
HOME_TELL_DEG = 45.0
#: ... and reads within this of its zero position when the robot stands in the home pose
HOME_NEAR_DEG = 20.0


def looks_like_home_pose(changes: Sequence[OffsetChange]) -> list[OffsetChange]:
    """The servos that show the robot stands in the home pose (T pose) rather than the
    calibration pose: every servo whose offset is far from its zero position (the OP3's
    shoulder rolls, -90 / +90) reads near 0 (empty list: not the home pose)."""
    tell = [c for c in changes if abs(c.old_deg) >= HOME_TELL_DEG]
    if tell and all(abs(c.new_deg) <= HOME_NEAR_DEG for c in tell):
        return tell
    return []


def check_offsets(changes: Sequence[OffsetChange], servos: Sequence, *, file: str) -> None:
    """Every new offset must lie within its joint's limits (lists each that does not), and
    the pose must not be the home pose (T pose)."""
    from biped.servo.poses import CALIBRATION_POSE, HOME_POSE

    home = looks_like_home_pose(changes)
    if home:
        said = ", ".join(f"{c.joint} reads {c.new_deg:.1f}° where its offset is "
                         f"{c.old_deg:g}°" for c in home)
        raise ConfigError(f"{said}: the robot stands in the {HOME_POSE}, not the "
                          f"{CALIBRATION_POSE}; lower the arms and calibrate again; nothing "
                          "was written", file=file)
    by_joint = {s.joint: s for s in servos}
    bad = []
    for c in changes:
        s = by_joint[c.joint]
        if not s.min_deg <= c.new_deg <= s.max_deg:
            bad.append(f"{c.joint} (id {c.id}) reads {c.new_deg:.1f}°, outside its limits "
                       f"{s.min_deg:g}..{s.max_deg:g}°")
    if bad:
        raise ConfigError("; ".join(bad) + f"; is the robot in the {CALIBRATION_POSE}? "
                          "nothing was written", file=file)


def calibrate(config, bus, *, stdin: TextIO, out: TextIO, err: TextIO,
              write: bool = True) -> list[OffsetChange]:
    """The whole of ``biped calibrate`` on an open bus: torque off, wait for Enter, read,
    write the offsets into ``config.path`` in place (``write=False``: only show them, the
    file is left alone).  Returns the changes."""
    from biped.servo.config import parse_config

    if config.path is None:
        raise ConfigError("the config has no file to write the offsets into")
    file = str(config.path)
    servos = list(config.servos)
    said = bus.power_servos()
    if said is not None:
        print(said, file=err)
    for text in bus.check(servos):
        print(f"biped calibrate: warning: {text}", file=err)
    bus.torque_off()
    print("Torque is off. Pose the robot in its calibration pose: standing straight, arms "
          "hanging, feet flat, head level (not ROBOTIS's zero pose, the T pose with the arms "
          "out sideways; see docs/calibration-pose.png); then press Enter (Ctrl-C: cancel, "
          "nothing is written).", file=err, flush=True)
    if not stdin.readline():
        raise UsageError("stdin ended before Enter was pressed; nothing was written", key="calibrate")
    positions = bus.read_positions()
    changes = measured_offsets(servos, positions)
    check_offsets(changes, servos, file=file)
    text = Path(file).read_text(encoding="utf-8")
    new_text = rewrite_offsets(text, servos, {c.joint: c.new_deg for c in changes}, file=file)
    parse_config(new_text, file=file, path=config.path)  # the result must be a valid config
    if write:
        with atomic_open(file, key="config", keep_mode=True, newline="") as fh:  # keep CRLF
            fh.write(new_text)
    print(f"{'joint':<14} {'id':>3} {'old offset':>11} {'new offset':>11} {'change':>8}", file=out)
    for c in changes:
        print(f"{c.joint:<14} {c.id:>3} {c.old_deg:>10.2f}° {c.new_deg:>10.2f}° "
              f"{c.new_deg - c.old_deg:>+7.2f}°", file=out)
    print(f"offsets written to {file}" if write else
          f"--dry-run: nothing was written to {file}", file=out)
    return changes
