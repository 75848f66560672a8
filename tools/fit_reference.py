#!/usr/bin/env python3
"""How close the paper's representation comes to human normative data, and how close a mood.

Against Schwartz, Rozumalski & Trost's (2008) free-speed curves (the CSV shipped in
``biped/synthesis/data``), for linear and smooth interpolation, hip, knee and ankle:

- ``bound``: each joint's best 8 keyframe values (4 per leg, both legs alike) with no rule
  at all -- what 8 values a cycle can do;
- ``rules``: the fit under the paper's rules except that the swing foot may touch the
  ground (the plain fit; its walk is refused);
- ``fit``: what ``biped fit-mood`` writes (every rule, the swing foot 1 % of the leg length
  clear);
- each mood given with ``--mood`` (default: the shipped ``normal``).

    python3 tools/fit_reference.py [--mood normal --mood ./other.yaml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.files.reading import read_recording  # noqa: E402
from biped.synthesis import fit as F  # noqa: E402
from biped.synthesis.interp import fritsch_carlson  # noqa: E402
from biped.synthesis.mood import load_mood  # noqa: E402
from biped.synthesis.walk import build_walk  # noqa: E402

DATA = ROOT / "biped" / "synthesis" / "data" / "schwartz2008_free.csv"
JOINTS = (("hip", "right_thigh.x"), ("knee", "right_shin.x"), ("ankle", "right_heel.x"))


def _stats(f: np.ndarray, y: np.ndarray) -> str:
    return f"RMS {np.sqrt(np.mean((f - y) ** 2)):4.2f}  r {np.corrcoef(f, y)[0, 1]:.3f}"


def bound(rec, interp: str) -> list[str]:
    """Each joint's 8 values by plain least squares (Gauss-Newton for the smooth curve)."""
    out = []
    for _, dof in JOINTS:
        y = rec.curves[dof]

        def model(X: np.ndarray) -> np.ndarray:
            v = np.atleast_2d(X)[:, :, None]
            s = None if interp == "linear" else fritsch_carlson(v)
            return F._interp(v, s, rec.phase)[:, :, 0]

        prob = F._Problem(model, y, np.zeros(8), np.zeros((0, 8)), np.zeros(0))
        x = F._solve(prob, np.interp(np.arange(8) / 8, rec.phase, y), iterations=60)
        out.append(_stats(model(x)[0], y))
    return out


def of_walk(rec, walk) -> list[str]:
    angles = walk.angles_at(rec.phase)
    return [_stats(angles[:, F.IDX[dof]], rec.curves[dof]) for _, dof in JOINTS]


def plain(rec, interp: str) -> list[str]:
    """The fit with every rule but the swing foot's clearance."""
    keep = F._keeps_ground
    F._keeps_ground = lambda *a: True
    try:
        base = load_mood("normal")
        pelvis = F._fit_pelvis(rec, base, interp)
        from dataclasses import replace
        mood = replace(base, pelvis_y=pelvis["y"], pelvis_z=pelvis["z"])
        (sup, air), _ = F._fit_legs(rec, mood, interp, F.load_proportions("human"))
    finally:
        F._keeps_ground = keep
    seq = {d: np.array(sup[d] + air[d]) for d in ("thigh.x", "shin.x", "heel.x")}
    out = []
    for _, dof in JOINTS:
        v = seq[dof.split("_")[1]][None, :, None]
        # the right leg's own cycle: support keyframes 0-3, airborne 4-7 (smooth: its slopes
        # would couple the dofs; the plain walk is refused, so the linear curve is shown)
        out.append(_stats(F._interp(v, None, rec.phase)[0, :, 0], rec.curves[dof]))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mood", action="append", help="a mood to compare (default: normal)")
    args = ap.parse_args()
    rec = read_recording(DATA)
    print(f"against {DATA.name} ({len(rec.phase)} samples; thigh.x against hip flexion - "
          "pelvic tilt)")
    print(f"{'':28}" + "".join(f"{j:<22}" for j, _ in JOINTS))
    for interp in ("linear", "smooth"):
        rows = [("bound (8 values, no rule)", bound(rec, interp))]
        if interp == "linear":
            rows.append(("rules, swing foot free", plain(rec, interp)))
        fitted = F.fit_mood(rec, load_mood("normal"), interp=interp)
        rows.append(("fit-mood (every rule)", of_walk(rec, build_walk(fitted.mood, interp=interp))))
        for spec in args.mood or ["normal"]:
            rows.append((f"mood {spec}", of_walk(rec, build_walk(spec, interp=interp))))
        print(interp)
        for name, cells in rows:
            print(f"  {name:<26}" + "".join(f"{c:<22}" for c in cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
