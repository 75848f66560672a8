"""SDK result codes and status error bytes -> the typed exceptions of biped.errors."""

from __future__ import annotations

import pytest
from dynamixel_sdk import robotis_def as rd
from hypothesis import given, settings
from hypothesis import strategies as st

from biped.bus.errors import (
    comm_error,
    hardware_error,
    has_alert,
    status_error,
)
from biped.protocol.packets import ERROR_BITS_1, ERROR_NUMBERS_2, HARDWARE_ERROR_BITS
from biped.errors import (
    BusError,
    CorruptPacketError,
    HardwareError,
    PortError,
    ServoError,
    ServoTimeoutError,
    StatusPacketError,
)


@pytest.mark.parametrize(
    "result, cls, builtin",
    [
        (rd.COMM_RX_TIMEOUT, ServoTimeoutError, TimeoutError),
        (rd.COMM_RX_WAITING, ServoTimeoutError, TimeoutError),
        (rd.COMM_RX_FAIL, ServoTimeoutError, TimeoutError),
        (rd.COMM_RX_CORRUPT, CorruptPacketError, OSError),
        (rd.COMM_TX_FAIL, PortError, OSError),
        (rd.COMM_PORT_BUSY, ServoError, OSError),
        (rd.COMM_TX_ERROR, ServoError, OSError),
        (rd.COMM_NOT_AVAILABLE, ServoError, OSError),
    ],
)
def test_comm_results_map_to_typed_errors(result, cls, builtin):
    err = comm_error(result, 7, "read present position")
    assert type(err) is cls
    assert isinstance(err, builtin) and isinstance(err, BusError)
    text = str(err)
    assert "7" in text and "read present position" in text
    if isinstance(err, ServoError):
        assert err.servo_id == 7


def test_comm_success_is_not_an_error():
    with pytest.raises(ValueError):
        comm_error(rd.COMM_SUCCESS, 1)


def test_unknown_comm_result_still_typed():
    err = comm_error(-12345, 3)
    assert isinstance(err, ServoError) and "-12345" in str(err)


def test_timeout_names_broadcast_when_no_id():
    assert str(comm_error(rd.COMM_RX_TIMEOUT, None)).startswith("broadcast")


@pytest.mark.parametrize("number", sorted(ERROR_NUMBERS_2))
def test_protocol2_error_numbers(number):
    err = status_error(number, 12, 2.0, "write goal position")
    assert type(err) is StatusPacketError
    assert err.servo_id == 12 and err.error_byte == number
    assert ERROR_NUMBERS_2[number] in str(err)


def test_protocol2_named_reasons():
    assert "access" in str(status_error(7, 1, 2.0))
    assert "data limit" in str(status_error(6, 1, 2.0))
    assert "CRC" in str(status_error(3, 1, 2.0))


def test_protocol2_alert_alone_is_hardware_error():
    err = status_error(0x80, 4, 2.0)
    assert type(err) is HardwareError and err.exit_code == 3 and err.servo_id == 4


def test_protocol2_alert_with_number_keeps_the_number():
    err = status_error(0x80 | 4, 4, 2.0)
    assert type(err) is StatusPacketError and "hardware error alert" in str(err)


def test_no_error_is_none():
    assert status_error(0, 1, 2.0) is None and status_error(0, 1, 1.0) is None


@pytest.mark.parametrize("bit", sorted(ERROR_BITS_1))
def test_protocol1_each_bit(bit):
    err = status_error(bit, 9, 1.0)
    expected = HardwareError if bit in (0x01, 0x04, 0x20) else StatusPacketError
    assert type(err) is expected
    assert ERROR_BITS_1[bit] in str(err)


def test_protocol1_lists_every_bit():
    err = status_error(0b0100101, 2, 1.0)  # voltage, overheating, overload
    assert isinstance(err, HardwareError) and err.status == 0b0100101
    for bit in (0x01, 0x04, 0x20):
        assert ERROR_BITS_1[bit] in str(err)


@pytest.mark.parametrize("bit", sorted(HARDWARE_ERROR_BITS))
def test_hardware_error_status_bits(bit):
    err = hardware_error(5, bit)
    assert err.status == bit and err.servo_id == 5
    assert HARDWARE_ERROR_BITS[bit] in str(err) and "reboot" in str(err)


def test_hardware_error_several_bits_and_unknown():
    err = hardware_error(5, 0b1010_0100)
    assert "overload" in str(err) and "overheating" in str(err) and "0x80" in str(err)


def test_has_alert():
    assert has_alert(0x80, 2.0) and not has_alert(0x04, 2.0)
    assert has_alert(0x20, 1.0) and not has_alert(0x08, 1.0)


@settings(max_examples=200, deadline=None)
@given(error=st.integers(1, 255), protocol=st.sampled_from([1.0, 2.0]), sid=st.integers(0, 252))
def test_any_error_byte_gives_a_servo_error(error, protocol, sid):
    err = status_error(error, sid, protocol)
    assert isinstance(err, ServoError) and err.servo_id == sid
    assert str(err).startswith(f"servo {sid}: ") and len(str(err)) > len(f"servo {sid}: ")
