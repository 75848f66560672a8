"""Turning what the Dynamixel SDK reports into the typed exceptions of :mod:`biped.errors`.

The SDK answers every transaction with a ``COMM_*`` result code and, when a status packet
arrived, its error byte.  Nothing here talks to a port: these are pure functions from
those numbers (plus the servo id) to an exception whose message a user can act on.

Protocol 2.0 error byte: bit 7 is the *alert* (the servo has a hardware error; its
Hardware Error Status register says which), the low 7 bits hold one error *number*.
Protocol 1.0 error byte: one bit per condition; voltage, overheating and overload are
hardware alarms (:class:`HardwareError`), the others are errors in the instruction.
"""

from __future__ import annotations

from dynamixel_sdk import robotis_def as rd

from biped.protocol.packets import (
    ALERT_BIT,
    ERROR_BITS_1,
    ERROR_NUMBERS_2,
    HARDWARE_BITS_1,
    hardware_error_reasons,
)

from biped.errors import (
    BusError,
    CorruptPacketError,
    HardwareError,
    PortError,
    ServoError,
    ServoTimeoutError,
    StatusPacketError,
)

# --- COMM_* result codes ------------------------------------------------------------------

COMM_REASONS: dict[int, str] = {
    rd.COMM_PORT_BUSY: "the port is busy with another transaction",
    rd.COMM_TX_FAIL: "the instruction packet could not be written to the port",
    rd.COMM_RX_FAIL: "no status packet was received",
    rd.COMM_TX_ERROR: "the instruction packet is malformed or too long",
    rd.COMM_RX_WAITING: "the status packet is still arriving",
    rd.COMM_RX_TIMEOUT: "no answer (timeout)",
    rd.COMM_RX_CORRUPT: "corrupt status packet (bad checksum/CRC or truncated)",
    rd.COMM_NOT_AVAILABLE: "this instruction is not available in this protocol",
}


def comm_error(result: int, servo_id: int | None, what: str = "") -> BusError:
    """The exception for a failed SDK result code ``result`` (never ``COMM_SUCCESS``).

    ``what`` names the transaction ("read present position") and starts the reason.
    Timeouts and waiting become :class:`ServoTimeoutError`, corrupt packets
    :class:`CorruptPacketError`, a failed write to the port :class:`PortError`; the rest
    are :class:`ServoError` (or :class:`BusError` for a broadcast).
    """
    if result == rd.COMM_SUCCESS:
        raise ValueError("comm_error() called with COMM_SUCCESS")
    reason = COMM_REASONS.get(result, f"unknown SDK result {result}")
    if what:
        reason = f"{what}: {reason}"
    if result in (rd.COMM_RX_TIMEOUT, rd.COMM_RX_WAITING, rd.COMM_RX_FAIL):
        return ServoTimeoutError(servo_id, reason)
    if result == rd.COMM_RX_CORRUPT:
        return CorruptPacketError(servo_id, reason)
    if result == rd.COMM_TX_FAIL:
        who = "broadcast" if servo_id is None else f"servo {servo_id}"
        return PortError(f"{who}: {reason}; was the adapter unplugged?")
    return ServoError(servo_id, reason)


# The tables of what each error bit means are packet facts: biped.protocol.packets has them.


def hardware_error(servo_id: int | None, status: int) -> HardwareError:
    """The :class:`HardwareError` for a Protocol 2.0 Hardware Error Status value."""
    reasons = hardware_error_reasons(status) or ["hardware error alert with no status bit set"]
    return HardwareError(
        servo_id,
        "hardware error: " + ", ".join(reasons) + "; torque is off until the servo is rebooted",
        status=status,
    )


def status_error(
    error: int, servo_id: int | None, protocol: float, what: str = ""
) -> ServoError | None:
    """The exception for a status packet's error byte, or None when it reports nothing.

    Protocol 2.0: an error number gives :class:`StatusPacketError`; the alert bit alone gives
    :class:`HardwareError` (without the detail: read Hardware Error Status for it, see
    :func:`hardware_error`).  Protocol 1.0: any of voltage/overheating/overload gives
    :class:`HardwareError` (``status`` holds those bits), any other bit
    :class:`StatusPacketError`; every set bit is named.
    """
    error &= 0xFF
    if not error:
        return None
    prefix = f"{what}: " if what else ""
    if protocol == 1.0:
        reasons = [text for bit, text in ERROR_BITS_1.items() if error & bit]
        if error & 0x80:
            reasons.append("unknown error bit 7")
        if error & HARDWARE_BITS_1:
            return HardwareError(
                servo_id, prefix + "hardware error: " + ", ".join(reasons), status=error & HARDWARE_BITS_1
            )
        return StatusPacketError(servo_id, prefix + ", ".join(reasons), error_byte=error)
    number = error & 0x7F
    if number:
        reason = ERROR_NUMBERS_2.get(number, f"unknown error number {number}")
        if error & ALERT_BIT:
            reason += " (and the hardware error alert is set)"
        return StatusPacketError(servo_id, prefix + reason, error_byte=error)
    return HardwareError(
        servo_id, prefix + "hardware error alert (read Hardware Error Status for the cause)", status=0
    )


def has_alert(error: int, protocol: float) -> bool:
    """True when the error byte says the servo has a hardware error."""
    if protocol == 1.0:
        return bool(error & HARDWARE_BITS_1)
    return bool(error & ALERT_BIT)
