"""Fault injection for the emulated bus, each switchable per test, seeded.

Times (``at_s``) are seconds after the bus was created (:attr:`EmulatedChain.start`).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from biped.emulator.servo import HARDWARE_KINDS

__all__ = ["Faults"]


@dataclass
class Faults:
    """What goes wrong on the emulated bus.

    - ``drop_reply_fraction``: this fraction of status packets is never sent (the servo did
      the work, the answer is lost), so the host times out.
    - ``corrupt_crc_fraction``: this fraction of status packets arrives with a wrong CRC
      (1.0: checksum), so the host sees a corrupt packet.
    - ``absent``: ids that are not on the bus at all (never answer, never act).
    - :meth:`stop_answering`: a servo goes silent (and deaf) from ``at_s`` on.
    - :meth:`hardware_error`: a servo raises overload / overheating / voltage (also
      ``electrical_shock``, ``encoder`` on 2.0) at ``at_s``; it drops torque if its Shutdown
      mask says so, as the real firmware does, and reports it in every status packet.
    - ``port_vanish_after_packets``: after that many instruction packets the port is gone,
      failing as an unplugged USB adapter does under pyserial on POSIX: ``termios.error``
      from ``reset_input_buffer`` (the SDK's ``clearPort`` before every packet),
      ``serial.SerialException`` from ``write`` / ``read``, ``OSError`` from ``in_waiting``.
    - ``seed``: the random choices of the fractions are reproducible.
    """

    drop_reply_fraction: float = 0.0
    corrupt_crc_fraction: float = 0.0
    absent: set[int] = field(default_factory=set)
    port_vanish_after_packets: int | None = None
    seed: int = 0
    stops: dict[int, float] = field(default_factory=dict)
    hardware: list[tuple[int, float, str]] = field(default_factory=list)

    def __post_init__(self) -> None:
        for name in ("drop_reply_fraction", "corrupt_crc_fraction"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} = {value}; valid: 0..1")
        if self.port_vanish_after_packets is not None and self.port_vanish_after_packets < 0:
            raise ValueError("port_vanish_after_packets must be >= 0")
        self.absent = set(self.absent)
        self._rng = random.Random(self.seed)

    def stop_answering(self, servo_id: int, at_s: float) -> "Faults":
        """Servo ``servo_id`` stops answering (and acting) at ``at_s``."""
        self.stops[int(servo_id)] = float(at_s)
        return self

    def hardware_error(self, servo_id: int, at_s: float, kind: str) -> "Faults":
        """Servo ``servo_id`` raises hardware error ``kind`` at ``at_s``."""
        if kind not in HARDWARE_KINDS:
            raise ValueError(f"hardware error kind {kind!r}; valid: {', '.join(HARDWARE_KINDS)}")
        self.hardware.append((int(servo_id), float(at_s), kind))
        return self

    def drop(self) -> bool:
        return self.drop_reply_fraction > 0 and self._rng.random() < self.drop_reply_fraction

    def corrupt(self) -> bool:
        return self.corrupt_crc_fraction > 0 and self._rng.random() < self.corrupt_crc_fraction
