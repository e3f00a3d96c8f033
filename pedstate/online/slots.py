"""Track id -> slot: which row of the estimator's arrays holds each track, and when it expires.

Ids are kept sorted beside their slots, so a frame's lookup is one ``searchsorted`` whatever the
number of tracks; a tracker that sends the previous call's ids again, in the same order, skips
even that. A track unseen for more than ``max_age`` frames gives its slot back.
"""

from __future__ import annotations

import numpy as np


class SlotTable:
    """Slots for up to ``capacity`` tracks (grown on demand).

    Example:
        >>> table = SlotTable(max_age=2)
        >>> slots, new = table.assign(0, np.array([7, 9]))
        >>> table.seen(0, np.array([7, 9]), slots)
        >>> new.tolist(), table.assign(5, np.array([9]))[1].tolist()  # 9 expired after frame 2: new again
        ([True, True], [True])
    """

    def __init__(self, max_age: int = 30, capacity: int = 64):
        if max_age < 0:
            raise ValueError(f"max_age must be >= 0, got {max_age}")
        self.max_age, self.capacity = max_age, 0
        self.last_seen = np.zeros(0, np.int64)
        self._free = np.zeros(0, np.int64)  # free slots, taken from the end
        self._ids = np.zeros(0, np.int64)  # known track ids, sorted, and their slots
        self._slots = np.zeros(0, np.int64)
        self._next_expiry = 0  # no track can be stale before this frame
        self._last = None  # (ids, slots, frame) of the previous call
        self.grow(capacity)

    @property
    def ids(self) -> np.ndarray:
        return self._ids

    def grow(self, n: int) -> None:
        old = self.capacity
        if n <= old:
            return
        self.last_seen = np.concatenate([self.last_seen, np.zeros(n - old, np.int64)])
        self._mark = np.zeros(n, np.int64)  # scratch for the repeated-id check
        self._free = np.concatenate([np.arange(n - 1, old - 1, -1), self._free])
        self.capacity = n

    def reset(self) -> None:
        """Forget every track; capacity is kept."""
        self._ids, self._slots = self._ids[:0], self._slots[:0]
        self._free = np.arange(self.capacity - 1, -1, -1)
        self._next_expiry, self._last = 0, None

    def assign(self, frame: int, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Slots of ``ids`` (N,) at ``frame`` and which of them are new tracks (slots taken now).

        Raises ValueError if an id appears twice. Grows ``capacity`` when the free slots run out.
        """
        same = self._same_ids(frame, ids)  # before expiry moves slots
        self._expire(frame)  # first: a stale id that comes back is a new track
        if same:  # a tracker's common case: last call's ids, unique and in order, none of them stale
            return self._last[1], np.zeros(len(ids), bool)
        slots, found = self.find(ids)
        if len(ids) > 1 and self._repeated(ids, slots, found):
            raise ValueError(f"frame {frame}: a track id appears twice")
        new = ~found
        self._allocate(ids, slots, new)
        return slots, new

    def seen(self, frame: int, ids: np.ndarray, slots: np.ndarray) -> None:
        """Record that ``ids`` took their step at ``frame`` (after a successful step only)."""
        self.last_seen[slots] = frame
        self._last = (ids.copy(), slots, frame)

    def _expire(self, frame: int) -> None:
        if frame < self._next_expiry:  # no held track can be stale yet
            return
        stale = frame - self.last_seen[self._slots] > self.max_age
        if stale.any():
            self._free = np.concatenate([self._free, self._slots[stale]])
            self._ids, self._slots = self._ids[~stale], self._slots[~stale]
        # A lower bound: tracks seen from now on only raise the oldest last_seen.
        self._next_expiry = (self.last_seen[self._slots].min() if len(self._slots) else frame) + self.max_age + 1

    def _same_ids(self, frame: int, ids: np.ndarray) -> bool:
        """The previous call's ids again, seen at most ``max_age`` frames ago (so none has expired)."""
        if self._last is None:
            return False
        last, _, last_frame = self._last
        return (frame - last_frame <= self.max_age and len(last) == len(ids)
                and last.dtype == ids.dtype and np.array_equal(last, ids))

    def find(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Slots of the known ids (-1 for the others) and which are known."""
        if not len(self._ids):
            return np.full(len(ids), -1), np.zeros(len(ids), bool)
        pos = np.minimum(np.searchsorted(self._ids, ids), len(self._ids) - 1)
        found = self._ids[pos] == ids
        return np.where(found, self._slots[pos], -1), found

    def _repeated(self, ids: np.ndarray, slots: np.ndarray, found: np.ndarray) -> bool:
        """Whether an id appears twice, without sorting them all: known ids repeat iff their slots do."""
        known = slots[found]
        order = np.arange(len(known))
        self._mark[known] = order  # a repeated slot keeps only its last position
        new_ids = ids[~found]
        return bool((self._mark[known] != order).any()) or len(np.unique(new_ids)) != len(new_ids)

    def _allocate(self, ids: np.ndarray, slots: np.ndarray, new: np.ndarray) -> None:
        """Slots for the new ids, written into ``slots``."""
        k = int(new.sum())
        if not k:
            return
        if not len(self._ids):
            self._ids = self._ids[:0].astype(ids.dtype)  # ints or strings, as the caller's ids are
        if k > len(self._free):
            self.grow(max(2 * self.capacity, self.capacity + k))
        slots[new] = self._free[-k:][::-1]
        self._free = self._free[:-k]
        ids_all = np.concatenate([self._ids, ids[new]])
        order = np.argsort(ids_all, kind="stable")
        self._ids, self._slots = ids_all[order], np.concatenate([self._slots, slots[new]])[order]
