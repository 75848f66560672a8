#!/usr/bin/env python3
"""Fit ``normal`` to human normative data and move the other shipped moods with it.

``normal``'s leg and pelvis values become the fit of Schwartz, Rozumalski & Trost's (2008)
free-speed curves (``biped fit-mood biped/synthesis/data/schwartz2008_free.csv``, linear
interpolation); every other shipped mood keeps its difference from normal (Unuma, Anjyo &
Takeuchi 1995: a mood is a difference from the normal walk), each value moved by what
normal's moved, then the nearest values that keep every rule
(:func:`biped.synthesis.fit.shift_mood`).  The value lists are rewritten in place in
``biped/synthesis/moods/*.yaml`` (comments and every other line kept; each file whole or
not at all); what moved and how each walk compares is printed.

    python3 tools/refit_moods.py [--dry-run]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.files.atomic import atomic_open  # noqa: E402
from biped.files.reading import read_recording  # noqa: E402
from biped.synthesis.fit import _four_text, fit_mood, shift_mood  # noqa: E402
from biped.synthesis.mood import MOOD_DIR, load_mood, mood_names  # noqa: E402
from biped.synthesis.walk import build_walk  # noqa: E402

DATA = ROOT / "biped" / "synthesis" / "data" / "schwartz2008_free.csv"


def rewrite(path: Path, mood, dry_run: bool) -> list[str]:
    """The file with its leg and pelvis lists replaced by ``mood``'s; the lines changed."""
    lines = path.read_text().splitlines(keepends=True)
    section, changed = None, []
    for i, line in enumerate(lines):
        top = re.match(r"^(\w+):", line)
        if top:
            section = top.group(1)
        m = re.match(r"^(  )([\w.]+): \[[^\]]*\](.*)$", line.rstrip("\n"))
        if not m or section not in ("support", "airborne", "pelvis"):
            continue
        key = m.group(2)
        if section == "pelvis":
            values = mood.pelvis_y if key == "y" else mood.pelvis_z
        else:
            values = mood.leg(section)[key]
        new = f"{m.group(1)}{key}: {_four_text(values)}{m.group(3)}\n"
        if new != line:
            changed.append(f"  {section}.{key}: {line.split(':', 1)[1].strip()} -> "
                           f"{_four_text(values)}")
            lines[i] = new
    if changed and not dry_run:
        with atomic_open(path) as fh:
            fh.write("".join(lines))
    return changed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dry-run", action="store_true", help="print, write nothing")
    args = ap.parse_args()
    old_normal = load_mood("normal")
    moods = {n: load_mood(n) for n in mood_names()}
    new = {"normal": fit_mood(read_recording(DATA), old_normal, name="normal")}
    for name in mood_names()[1:]:
        new[name] = shift_mood(moods[name], old_normal, new["normal"].mood)
    for name, fit in new.items():
        before, after = build_walk(moods[name]), build_walk(fit.mood)
        print(f"{name}: stride {before.stride_m:.3f} -> {after.stride_m:.3f} m, "
              f"{before.speed_mps:.2f} -> {after.speed_mps:.2f} m/s"
              + (f"; {len(fit.ground_moves)} values moved to clear the ground"
                 if fit.ground_moves else ""))
        if name == "normal":
            for j in fit.joints:
                print(f"  {j.name:<28} RMS {j.rms:5.2f} deg  r {j.r:.3f}")
        for line in rewrite(MOOD_DIR / f"{name}.yaml", fit.mood, args.dry_run):
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
