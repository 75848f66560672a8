"""``biped moods``: list the shipped moods (``--details``: what each robot's gait plans for
them, then the human walk they come from); ``--check FILE`` tries one mood on every shipped
body as ``biped play`` would: the robot gait on each shipped robot config with a body (its
refusal said in the mood file's keys: :mod:`biped.play.playable`), the paper's walk on each
(the only walk of a config without a body), and the human body it is written for."""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

NAME = "moods"
HELP = "list the moods (use one with --mood NAME, blend with NAME:0.5, or give a .yaml file)"

RATE_HZ = 125.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--details", action="store_true",
                        help="also show what each shipped robot's gait plans for each mood "
                             "(speed, cadence, stride, cycle), then the human walk it comes "
                             "from")
    parser.add_argument("--check", metavar="MOOD",
                        help="plan MOOD (a .yaml file, a name or NAME:W) on every shipped body "
                             "as play would -- the robot gait on each packaged robot with a "
                             "body, the paper's walk, the human body -- and say how it walks "
                             "or which of its values to change (exit 2 if play would refuse "
                             "it anywhere)")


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
    """Each shipped robot config (the OP3 first), then the human body the moods are for."""
    from biped.servo.config import load_config
    from biped.synthesis.proportions import load_proportions

    out = []
    for path in shipped_configs():
        config = load_config(path)
        out.append(_Body(f"{config.name} (config {path.stem})", config.proportions, config))
    return out + [_Body("human body", load_proportions("human"), None)]


@dataclass(frozen=True)
class _Gait:
    """A robot config's body and its gait factors (a config with a ``body:``)."""

    body: object
    factors: object


def _robot_gait(config) -> _Gait | None:
    """The robot gait's body and factors of ``config`` (None without a body)."""
    if config is None or config.body is None:
        return None
    from biped.gait import load_body
    from biped.gait.cache import cache_dir
    from biped.gait.moodgait import robot_factors

    body = load_body(config.body)
    factors = robot_factors(body, config, on_derive=lambda: print(
        f"gait: deriving the walk's factors for {config.body.name} (once for this body and "
        f"config, kept in {cache_dir() or 'this process'}; about half a minute)",
        file=sys.stderr, flush=True))
    return _Gait(body, factors)


def robot_figures(params) -> str:
    """What the robot gait plans (a GaitParams): its speed, cadence, stride and cycle."""
    return (f"{params.stride_m / params.period_s:.3f} m/s, {120.0 / params.period_s:.0f} "
            f"steps/min, stride {params.stride_m:.3f} m, cycle {params.period_s:.3f} s")


def _robot_on(body: _Body, gait: _Gait, mood, spec: str) -> tuple[bool, str]:
    """(plays, one line) for ``mood`` as ``biped play`` plans it on ``body``'s robot."""
    from biped.errors import InputError
    from biped.gait import GaitPlanError
    from biped.play.playable import plan_mood, refusal

    try:
        track = plan_mood(mood, gait.body, body.config, gait.factors, label=spec)
    except GaitPlanError as err:
        why = refusal(mood, gait.body, body.config, gait.factors, err, robot=body.config.name,
                      label=spec, say=lambda line: print(line, file=sys.stderr, flush=True))
        return False, f"refused: {why}"
    except InputError as err:
        return False, f"refused: {err}"
    return True, f"plays: {robot_figures(track.entries[0].params)}"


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
    # a robot plays the paper's walk at its own speed (play's --speed auto), slower
    speed = 1.0 if body.config is None else _robot_speed(body.config)
    played = "" if body.config is None else f" at --speed auto ({speed:.3f})"
    text = (f"walks{played}: cycle {walk.period_s / speed:.3f} s, stride {walk.stride_m:.3f} m, "
            f"{walk.speed_mps * speed:.2f} m/s, swing foot {mid * walk.proportions.leg_length * 1000:.1f} "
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


def _robot_speed(config) -> float:
    """The factor the paper's walk is played at on ``config``'s robot (--speed auto)."""
    from biped.gait.tempo import robot_speed

    return float(robot_speed(config).factor)


def _clamps(walk, config) -> list[str]:
    """The servo map's clamps over two cycles at the robot's own speed (play's default)."""
    import numpy as np

    from biped.servo.mapping import ServoMap

    speed = _robot_speed(config)
    smap = ServoMap(config)
    angles = walk.sample(np.arange(0.0, 2 * walk.period_s / speed, 1.0 / RATE_HZ) * speed).angles
    smap.map(angles, rate_hz=RATE_HZ, previous_deg=smap.joint_degrees(angles[:1])[0])
    return [str(r) for r in smap.report.values() if r.clamped_frames]


def check(spec: str) -> int:
    from biped.synthesis.mood import load_mood

    mood = load_mood(spec)  # a file that does not load is one error line (exit 2)
    print(f"mood {spec} on every shipped body:")  # the name as given, never re-cased
    rows: list[tuple[str, str, bool, bool, str]] = []  # body, walk, counts, ok, line
    for body in _bodies():
        gait = _robot_gait(body.config)
        if gait is not None:
            ok, line = _robot_on(body, gait, mood, spec)
            rows.append((body.label, "robot gait (play's)", True, ok, line))
            ok, line = _on(body, mood)
            rows.append((body.label, "paper walk (--gait paper)", False, ok, line))
        elif body.config is not None:
            ok, line = _on(body, mood)
            rows.append((body.label, "paper walk (no body: --gait paper)", True, ok, line))
        else:
            ok, line = _on(body, mood)
            rows.append((body.label, "paper walk (the mood's own values)", True, ok, line))
    width = max(len(r[0]) for r in rows)
    gw = max(len(r[1]) for r in rows)
    refused = 0
    for label, walk, counts, ok, line in rows:
        refused += counts and not ok
        print(f"  {label:<{width}}  {walk:<{gw}}  {line}")
    return 2 if refused else 0


def run(args: argparse.Namespace) -> int:
    if args.check:
        return check(args.check)
    from biped.synthesis.mood import list_moods

    moods = list_moods()
    width = max(len(n) for n, _ in moods)
    gaits = []
    if args.details:
        from biped.servo.config import load_config

        gaits = [(c, g) for c in map(load_config, shipped_configs())
                 if (g := _robot_gait(c)) is not None]
    for name, desc in moods:
        print(f"{name:<{width}}  {desc}")
        if args.details:
            from biped.gait.moodgait import gait_params
            from biped.synthesis.walk import build_walk

            pad = " " * (width + 2)
            for config, gait in gaits:
                p = gait_params(name, gait.body, config, gait.factors)
                print(f"{pad}{config.name}, robot gait: {robot_figures(p)}")
            w = build_walk(name)
            print(f"{pad}from the human walk (the mood file): {w.speed_mps:.2f} m/s, "
                  f"{120.0 / w.period_s:.0f} steps/min, stride {w.stride_m:.2f} m, "
                  f"cycle {w.period_s:.2f} s")
    return 0
