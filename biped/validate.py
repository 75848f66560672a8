"""Checks of the numbers a user gives (rates, durations, cycle counts, periods, speeds,
baud rates): each rule is written once here, with the one message that says it."""

from __future__ import annotations

import math

from biped.defaults import AUTO, MAX_SPEED, Speed
from biped.errors import UsageError

__all__ = ["SPEED_RULE", "baud_rate", "positive", "speed", "whole"]


def positive(value: object, key: str, *, at_most: float | None = None) -> float:
    """``value`` as a float if it is a finite number > 0 (and <= ``at_most``), else
    UsageError naming ``key``."""
    valid = "a finite number > 0" if at_most is None else f"a number > 0 and <= {at_most:g}"
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise UsageError(f"{value!r} is not a number; valid: {valid}", key=key) from None
    if not (math.isfinite(x) and x > 0) or at_most is not None and x > at_most:
        raise UsageError(f"{value!r} is out of range; valid: {valid}", key=key)
    return x


#: the rule of ``--speed``, said the same way by every command that takes it
SPEED_RULE = f"valid: {AUTO}, or a factor > 0 and <= {MAX_SPEED:g} (2 walks each cycle in half the time)"


def speed(value: object, key: str = "--speed") -> Speed:
    """A playback speed: ``"auto"`` or a factor in (0, MAX_SPEED]; else UsageError."""
    if value == AUTO:
        return AUTO
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and 0 < x <= MAX_SPEED):
        why = ("not a number" if math.isnan(x) else f"faster than {MAX_SPEED:g}, the most"
               if x > MAX_SPEED else "not above 0")
        raise UsageError(f"{value!r} is not a speed ({why}); {SPEED_RULE}", key=key)
    return x


def whole(value: object, key: str, *, minimum: int = 1) -> int:
    """``value`` as an int if it is a whole number >= ``minimum``, else UsageError."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and x == int(x) and x >= minimum):
        raise UsageError(f"{value!r} is not a count; valid: a whole number >= {minimum}", key=key)
    return int(x)


def baud_rate(value: object, key: str = "--baud") -> int:
    """A baud rate the Dynamixel SDK can open the port at, else UsageError listing them."""
    from biped.servo.config import SDK_BAUDRATES

    try:
        x = int(str(value))
    except ValueError:
        x = -1
    if x not in SDK_BAUDRATES:
        raise UsageError(f"{value!r} is not a baud rate dynamixel_sdk can open; valid: "
                         + ", ".join(map(str, SDK_BAUDRATES)), key=key)
    return x
