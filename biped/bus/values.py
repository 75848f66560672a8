"""Values in control-table registers: little-endian bytes, signed where the table says."""

from __future__ import annotations

from typing import Sequence

from biped.servo.models import Register


def encode(value: int, reg: Register) -> list[int]:
    value = int(value)
    if value < 0 and not reg.signed:
        raise ValueError(f"negative value {value} for an unsigned {reg.size}-byte item")
    return list(value.to_bytes(reg.size, "little", signed=value < 0))


def decode(data: Sequence[int], reg: Register) -> int:
    return int.from_bytes(bytes(data[: reg.size]), "little", signed=reg.signed)
