"""``biped moods``: list the shipped moods; ``--check FILE`` tries one mood on every shipped
body (the human one it is written for, and every robot config shipped with biped)."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

NAME = "moods"
HELP = "list the moods (use one with --mood NAME, blend with NAME:0.5, or give a .yaml file)"

RATE_HZ = 125.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--details", action="store_true",
                        help="also build each walk (human proportions) and show its cycle, "
                             "stride and speed")
    parser.add_argument("--check", metavar="MOOD",
                        help="build MOOD (a .yaml file, a name or NAME:W) on every shipped body "
                             "-- the human one and each packaged robot config -- and say "
                             "how it walks or why it is refused there (exit 2 if refused "
                             "anywhere)")


def shipped_configs() -> list[Path]:
    """The robot configs shipped with biped (package data): the default OP3 first."""
    from biped.servo.config import DEFAULT_ROBOT, packaged_config, packaged_config_names

    others = [n for n in packaged_config_names() if n != DEFAULT_ROBOT]
    return [packaged_config(n) for n in [DEFAULT_ROBOT, *others]]


@dataclass(frozen=True)
class _Body:
    label: str
    proportions: object
    config: object | None  # the RobotConfig of a robot, None for the human body


def _bodies() -> list[_Body]:
    from biped.servo.config import load_config
    from biped.synthesis.proportions import load_proportions

    out = [_Body("human body", load_proportions("human"), None)]
    for path in shipped_configs():
        config = load_config(path)
        out.append(_Body(f"{config.name} (config {path.stem})", config.proportions, config))
    return out


def _on(body: _Body, mood) -> tuple[bool, str]:
    """(walks, one line) for ``mood`` on ``body``."""
    from biped.errors import InputError
    from biped.synthesis.bodyfit import swing_clearance
    from biped.synthesis.walk import build_walk

    try:
        walk = build_walk(mood, body.proportions)
        build_walk(mood, body.proportions, interp="smooth")
    except InputError as err:
        return False, f"refused: {err.message}"
    ks = walk.keyframes
    mid, _ = swing_clearance(ks.support, ks.airborne, walk.mood, walk.proportions)
    text = (f"walks: cycle {walk.period_s:.3f} s, stride {walk.stride_m:.3f} m, "
            f"{walk.speed_mps:.2f} m/s, swing foot {mid * walk.proportions.leg_length * 1000:.1f} "
            "mm above the ground")
    if ks.fitted:
        text += (f"; fitted to the body ({len(ks.fitted)} leg values moved, at most "
                 f"{_largest_move(walk.mood, ks):.1f} deg)")
    if body.config is not None:
        clamps = _clamps(walk, body.config)
        if clamps:
            return False, text + "; clamped at the robot's speed: " + "; ".join(clamps)
        text += "; no servo clamped"
    return True, text


def _largest_move(mood, ks) -> float:
    """The largest change (deg) the fit made to a value the mood gives."""
    moved = [abs(fitted - given)
             for leg, values in (("support", ks.support), ("airborne", ks.airborne))
             for dof, given_four in mood.leg(leg).items()
             for given, fitted in zip(given_four, values[dof]) if given is not None]
    return max(moved, default=0.0)


def _clamps(walk, config) -> list[str]:
    """The servo map's clamps over two cycles at the robot's own speed (play's default)."""
    import numpy as np

    from biped.gait.tempo import robot_speed
    from biped.servo.mapping import ServoMap

    speed = robot_speed(config).factor
    smap = ServoMap(config)
    angles = walk.sample(np.arange(0.0, 2 * walk.period_s / speed, 1.0 / RATE_HZ) * speed).angles
    smap.map(angles, rate_hz=RATE_HZ, previous_deg=smap.joint_degrees(angles[:1])[0])
    return [str(r) for r in smap.report.values() if r.clamped_frames]


def check(spec: str) -> int:
    from biped.synthesis.mood import load_mood

    mood = load_mood(spec)  # a file that does not load is one error line (exit 2)
    print(f"mood {spec} on every shipped body:")  # the name as given, never re-cased
    bodies = _bodies()
    width = max(len(b.label) for b in bodies)
    refused = 0
    for body in bodies:
        ok, line = _on(body, mood)
        refused += not ok
        print(f"  {body.label:<{width}}  {line}")
    return 2 if refused else 0


def run(args: argparse.Namespace) -> int:
    if args.check:
        return check(args.check)
    from biped.synthesis.mood import list_moods

    moods = list_moods()
    width = max(len(n) for n, _ in moods)
    for name, desc in moods:
        line = f"{name:<{width}}  {desc}"
        if args.details:
            from biped.synthesis.walk import build_walk

            w = build_walk(name)
            line += (f"  [cycle {w.period_s:.2f} s, stride {w.stride_m:.2f} m, "
                     f"{w.speed_mps:.2f} m/s]")
        print(line)
    return 0
