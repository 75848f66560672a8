"""Reading what a matplotlib figure drew and what a PNG holds, for the plot tests."""

from __future__ import annotations

import struct
import zlib


def lines_by_gid(fig) -> dict[str, list]:
    """Every line with a gid: gid -> [(axes, line), ...]."""
    out: dict[str, list] = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_gid():
                out.setdefault(line.get_gid(), []).append((ax, line))
    return out


def suptitle(fig) -> str:
    return fig.get_suptitle() if hasattr(fig, "get_suptitle") else fig._suptitle.get_text()  # < 3.8


def png_size(path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR, after checking signature and chunk CRC."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    body = data[16:16 + 13]
    (crc,) = struct.unpack(">I", data[29:33])
    assert crc == zlib.crc32(b"IHDR" + body)
    width, height = struct.unpack(">II", body[:8])
    assert data.endswith(b"IEND\xaeB`\x82")
    return width, height
