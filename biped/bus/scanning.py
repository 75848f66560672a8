"""Finding the servos: broadcast ping (Protocol 2.0) or one read per id (1.0), and the check
against the config.  A mixin of :class:`biped.bus.DynamixelBus`."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterable, Sequence

from dynamixel_sdk import robotis_def as rd

from biped.bus.ping import MAX_ID, PING_REPLY_BYTES, parse_ping_replies
from biped.bus.port import packet_timeout_ms
from biped.bus.probe import nothing_answers_error, probe
from biped.errors import CorruptPacketError, NothingAnswersError, ServoMismatchError, ServoTimeoutError
from biped.imu.opencr import device_name


@dataclass(frozen=True)
class ScanResult:
    """One servo found by :meth:`DynamixelBus.scan_details`."""

    id: int
    model_number: int
    firmware: int | None

    @property
    def model_name(self) -> str:
        return device_name(self.model_number) or "unknown"


def device_text(number: int) -> str:
    """``OpenCR (model 29696)``, ``XM430-W350 (model 1020)``, ``unknown model 7``."""
    name = device_name(number)
    return f"unknown model {number}" if name is None else f"{name} (model {number})"


_model_text = device_text




class ScanMixin:
    """scan / scan_details / check for :class:`biped.bus.DynamixelBus`."""

    # --- scan and check -------------------------------------------------------------

    def scan(self, ids: Iterable[int] | None = None, *, expected: Iterable[int] | None = None) -> dict[int, int]:
        """Servos that answer: id -> model number.

        Protocol 2.0: one broadcast ping, read until every ``expected`` id answered (or the
        wire time and return delays of 253 replies passed), then single pings for expected
        ids still silent.
        Protocol 1.0: each id of ``ids`` (default: ``expected``, else 0..252) is read once.
        """
        return {r.id: r.model_number for r in self.scan_details(ids, expected=expected)}

    def scan_details(self, ids: Iterable[int] | None = None, *,
                     expected: Iterable[int] | None = None) -> list[ScanResult]:
        """Like :meth:`scan`, with the firmware version where the reply carries it."""
        start = time.perf_counter()
        wanted = None if ids is None else set(int(i) for i in ids)
        exp = None if expected is None else set(int(i) for i in expected)
        if self.protocol == 2.0:
            found = self._broadcast_ping(exp if exp else wanted)
            for sid in sorted((exp or set()) - set(found)):
                hit = self._ping2(sid)
                if hit is not None:
                    found[sid] = hit
            if wanted is not None:
                found = {k: v for k, v in found.items() if k in wanted}
        else:
            targets = sorted(wanted if wanted is not None else (exp if exp else range(MAX_ID + 1)))
            found = {}
            for sid in targets:
                hit = self._ping1(sid, retries=self.retries if exp and sid in exp else 0)
                if hit is not None:
                    found[sid] = hit
        self.stats.last_scan_s = time.perf_counter() - start
        return [ScanResult(sid, m, fw) for sid, (m, fw) in sorted(found.items())]

    def _broadcast_ping(self, expected: set[int] | None) -> dict[int, tuple[int, int | None]]:
        tx = [0] * 10
        tx[4], tx[5], tx[6], tx[7] = rd.BROADCAST_ID, 3, 0, rd.INST_PING
        self._tx_failed(self.ph.txPacket(self.port, tx), "broadcast ping")
        port = self.port
        timeout_ms = packet_timeout_ms(
            self.baudrate, 10 + (MAX_ID + 1) * PING_REPLY_BYTES,
            latency_ms=port.latency_ms, margin_ms=port.margin_ms,
            # servos answer one after the other, each after its return delay
            reply_delay_ms=port.reply_delay_ms, replies=MAX_ID + 1,
        )
        deadline = time.monotonic() + timeout_ms / 1000.0
        buf = bytearray()
        found: dict[int, tuple[int, int | None]] = {}
        try:
            while True:
                # what has arrived, else (the read waiting up to the port's read wait) one reply
                chunk = port.readPort(max(port.getBytesAvailable(), PING_REPLY_BYTES))
                if chunk:
                    buf.extend(chunk)
                    self._parse_pings(buf, found)
                    if expected and expected <= found.keys():
                        break
                self._lost()
                if time.monotonic() > deadline:
                    break
        finally:
            port.is_using = False
        return found

    def _parse_pings(self, buf: bytearray, found: dict[int, tuple[int, int | None]]) -> None:
        self.stats.corrupt += parse_ping_replies(buf, found)

    def _ping2(self, sid: int) -> tuple[int, int | None] | None:
        def once() -> tuple[int, int | None]:
            self.port.replies = 1
            model, result, error = self.ph.ping(self.port, sid)
            self._check(result, error, sid, "ping", strict=False)
            return model, None

        try:
            return self._retry(once)
        except (ServoTimeoutError, CorruptPacketError):
            self.stats.failures -= 1  # an absent servo is a scan result, not a failure
            return None

    def _ping1(self, sid: int, retries: int) -> tuple[int, int | None] | None:
        """Protocol 1.0: one read of model number and firmware (addresses 0..2) is the ping."""

        def once() -> tuple[int, int | None]:
            self.port.replies = 1
            data, result, error = self.ph.readTxRx(self.port, sid, 0, 3)
            self._check(result, error, sid, "ping", strict=False)
            if len(data) < 3:
                raise CorruptPacketError(sid, "ping: short reply")
            return data[0] | (data[1] << 8), data[2]

        try:
            return self._retry(once, retries)
        except (ServoTimeoutError, CorruptPacketError):
            self.stats.failures -= 1
            return None

    def nothing_answers(self, ids: Iterable[int] | None = None) -> NothingAnswersError:
        """The error to raise when nothing answered: the other protocol and the common baud
        rates are probed (:func:`biped.bus.probe.probe`, expecting ``ids`` where known) and
        the message says which answers, or what to check (with an OpenCR in the config,
        the servos' power it switches)."""
        heard = probe(self.port, protocol=self.protocol, baudrate=self.baudrate, ids=ids)
        return nothing_answers_error(self.port_name, protocol=self.protocol,
                                     baudrate=self.baudrate, heard=heard,
                                     power_switch=self._power_switch_text())

    def _power_switch_text(self) -> str | None:
        imu = getattr(self, "imu", None)
        if imu is None or not imu.switches_power:
            return None
        return f"the {imu.model.name} (id {imu.id}) that switches it, its address 24"

    def check(self, servos: Sequence | None = None, *, imu=True) -> list[str]:
        """Compare the devices present with ``servos`` (default: the configured ones) and
        the config's IMU (``imu``: the bus's; None or False: none expected); raise
        :class:`ServoMismatchError` listing every missing servo or IMU and every one of the
        wrong model, or :class:`NothingAnswersError` (see :meth:`nothing_answers`) when
        nothing answers.  A device that answers on an id the config does not name is no
        reason to refuse (an OpenCR, a sensor, another chain's hub): the returned warnings
        name each (its model where it is known)."""
        servos = self.servos if servos is None else tuple(servos)
        spec = getattr(self, "imu", None) if imu is True else (imu or None)
        ids = [s.id for s in servos]
        expected = ids + ([spec.id] if spec is not None else [])
        found = self.scan(ids=None if self.protocol == 2.0 else expected, expected=expected)
        if expected and not found:
            raise self.nothing_answers(ids or None)
        diffs: list[str] = []
        for s in servos:
            if s.id not in found:
                diffs.append(f"servo {s.id} ({s.joint}, {s.model.name}) does not answer")
            elif found[s.id] != s.model.number:
                diffs.append(
                    f"servo {s.id} ({s.joint}) is {_model_text(found[s.id])}, "
                    f"the config says {s.model.name} (model {s.model.number})"
                )
        if spec is not None:
            if spec.id not in found:
                diffs.append(f"imu {spec.id} ({spec.model.name}) does not answer")
            elif found[spec.id] != spec.model.number:
                diffs.append(f"imu {spec.id} is {_model_text(found[spec.id])}, the config says "
                             f"{spec.model.name} (model {spec.model.number})")
        if ids and not any(i in found for i in ids) and spec is not None and spec.id in found \
                and spec.switches_power:
            diffs.append(f"no servo answers but the {spec.model.name} (id {spec.id}) does: is "
                         "the servos' power on (its address 24, the battery or supply)?")
        if diffs:
            raise ServoMismatchError(diffs)
        return [f"device {sid} ({_model_text(found[sid])}) answers but is not in the config; "
                "left alone" for sid in sorted(set(found) - set(expected))]
