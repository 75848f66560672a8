"""What the gait derives once and reuses: in this process (a dict) and on disk (``.npz``
files under ``$XDG_CACHE_HOME/biped/gait``, else ``~/.cache/biped/gait``;
``$BIPED_CACHE_DIR`` overrides, an empty value turns the disk cache off).

A key is the SHA-256 of everything the result depends on (the robot file's bytes, the
parameters, the servo model, the config's limits, and the source of the code that
computes it: :data:`VERSION` and the gait, synthesis and servo-map modules), so a changed
input or a changed program is a new entry and a stale one is never read.  Writes go to a
temporary file renamed into place: a reader sees a whole file or none.  A file that cannot be read or written is
ignored (the result is computed again): the cache only saves time.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["VERSION", "cache_dir", "digest", "load", "store", "memo", "remember"]

#: A name for the cached format (the code's own source is hashed into every key too).
VERSION = "gait-track-1"
_CODE_DIRS = ("gait", "synthesis")
_CODE_FILES = ("servo/mapping.py",)


def _code_hash() -> bytes:
    """SHA-256 of the source the cached results come from."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    files = sorted(p for d in _CODE_DIRS for p in (root / d).rglob("*") if p.suffix in
                   (".py", ".yaml")) + [root / f for f in _CODE_FILES]
    for p in files:
        try:
            h.update(p.relative_to(root).as_posix().encode())
            h.update(p.read_bytes())
        except OSError:
            pass
    return h.digest()


_CODE = _code_hash()

_MEMORY: dict[str, Any] = {}


def cache_dir() -> Path | None:
    """Where the disk cache lives, or None when it is off."""
    own = os.environ.get("BIPED_CACHE_DIR")
    if own is not None:
        return Path(own).expanduser() if own.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "biped" / "gait"


def digest(*parts: Any) -> str:
    """A key for ``parts`` (bytes taken as they are, anything else by its repr)."""
    h = hashlib.sha256(VERSION.encode() + _CODE)
    for p in parts:
        b = p if isinstance(p, bytes) else repr(p).encode()
        h.update(len(b).to_bytes(8, "little"))
        h.update(b)
    return h.hexdigest()


def memo(key: str) -> Any:
    """What this process stored under ``key`` (None if nothing)."""
    return _MEMORY.get(key)


def load(key: str, kind: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """(arrays, metadata) stored under ``kind``/``key`` on disk, or None."""
    d = cache_dir()
    if d is None:
        return None
    path = d / kind / f"{key}.npz"
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files if k != "__meta__"}
            meta = json.loads(bytes(z["__meta__"]).decode())
        return arrays, meta
    except (OSError, ValueError, KeyError):
        return None


def store(key: str, kind: str, arrays: dict[str, np.ndarray], meta: dict[str, Any],
          value: Any = None) -> None:
    """Keep ``value`` in this process and ``arrays`` with ``meta`` (JSON) on disk."""
    if value is not None:
        _MEMORY[key] = value
    d = cache_dir()
    if d is None:
        return
    try:
        (d / kind).mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, __meta__=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
                 **arrays)
        fd, tmp = tempfile.mkstemp(dir=d / kind, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(buf.getvalue())
        os.replace(tmp, d / kind / f"{key}.npz")
    except OSError:
        pass


def remember(key: str, value: Any) -> None:
    """Keep ``value`` in this process only."""
    _MEMORY[key] = value
