#!/usr/bin/env python3
"""Derive the robot gait's factors for every packaged robot config with a body and write
them to ``biped/robots/factors.json`` (package data), so that a first walk on a packaged
robot starts at once instead of deriving them (20-60 s).

Each entry is keyed by the factors' cache key (:func:`biped.gait.moodgait.factors_key`: the
robot file's bytes, the config's proportions and limits, the shipped moods' bytes and the
gait and synthesis code), so a changed mood, robot file, config or gait makes the shipped
entry unread (the factors are derived as before) until this is run again:

    python3 tools/ship_factors.py           # regenerate (after changing moods, gait, robots)
    python3 tools/ship_factors.py --check   # exit 1 if the shipped file is not what it writes

Nothing is read from any cache: each robot's factors are derived afresh.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.files.atomic import atomic_open  # noqa: E402
from biped.gait import load_body  # noqa: E402
from biped.gait.moodgait import SHIPPED_FACTORS, derive_factors, factors_key  # noqa: E402
from biped.servo.config import load_config, packaged_config, packaged_config_names  # noqa: E402


def shipped_text() -> str:
    """The file's text: every packaged robot with a body, its factors derived afresh."""
    entries = {}
    for name in packaged_config_names():
        config = load_config(packaged_config(name))
        if config.body is None:
            continue
        body = load_body(config.body)
        f = derive_factors(body, config)
        entries[factors_key(body, config)] = {"config": f"{name}.yaml", "robot": config.name,
                                              "factors": dict(f.__dict__)}
    data = {"about": "the robot gait's factors of the packaged robots, by their cache key; "
                     "written by tools/ship_factors.py (run it again after changing the "
                     "moods, the gait or the robot files)",
            "factors": dict(sorted(entries.items()))}
    return json.dumps(data, indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="compare with the shipped file instead of writing it (exit 1 if not "
                         "the same)")
    args = ap.parse_args(argv)
    text = shipped_text()
    if args.check:
        try:
            old = SHIPPED_FACTORS.read_text()
        except OSError:
            old = ""
        if old != text:
            print(f"{SHIPPED_FACTORS}: not the factors the code derives now; run "
                  "python3 tools/ship_factors.py", file=sys.stderr)
            return 1
        print(f"{SHIPPED_FACTORS}: up to date")
        return 0
    with atomic_open(SHIPPED_FACTORS) as fh:
        fh.write(text)
    print(f"wrote {SHIPPED_FACTORS}:")
    for entry in json.loads(text)["factors"].values():
        print(f"  {entry['robot']} ({entry['config']}): {entry['factors']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
