"""Reading a recording of either form (:mod:`biped.files.recording`: CSV and the common
parts; :mod:`biped.files.bvh_read`: BVH), chosen by the file's suffix: the one entry point
``biped fit-mood`` reads through."""

from __future__ import annotations

from pathlib import Path

from biped.files.bvh_read import read_bvh_recording
from biped.files.recording import Recording, RecordingError, read_csv_recording

__all__ = ["read_recording"]


def read_recording(path: str | Path) -> Recording:
    """A recording from a ``.csv`` or ``.bvh`` file."""
    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        return read_bvh_recording(path)
    if suffix in (".csv", ".txt"):
        return read_csv_recording(path)
    raise RecordingError(f"unknown kind of recording {suffix or '(no suffix)'!r}; valid: a "
                         ".csv of biped dump's columns or a .bvh motion capture", file=str(path))
