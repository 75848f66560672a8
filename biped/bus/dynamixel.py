"""The servo bus: the official Dynamixel SDK driven with typed errors and honest timeouts.

One :class:`DynamixelBus` owns one port (a :class:`biped.bus.port.Port`: which backend it is,
serial or emulated, is :mod:`biped.backends`' choice).  Every SDK result is checked; a
failure becomes a :mod:`biped.errors` exception naming the servo.  Reads that fail
transiently (timeout, corrupt reply) are retried ``retries`` times and counted in
:attr:`DynamixelBus.stats`; hardware errors and a lost port are never retried.

Where the SDK (``dynamixel-sdk`` 4.x for Python, as read in its source) falls short this
module works around it:

- ``broadcastPing`` always waits its full fixed time; :meth:`DynamixelBus.scan` sends the
  broadcast ping itself and stops as soon as the expected servos have answered.
- ``GroupSyncRead.rxPacket`` drops each reply's error byte and ``getData`` trusts the reply
  length; the replies are received here with ``readRx`` so that the error byte (hardware
  alert) and the length are checked.
- ``GroupBulkRead`` on Protocol 1.0 raises TypeError in SDK 4.1.0, and AX servos have no bulk
  read at all; Protocol 1.0 positions are a bulk read for MX servos, else read servo by servo.

Scanning is in :mod:`biped.bus.scanning`, the per-frame traffic in :mod:`biped.bus.group_io`
(mixins of :class:`DynamixelBus`); this module has the transactions, setup and status.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable, Sequence, TypeVar

from dynamixel_sdk import GroupSyncRead, GroupSyncWrite, PacketHandler
from dynamixel_sdk import robotis_def as rd

from biped.bus.errors import comm_error, hardware_error, status_error
from biped.protocol.packets import HARDWARE_BITS_1
from biped.bus.group_io import GroupIOMixin
from biped.bus.imu_io import ImuMixin
from biped.bus.port import Port
from biped.bus.ping import MAX_ID, PING_REPLY_BYTES, parse_ping_replies
from biped.bus.scanning import ScanMixin, ScanResult
from biped.bus.values import decode, encode
from biped.errors import BusError, CorruptPacketError, HardwareError, PortError, ServoTimeoutError
from biped.servo.models import Item, ModelSpec, Register

__all__ = ["BusStats", "DynamixelBus", "ScanResult", "parse_ping_replies", "position_limits",
           "velocity_value", "MAX_ID", "PING_REPLY_BYTES"]

T = TypeVar("T")

POSITION_MODE = 3  # OPERATING_MODE of X / MX(2.0)
XL320_JOINT_MODE = 2  # CONTROL_MODE of XL-320


@dataclass
class BusStats:
    """What went wrong on the bus and what it found out: ``retries`` counts transient
    failures that were retried, ``timeouts`` and ``corrupt`` the failed transactions by kind,
    ``failures`` those that failed after every retry, ``clipped`` goal positions clipped to
    the limits; ``fast_sync_read`` whether the servos answer Fast Sync Read (None: not tried),
    ``last_scan_s`` how long the last scan took."""

    retries: int = 0
    timeouts: int = 0
    corrupt: int = 0
    failures: int = 0
    clipped: int = 0
    fast_sync_read: bool | None = None
    last_scan_s: float = 0.0


def position_limits(spec) -> tuple[int, int]:
    """The configured limits of ``spec`` (a ServoSpec: ``min_deg``/``max_deg`` are the servo's
    own angle from its zero position) in steps (low, high), inside the model's range."""
    m: ModelSpec = spec.model
    a, b = int(m.position_of(spec.min_deg)), int(m.position_of(spec.max_deg))
    lo, hi = min(a, b), max(a, b)
    return max(lo, m.min_position), min(hi, m.max_position)


def velocity_value(spec) -> int:
    """PROFILE_VELOCITY / MOVING_SPEED for the servo's speed limit; 0 (no limit) when the
    limit is absent or not below the model's top speed."""
    m: ModelSpec = spec.model
    dps = float(spec.speed_limit_dps)
    if dps <= 0 or dps >= m.max_velocity_rpm * 6.0:
        return 0
    return max(1, int(round(dps / 6.0 / m.velocity_unit_rpm)))


