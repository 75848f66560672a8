"""The checks of numbers a user gives: one rule each, one message each."""

from __future__ import annotations

import math

import pytest

from biped import defaults, validate
from biped.errors import UsageError


@pytest.mark.parametrize("value", [1, "2.5", 1e-9, 1000.0])
def test_positive_takes_finite_numbers_above_zero(value):
    assert validate.positive(value, "--x") == float(value)


@pytest.mark.parametrize("value", [0, -1, "abc", None, math.inf, math.nan, "1e400"])
def test_positive_refuses_naming_the_key(value):
    with pytest.raises(UsageError, match=r"^--x: .*valid: a finite number > 0") as err:
        validate.positive(value, "--x")
    assert err.value.exit_code == 2


def test_positive_with_a_bound_says_the_bound():
    assert validate.positive(1000, "--rate", at_most=1000.0) == 1000.0
    for bad in (1000.5, 0):
        with pytest.raises(UsageError, match=r"valid: a number > 0 and <= 1000"):
            validate.positive(bad, "--rate", at_most=1000.0)


def test_speed_auto_or_a_factor_one_message_for_every_bad_value():
    assert validate.speed("auto") == defaults.AUTO
    assert validate.speed("2") == 2.0 and validate.speed(defaults.MAX_SPEED) == defaults.MAX_SPEED
    messages = set()
    for bad in ("fast", "100", "0", "-1", "nan", "inf", None):
        with pytest.raises(UsageError) as err:
            validate.speed(bad)
        messages.add(str(err.value).split("; ", 1)[1])
    assert messages == {validate.SPEED_RULE}


def test_whole_and_baud_rate():
    assert validate.whole("3", "--read-every") == 3
    for bad in ("0", "1.5", "x"):
        with pytest.raises(UsageError, match="whole number >= 1"):
            validate.whole(bad, "--read-every")
    assert validate.baud_rate("1000000") == 1_000_000
    with pytest.raises(UsageError, match="valid: 9600, 19200") as err:
        validate.baud_rate("12345")
    assert "--baud" in str(err.value)
