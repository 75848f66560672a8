"""Per-frame traffic: one sync write of every goal, one read of every present position.

Protocol 2.0 reads use Fast Sync Read while every servo answers it, else Sync Read; the
replies are received with the packet handler's ``readRx`` so that each status packet's error
byte (hardware alert) and length are checked, which ``GroupSyncRead.rxPacket`` and
``getData`` do not.  Protocol 1.0 reads are a bulk read when every servo is an MX (sent with
``bulkReadTx`` itself: the SDK's ``GroupBulkRead`` raises TypeError on 1.0), else one read per
servo.  A mixin of :class:`biped.bus.DynamixelBus`.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from dynamixel_sdk import GroupSyncRead, GroupSyncWrite
from dynamixel_sdk import robotis_def as rd

from biped.bus.errors import has_alert, status_error
from biped.bus.values import decode
from biped.errors import CorruptPacketError, HardwareError, ServoTimeoutError
from biped.servo.models import Item, Register


class GroupIOMixin:
    """write_goals / read_positions / read_item for :class:`biped.bus.DynamixelBus`."""

    # --- per-frame I/O --------------------------------------------------------------

    def _writers(self) -> list[tuple[GroupSyncWrite, list[int]]]:
        """One GroupSyncWrite per goal-position layout (one for a bus of a single model)."""
        if self._goal_writers is None:
            groups: dict[tuple[int, int], list[int]] = {}
            for i, s in enumerate(self.servos):
                reg = s.model.reg(Item.GOAL_POSITION)
                groups.setdefault((reg.address, reg.size), []).append(i)
            self._goal_writers = []
            for (addr, size), idx in groups.items():
                w = GroupSyncWrite(self.port, self.ph, addr, size)
                for i in idx:
                    w.addParam(self.servos[i].id, [0] * size)
                self._goal_writers.append((w, idx))
        return self._goal_writers

    def write_goals(self, positions: Sequence[int] | np.ndarray) -> None:
        """One sync write of every configured servo's goal position (config order).

        Positions outside the configured limits are clipped to them (counted in
        ``stats.clipped``): the bus is the last guard before the motors.
        """
        pos = np.asarray(positions, dtype=np.int64).reshape(-1)
        if pos.shape[0] != len(self.servos):
            raise ValueError(f"write_goals: {pos.shape[0]} positions for {len(self.servos)} servos")
        lo = np.array([self.limits[s.id][0] for s in self.servos], dtype=np.int64)
        hi = np.array([self.limits[s.id][1] for s in self.servos], dtype=np.int64)
        clipped = np.clip(pos, lo, hi)
        self.stats.clipped += int(np.count_nonzero(clipped != pos))
        for writer, idx in self._writers():
            size = writer.data_length
            for i in idx:
                writer.changeParam(self.servos[i].id, list(int(clipped[i]).to_bytes(size, "little", signed=True)))
            self.port.replies = 0
            result = writer.txPacket()
            self._check(result, 0, None, "sync write goal position")

    def read_positions(self) -> np.ndarray:
        """Present position of every configured servo (config order), int64 steps."""
        values = self.read_item(Item.PRESENT_POSITION)
        return np.array([values[s.id] for s in self.servos], dtype=np.int64)

    def read_item(self, item: Item, ids: Iterable[int] | None = None) -> dict[int, int]:
        """One item of several configured servos: sync read on 2.0 (fast when supported),
        servo by servo on 1.0.  Hardware alerts in the replies raise :class:`HardwareError`."""
        sids = self.ids if ids is None else [int(i) for i in ids]
        if not sids:
            return {}
        regs = {sid: self._reg(sid, item) for sid in sids}
        layouts = {(r.address, r.size) for r in regs.values()}
        if len(sids) == 1 or len(layouts) != 1:
            return {sid: self._read(sid, item) for sid in sids}
        reg = regs[sids[0]]
        if self.protocol == 1.0:
            if all(self._bulk_read1_ok(sid) for sid in sids):
                return self._retry(lambda: self._bulk_read1(sids, reg, item))
            return {sid: self._read(sid, item) for sid in sids}
        return self._retry(lambda: self._sync_read(sids, reg, item))

    def _bulk_read1_ok(self, sid: int) -> bool:
        """Whether the servo knows bulk read (on Protocol 1.0 the MX series does, AX does not)."""
        model = self._model(sid)
        return model is not None and model.bulk_read

    def _bulk_read1(self, sids: list[int], reg: Register, item: Item) -> dict[int, int]:
        """Protocol 1.0 bulk read, sent with the packet handler's own ``bulkReadTx`` (the
        SDK's ``GroupBulkRead`` calls it with one argument too many and raises TypeError)."""
        what = f"bulk read {item.name.lower()}"
        param: list[int] = []
        for sid in sids:
            param += [reg.size, sid, reg.address]
        self.port.replies = len(sids)
        self._tx_failed(self.ph.bulkReadTx(self.port, param, len(param)), what)
        return self._collect(sids, reg, what)

    def _sync_read(self, sids: list[int], reg: Register, item: Item) -> dict[int, int]:
        what = f"sync read {item.name.lower()}"
        if self._fast is not False:
            try:
                out = self._fast_sync_read(sids, reg, what)
            except (ServoTimeoutError, CorruptPacketError):
                if self._fast is None:
                    # fast sync read has not worked yet: does the normal one?  Two such
                    # failures (not one, which may be a lost reply) mean a servo lacks it.
                    out = self._normal_sync_read(sids, reg, what)
                    self._fast_failures += 1
                    if self._fast_failures >= 2:
                        self._fast = False
                        self.stats.fast_sync_read = False
                    return out
                # fast worked before: find the culprit servo with a normal sync read
                self.stats.retries += 1
                return self._normal_sync_read(sids, reg, what)
            self._fast = True
            self.stats.fast_sync_read = True
            return out
        return self._normal_sync_read(sids, reg, what)

    def _group(self, sids: list[int], reg: Register) -> GroupSyncRead:
        key = (tuple(sids), reg.address, reg.size)
        cache = self._read_groups
        grp = cache.get(key)
        if grp is None:
            grp = GroupSyncRead(self.port, self.ph, reg.address, reg.size)
            for sid in sids:
                grp.addParam(sid)
            cache[key] = grp
        return grp

    def _normal_sync_read(self, sids: list[int], reg: Register, what: str) -> dict[int, int]:
        grp = self._group(sids, reg)
        self.port.replies = len(sids)
        self._tx_failed(grp.txPacket(), what)
        return self._collect(sids, reg, what)

    def _collect(self, sids: list[int], reg: Register, what: str) -> dict[int, int]:
        """Receive one status packet per servo, in order, checking length and error byte."""
        out: dict[int, int] = {}
        errors: list[tuple[int, int]] = []
        for sid in sids:
            data, result, error = self.ph.readRx(self.port, sid, reg.size)
            self._tx_failed(result, what, sid)
            if len(data) != reg.size:
                self.stats.corrupt += 1
                raise CorruptPacketError(sid, f"{what}: {len(data)} data bytes, expected {reg.size}")
            out[sid] = decode(data, reg)
            if error:
                errors.append((sid, error))
        self._lost()
        self._raise_status(errors, what)
        return out

    def _fast_sync_read(self, sids: list[int], reg: Register, what: str) -> dict[int, int]:
        grp = self._group(sids, reg)
        self.port.replies = 1
        self._tx_failed(grp.fastSyncReadTxPacket(), what)
        block = reg.size + 4  # error, id, data, crc
        raw, result, _ = self.ph.fastSyncReadRx(self.port, rd.BROADCAST_ID, block * len(sids))
        self._check(result, 0, None, what)
        if len(raw) != block * len(sids):
            self.stats.corrupt += 1
            raise CorruptPacketError(None, f"{what}: fast reply of {len(raw)} bytes, expected {block * len(sids)}")
        out: dict[int, int] = {}
        errors: list[tuple[int, int]] = []
        wanted = set(sids)
        for k in range(len(sids)):
            b = raw[k * block: (k + 1) * block]
            sid = b[1]
            if sid not in wanted or sid in out:
                self.stats.corrupt += 1
                raise CorruptPacketError(sid, f"{what}: unexpected id {sid} in the fast reply")
            out[sid] = decode(b[2: 2 + reg.size], reg)
            if b[0]:
                errors.append((sid, b[0]))
        self._raise_status(errors, what)
        return out

    def _raise_status(self, errors: list[tuple[int, int]], what: str) -> None:
        for sid, error in errors:
            if has_alert(error, self.protocol) or error & 0x7F:
                exc = status_error(error, sid, self.protocol, what)
                if isinstance(exc, HardwareError) and self.protocol == 2.0:
                    exc = self._hardware_detail(sid, what)
                if exc is not None:
                    raise exc