class DynamixelBus(ScanMixin, GroupIOMixin, ImuMixin):
    """A Dynamixel bus on a :class:`~biped.bus.port.Port` (a context manager).

    ``servos`` (config order) are the servos :meth:`write_goals` and :meth:`read_positions`
    address.  ``close()`` turns torque off on them unless ``hold`` is set (or a
    :meth:`torque_off` has just been confirmed by every one of them).  ``imu``: the config's
    IMU on the bus (:class:`~biped.servo.config.ImuSpec`; see :mod:`biped.bus.imu_io`).
    """

    def __init__(
        self,
        port: Port,
        *,
        protocol: float,
        baudrate: int,
        servos: Sequence = (),
        retries: int = 2,
        hold: bool = False,
        imu=None,
    ) -> None:
        if float(protocol) not in (1.0, 2.0):
            raise ValueError(f"protocol {protocol} is not a Dynamixel protocol; valid: 1.0, 2.0")
        self.protocol = float(protocol)
        self.baudrate = int(baudrate)
        self.port = port
        self.ph = PacketHandler(self.protocol)
        self.retries = int(retries)
        self.hold = hold
        self.stats = BusStats()
        self._closed = False
        self.servos = tuple(servos)
        self.imu = imu
        self.ids = [s.id for s in self.servos]
        self.limits: dict[int, tuple[int, int]] = {s.id: position_limits(s) for s in self.servos}
        self._fast: bool | None = None if self.protocol == 2.0 else False
        self._goal_writers: list[tuple[GroupSyncWrite, list[int]]] | None = None
        self._read_groups: dict[tuple, GroupSyncRead] = {}
        self._fast_failures = 0
        self._torque_confirmed_off = False  # every servo acknowledged the last torque off
        if not self.port.is_open:
            self._open()

    # --- port -----------------------------------------------------------------------

    @property
    def port_name(self) -> str:
        """The device the bus talks on (``/dev/ttyUSB0``, ``emulated``)."""
        return self.port.getPortName()

    def _open(self) -> None:
        try:
            ok = self.port.setBaudRate(self.baudrate)
        except PortError:
            raise
        except (OSError, ValueError) as err:
            raise PortError(f"cannot open port {self.port_name}: {err}") from None
        if not ok:
            raise PortError(f"port {self.port_name}: baud rate {self.baudrate} is not supported")

    def subset(self, ids: Iterable[int]) -> DynamixelBus:
        """A bus for only the servos ``ids`` (kept in config order) on the same open port,
        protocol, baud rate, retries and ``hold``.  The two share the port: go on with the
        new one and close only it."""
        wanted = {int(i) for i in ids}
        unknown = wanted - set(self.ids)
        if unknown:
            raise ValueError(f"subset: servos {sorted(unknown)} are not on this bus")
        return DynamixelBus(self.port, protocol=self.protocol, baudrate=self.baudrate,
                            servos=[s for s in self.servos if s.id in wanted],
                            retries=self.retries, hold=self.hold, imu=self.imu)

    def __enter__(self) -> DynamixelBus:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Torque off on every configured servo (unless ``hold``), then close the port. Once."""
        if self._closed:
            return
        try:
            if (not self.hold and self.ids and self.port.port_error is None
                    and not self._torque_confirmed_off):
                try:
                    self.torque_off()
                except BusError:
                    pass  # best effort: a servo that is gone cannot hold torque either
        finally:
            self._closed = True
            try:
                self.port.closePort()
            except Exception:  # noqa: BLE001 - closing a lost port must not raise
                pass

    @property
    def closed(self) -> bool:
        return self._closed

    # --- transactions ---------------------------------------------------------------

    def _lost(self) -> None:
        err = self.port.port_error
        if err is not None:
            raise err
        if self._closed:
            raise PortError(f"port {self.port_name} is closed")

    def _check(self, result: int, error: int, sid: int | None, what: str, *, strict: bool = True) -> None:
        self._lost()
        if result != rd.COMM_SUCCESS:
            exc = comm_error(result, sid, what)
            if isinstance(exc, ServoTimeoutError):
                self.stats.timeouts += 1
            elif isinstance(exc, CorruptPacketError):
                self.stats.corrupt += 1
            raise exc
        if not strict:
            # a hardware alert does not stop torque-off, status reads, reboot, prepare;
            # an error in the instruction itself (range, access ...) still does
            error &= ~HARDWARE_BITS_1 if self.protocol == 1.0 else 0x7F
        if not error:
            return
        exc = status_error(error, sid, self.protocol, what)
        if isinstance(exc, HardwareError) and self.protocol == 2.0 and sid is not None:
            exc = self._hardware_detail(sid, what)
        if exc is not None:
            raise exc

    def _tx_failed(self, result: int, what: str, sid: int | None = None) -> None:
        """Raise for a failed transmission (or reception) of a group read: the SDK leaves
        ``is_using`` set then, which would make every later transaction COMM_PORT_BUSY."""
        if result != rd.COMM_SUCCESS:
            self.port.is_using = False
            self._check(result, 0, sid, what)

    def _hardware_detail(self, sid: int, what: str) -> HardwareError:
        model = self._model(sid)
        if model is None or not model.has(Item.HARDWARE_ERROR_STATUS):
            return HardwareError(sid, f"{what}: hardware error alert")
        try:
            status = self._read(sid, Item.HARDWARE_ERROR_STATUS, strict=False, retries=1)
        except BusError:
            return HardwareError(sid, f"{what}: hardware error alert (Hardware Error Status unreadable)")
        return hardware_error(sid, status)

    def _retry(self, fn: Callable[[], T], retries: int | None = None) -> T:
        attempts = 1 + (self.retries if retries is None else retries)
        last: BusError | None = None
        for attempt in range(attempts):
            try:
                return fn()
            except (ServoTimeoutError, CorruptPacketError) as err:
                last = err
                if attempt + 1 < attempts:
                    self.stats.retries += 1
        self.stats.failures += 1
        assert last is not None
        raise last

    def _model(self, sid: int) -> ModelSpec | None:
        for s in self.servos:
            if s.id == sid:
                return s.model
        return None

    def _reg(self, sid: int, item: Item, model: ModelSpec | None = None) -> Register:
        model = model or self._model(sid)
        if model is None:
            raise LookupError(f"servo {sid} is not configured on this bus; its control table is unknown")
        return model.reg(item)

    def _read(self, sid: int, item: Item, *, strict: bool = True, retries: int | None = None,
              model: ModelSpec | None = None) -> int:
        reg = self._reg(sid, item, model)
        what = f"read {item.name.lower()}"

        def once() -> int:
            self.port.replies = 1
            data, result, error = self.ph.readTxRx(self.port, sid, reg.address, reg.size)
            self._check(result, error, sid, what, strict=strict)
            if len(data) < reg.size:
                self.stats.corrupt += 1
                raise CorruptPacketError(sid, f"{what}: {len(data)} data bytes, expected {reg.size}")
            return decode(data, reg)

        return self._retry(once, retries)

    def _write(self, sid: int, item: Item, value: int, *, strict: bool = True,
               retries: int | None = None, model: ModelSpec | None = None) -> None:
        reg = self._reg(sid, item, model)
        what = f"write {item.name.lower()} = {value}"
        data = encode(value, reg)

        def once() -> None:
            self.port.replies = 1
            result, error = self.ph.writeTxRx(self.port, sid, reg.address, reg.size, data)
            self._check(result, error, sid, what, strict=strict)

        self._retry(once, retries)

    # --- setup ------------------------------------------------------------------------

    def _settings(self, spec) -> list[tuple[Item, int]]:
        m: ModelSpec = spec.model
        want: list[tuple[Item, int]] = []
        if m.has(Item.RETURN_DELAY_TIME):
            want.append((Item.RETURN_DELAY_TIME, 0))
        if m.has(Item.DRIVE_MODE):
            want.append((Item.DRIVE_MODE, 0))  # velocity-based profile, normal direction
        if m.has(Item.OPERATING_MODE):
            want.append((Item.OPERATING_MODE, POSITION_MODE))
        elif m.has(Item.CONTROL_MODE):
            want.append((Item.CONTROL_MODE, XL320_JOINT_MODE))
        lo, hi = self.limits.get(spec.id) or position_limits(spec)
        if m.has(Item.MIN_POSITION_LIMIT) and m.has(Item.MAX_POSITION_LIMIT):
            want += [(Item.MIN_POSITION_LIMIT, lo), (Item.MAX_POSITION_LIMIT, hi)]
        speed = Item.PROFILE_VELOCITY if m.has(Item.PROFILE_VELOCITY) else Item.MOVING_SPEED
        if m.has(speed):
            want.append((speed, velocity_value(spec)))
        return want

    def prepare(self, servos: Sequence | None = None) -> int:
        """Return delay 0, position mode, configured position limits and speed limit.

        Each item is read first and written only when it differs (EEPROM wears out); a servo
        that needs an EEPROM change gets torque off first.  Returns the number of writes.
        """
        servos = self.servos if servos is None else tuple(servos)
        writes = 0
        for spec in servos:
            m = spec.model
            changes = [(item, v) for item, v in self._settings(spec)
                       if self._read(spec.id, item, strict=False, model=m) != v]
            if not changes:
                continue
            if any(m.reg(item).eeprom for item, _ in changes):
                if self._read(spec.id, Item.TORQUE_ENABLE, strict=False, model=m):
                    self._write(spec.id, Item.TORQUE_ENABLE, 0, strict=False, model=m)
                    writes += 1
            for item, v in changes:
                self._write(spec.id, item, v, strict=False, model=m)
                writes += 1
        if servos and all(s.model.has(Item.RETURN_DELAY_TIME) for s in servos):
            self.port.reply_delay_ms = 0.0
        return writes

    def set_torque(self, enable: bool, ids: Iterable[int] | None = None) -> None:
        """:meth:`torque_on` or :meth:`torque_off`."""
        if enable:
            self.torque_on(ids)
        else:
            self.torque_off(ids)

    def torque_on(self, ids: Iterable[int] | None = None) -> None:
        """Torque on, servo by servo, each acknowledged (with the bus's retries); raises the
        first failure: :class:`HardwareError` for a faulted servo."""
        self._torque_confirmed_off = False
        for sid in self.ids if ids is None else [int(i) for i in ids]:
            self._write(sid, Item.TORQUE_ENABLE, 1)

    def torque_off(self, ids: Iterable[int] | None = None) -> None:
        """Torque off: for all of the bus's servos one broadcast write first (every servo
        drops torque within a packet time, even with one of them silent), then each servo's
        acknowledged write (with the bus's retries; a hardware alert does not stop it).  A
        servo that does not confirm stops no other; at the end a :class:`BusError` names
        every one that did not.  A lost port raises :class:`PortError` at once."""
        sids = self.ids if ids is None else [int(i) for i in ids]
        if not sids:
            return
        whole = set(sids) >= set(self.ids)
        if whole:  # a broadcast reaches every servo on the wire: only when all are meant
            self._broadcast_torque_off(sids)
        failed: list[BusError] = []
        for sid in sids:
            try:
                self._write(sid, Item.TORQUE_ENABLE, 0, strict=False)
            except PortError:
                raise
            except BusError as err:
                failed.append(err)
        if failed:
            if len(failed) == 1:
                raise failed[0]
            raise BusError("torque off not confirmed: " + "; ".join(str(e) for e in failed))
        if whole:
            self._torque_confirmed_off = True

    def _broadcast_torque_off(self, sids: list[int]) -> None:
        addresses = sorted({self._reg(sid, Item.TORQUE_ENABLE).address for sid in sids})
        for address in addresses:
            self.port.replies = 0
            result = self.ph.write1ByteTxOnly(self.port, rd.BROADCAST_ID, address, 0)
            self._check(result, 0, None, "broadcast torque off")

    def reboot(self, sid: int) -> None:
        """Reboot a servo (clears a hardware error; torque is off afterwards).  Protocol 2.0 only."""
        if self.protocol != 2.0:
            raise BusError(f"servo {sid}: Protocol 1.0 has no reboot; power-cycle the servo")

        def once() -> None:
            self.port.replies = 1
            result, error = self.ph.reboot(self.port, sid)
            self._check(result, error, sid, "reboot", strict=False)

        self._retry(once)

    # --- status ---------------------------------------------------------------------

    def read_hardware_status(self) -> dict[int, int]:
        """Hardware error bits per servo: Hardware Error Status on 2.0; on 1.0 the
        voltage/overheating/overload bits of the status packet's error byte."""
        if self.protocol == 2.0:
            out = {}
            for sid in self.ids:
                out[sid] = self._read(sid, Item.HARDWARE_ERROR_STATUS, strict=False)
            return out
        out = {}
        for sid in self.ids:
            reg = self._reg(sid, Item.PRESENT_TEMPERATURE)

            def once(sid=sid, reg=reg) -> int:
                self.port.replies = 1
                _, result, error = self.ph.readTxRx(self.port, sid, reg.address, reg.size)
                self._check(result, error, sid, "read status", strict=False)
                return error & HARDWARE_BITS_1

            out[sid] = self._retry(once)
        return out

    def read_temperatures(self) -> dict[int, int]:
        """Present temperature per servo, degC."""
        return self.read_item(Item.PRESENT_TEMPERATURE)

    def read_voltages(self) -> dict[int, float]:
        """Present input voltage per servo, volts."""
        return {k: v / 10.0 for k, v in self.read_item(Item.PRESENT_VOLTAGE).items()}

