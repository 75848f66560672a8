"""Torque of the driven servos: on once before the ramp in, off once at the end.

The retries and the broadcast are the bus's (:meth:`DynamixelBus.torque_off`): the player
asks once.  What it keeps is the state torque was left in, which the ending reports.
"""

from __future__ import annotations

import enum

from biped.errors import BipedError, PortError

__all__ = ["TorqueControl", "TorqueState"]


class TorqueState(enum.Enum):
    OFF = "off"  # never switched on, or every servo confirmed it off
    ON = "on"  # switched on (or being switched on) and not off since
    UNCONFIRMED = "unconfirmed"  # off sent (the broadcast too), a servo did not confirm


class TorqueControl:
    """Switches torque and keeps :attr:`state`."""

    def __init__(self, bus) -> None:
        self.bus = bus
        self.state = TorqueState.OFF

    def on(self) -> None:
        self.state = TorqueState.ON  # first: a failure half-way must still end in torque off
        self.bus.torque_on()

    def off(self) -> str | None:
        """Torque off; returns what went wrong (a servo that did not confirm, the port
        lost), or None.  Never raises a BipedError: the ending must follow."""
        try:
            self.bus.torque_off()
        except PortError as err:
            return f"torque off: {err}"  # nothing reached the servos: the state stays
        except BipedError as err:
            self.state = TorqueState.UNCONFIRMED
            return str(err)
        self.state = TorqueState.OFF
        return None

    @staticmethod
    def must_switch_off(*, hold: bool, failed: bool, aborted: bool) -> bool:
        """Torque goes off at the end unless ``--hold`` after a normal ending."""
        return not hold or failed or aborted

    def summary(self, *, held: bool) -> str:
        """The summary's line about torque; ``held``: left on on purpose (``--hold``)."""
        if self.state is TorqueState.OFF:
            return "torque: off"
        if self.state is TorqueState.UNCONFIRMED:
            return "torque: switched off (broadcast), but not every servo confirmed it"
        if held:
            return "torque: left on (--hold): the servos hold the rest pose"
        return ("torque: could not be switched off: the servos hold their last goals until "
                "their power is cut")
