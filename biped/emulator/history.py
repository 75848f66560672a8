"""The goals a servo accepted, kept in a ring of fixed size so that a servo that runs for a
day keeps the memory it had after a minute."""

from __future__ import annotations

from array import array
from typing import Iterator, overload

__all__ = ["GoalHistory", "HISTORY_CAPACITY"]

#: Goals kept per servo by default: 80 s of a 125 Hz walk, 160 kB per servo at most.
HISTORY_CAPACITY = 10_000


class GoalHistory:
    """The last ``capacity`` accepted goals as ``(t, goal)`` pairs, oldest first; it reads
    like the list it replaces (``len``, iteration, indexing, slices, ``==`` a list)."""

    __slots__ = ("capacity", "_t", "_goal", "_start", "dropped")

    def __init__(self, capacity: int = HISTORY_CAPACITY) -> None:
        if capacity < 0:
            raise ValueError(f"history capacity {capacity}; must be >= 0")
        self.capacity = int(capacity)
        self._t = array("d")
        self._goal = array("q")
        self._start = 0  # index of the oldest entry once the ring is full
        self.dropped = 0  # entries pushed out of the ring

    def append(self, t: float, goal: int) -> None:
        if self.capacity == 0:
            self.dropped += 1
            return
        if len(self._t) < self.capacity:
            self._t.append(t)
            self._goal.append(goal)
            return
        self._t[self._start] = t
        self._goal[self._start] = goal
        self._start = (self._start + 1) % self.capacity
        self.dropped += 1

    def clear(self) -> None:
        self._t = array("d")
        self._goal = array("q")
        self._start = 0

    def __len__(self) -> int:
        return len(self._t)

    def __bool__(self) -> bool:
        return len(self._t) > 0

    def _at(self, i: int) -> tuple[float, int]:
        k = (self._start + i) % len(self._t)
        return self._t[k], self._goal[k]

    @overload
    def __getitem__(self, i: int) -> tuple[float, int]: ...

    @overload
    def __getitem__(self, i: slice) -> list[tuple[float, int]]: ...

    def __getitem__(self, i):
        n = len(self._t)
        if isinstance(i, slice):
            return [self._at(k) for k in range(*i.indices(n))]
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError("goal history index out of range")
        return self._at(i)

    def __iter__(self) -> Iterator[tuple[float, int]]:
        return (self._at(k) for k in range(len(self._t)))

    def __eq__(self, other: object) -> bool:
        try:
            return list(self) == list(other)  # type: ignore[call-overload]
        except TypeError:
            return NotImplemented

    def __repr__(self) -> str:
        return f"GoalHistory({len(self)} of {self.capacity}, {self.dropped} dropped)"
