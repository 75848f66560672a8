"""Steering a tabulated walk: turning it, step by step, without planning it again.

The walk is planned and tabulated straight; each footprint gets a planar frame (the last
one's moved by the straight advance and turned by the step's turn), a sole on the ground
stays in its footprint's frame, a swinging sole and the body blend from one frame to the
next, and the legs are solved again for the turned soles.  Why each choice, and what it
keeps of the plan's balance: docs/gait.md#steering."""

from __future__ import annotations

import bisect
import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

import numpy as np

from biped.gait.body import Body, convex_hull
from biped.gait.footsteps import minimum_jerk
from biped.gait.frames import TrackFrames
from biped.gait.ik import LegIK
from biped.gait.rig import SIDES
from biped.gait.rotation import rpy_matrix
from biped.gait.servo import ServoModel
from biped.gait.zmp import polygon_margin

__all__ = ["MAX_TURN_DEG", "Landing", "Steering", "StraightTrack"]

#: the most a walk turns per cycle (ROBOTIS's OP3 engine: 15 deg a step)
MAX_TURN_DEG = 30.0
_SCAN_S = 0.01  # the contact scan's grid (a double support is longer); each change is then bisected
#: the least gap kept between two soles on the ground (m)
CLEARANCE_M = 0.005
_SETTLE_S = 0.4  # the last double support's blend when the walk has no end yet
_BODY_SPREAD = 0.25  # the body turns over the double support and a quarter of the single support
_FD_S = 0.004
_SAME_LIFT_S = 0.01  # two lift-offs this near are the same one found again (steps are longer)
_LOOKAHEAD_S = 6.0  # footprints are found this far beyond the latest time asked  # the central differences of the legs' change (the servos' lag for it)


def _outline(poly: np.ndarray, centre, yaw: float, n: int = 12) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    p = poly @ np.array([[c, s], [-s, c]]) + np.asarray(centre)
    q = np.roll(p, -1, axis=0)
    u = np.linspace(0.0, 1.0, n, endpoint=False)[:, None, None]
    return (p[None] + u * (q - p)[None]).reshape(-1, 2), p


def _gap(a: np.ndarray, ca, ya: float, b: np.ndarray, cb, yb: float) -> float:
    """The gap between two soles (hulls ``a``, ``b`` about their centres, placed at ``ca``
    / ``cb`` turned ``ya`` / ``yb``): at most the true distance, negative where they
    overlap."""
    ea, pa = _outline(convex_hull(a), ca, ya)
    eb, pb = _outline(convex_hull(b), cb, yb)
    return float(-max(polygon_margin(ea, pb).max(), polygon_margin(eb, pa).max()))


@dataclass
class Landing:
    """One footprint: the foot (0 left, 1 right), its swing's lift-off and strike (track
    times), the cycles walked at the strike, its straight x, and its frame (set by
    :meth:`Steering._frames`): heading ``theta`` (rad) and origin ``gx, gy``."""

    foot: int
    t_lift: float
    t_land: float
    cycles: float
    x: float
    turn: float = 0.0  # this step's turn (rad)
    trim: float = 0.0  # the part of it the heading feedback added (rad)
    trim_sum: float = 0.0  # the feedback's turn up to and with this footprint (rad)
    theta: float = 0.0
    gx: float = 0.0
    gy: float = 0.0
    y: float = 0.0  # the sole's straight y
    out: float = 0.0  # how far the footprint is set outward to clear the other sole (m)
    took: tuple[float, float] = (0.0, 0.0)  # its share of the last step's turn and trim (rad)


class StraightTrack(Protocol):
    """What the steering turns: a straight walk's timeline and frames (a
    :class:`~biped.gait.track.GaitTrack`).  ``timeline``: its stretches in time order, each
    with ``kind``, ``t0``, ``t1``, ``period``, ``part.table`` and ``local(t)``."""

    body: Body
    servo: ServoModel
    polygons: tuple[np.ndarray, ...]

    @property
    def entries(self) -> Sequence[Any]: ...

    @property
    def duration_s(self) -> float | None: ...

    @property
    def timeline(self) -> Sequence[Any]: ...

    def sample_straight(self, times_s: Any) -> TrackFrames: ...


@dataclass
class Steering:
    """The footprints of ``track`` and their frames; :meth:`apply` turns frames sampled
    from the straight track.  ``rates``: (from track time, turn deg per cycle) set live,
    in force for steps lifting off at or after that time (else each entry's own);
    ``trims``: the same for a turn added on top of it (the heading feedback's,
    :mod:`biped.play.heading`), kept apart so that :meth:`trim_deg` can tell it."""

    track: StraightTrack
    rates: list[tuple[float, float]] = field(default_factory=list)
    trims: list[tuple[float, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        body = self.track.body
        self._ik = {s: LegIK(body, body.legs[s]) for s in SIDES}
        self._legs = [list(body.legs[s].joints) for s in SIDES]
        # each leg's joint turning about the vertical (the hip yaw), and the sign of its
        # turn about +z: the IK's first guess turns it by the sole's heading
        self._yaw_joint: list[tuple[int | None, float]] = []
        for s in SIDES:
            axes = [body.zero_axis(j) for j in body.legs[s].joints]
            up = [i for i, a in enumerate(axes) if abs(a[2]) > 0.9]
            self._yaw_joint.append((up[0], float(np.sign(axes[up[0]][2]))) if up else (None, 0.0))
        self._landings: list[Landing] = []
        self._by_foot: list[list[tuple[int, Landing]]] = [[], []]
        self._horizon = -1.0
        self._frozen = 0.0  # steps lifting off before this keep the turn they had
        self._cut = 0.0  # footprints lifting off from here on are found again
        self._x0: float | None = None  # the stance's straight x
        self._tables: dict[bool, tuple] = {}

    # ---------------------------------------------------------------- footprints

    def invalidate(self, notice_s: float) -> None:
        """The track changed from ``notice_s`` on (a stop, a change of walk, a turn rate):
        the footprints of steps lifting off from then on are found again (those before
        keep everything, their turn included)."""
        self._frozen = max(self._frozen, float(notice_s))
        self._cut = min(self._cut, float(notice_s))
        self._horizon = -1.0

    def bound_to(self, track: StraightTrack, notice_s: float | None) -> "Steering":
        """This steering for ``track``, a stop of the walk it steers (changed from
        ``notice_s`` on; None: not at all): a copy, so this one steers its own walk on
        unchanged; the footprints found so far and their turns are kept."""
        new = copy.copy(self)
        new.track = track
        new.rates = list(self.rates)
        new.trims = list(self.trims)
        new._landings = [dataclasses.replace(g) for g in self._landings]
        new._by_foot = [[(i, g) for i, g in enumerate(new._landings) if g.foot == k]
                        for k in range(2)]
        new._tables = {}
        if notice_s is not None:
            new.invalidate(notice_s)
        return new

    def set_rate(self, from_s: float, deg_per_cycle: float) -> None:
        self.rates.append((float(from_s), float(deg_per_cycle)))
        self.invalidate(from_s)

    def set_trim(self, from_s: float, deg_per_cycle: float) -> None:
        """Add ``deg_per_cycle`` to the turn of the steps lifting off at or after
        ``from_s`` (until the next trim)."""
        self.trims.append((float(from_s), float(deg_per_cycle)))
        self.invalidate(from_s)

    def _rate(self, t_lift: float, entry: int) -> float:
        live = [r for t, r in self.rates if t <= t_lift + 1e-9]
        return (live[-1] if live else self.track.entries[entry].turn_deg) \
            + self._trim(t_lift)

    def _trim(self, t_lift: float) -> float:
        live = [r for t, r in self.trims if t <= t_lift + 1e-9]
        return live[-1] if live else 0.0

    def _contact(self, t: np.ndarray) -> np.ndarray:
        tr = self.track
        segs = tr.timeline
        starts = np.array([s.t0 for s in segs])
        which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segs) - 1)
        out = np.empty((len(t), 2), dtype=bool)
        for k in np.unique(which):
            m = which == k
            u, _ = segs[k].local(t[m])
            tab = segs[k].part.table
            i = np.clip(np.searchsorted(tab.t, np.clip(u, tab.t[0], tab.t[-1]), side="right") - 1,
                        0, len(tab.t) - 1)
            out[m] = tab.contact[i]
        return out

    def _knot(self, a: float, b: float, k: int, want: bool) -> float:
        """Where in [a, b] foot ``k``'s contact becomes ``want``, exactly: a table changes it
        only at a knot, the timeline only where a stretch starts."""
        cands = []
        for seg in self.track.timeline:
            if seg.t1 < a - 1e-9 or seg.t0 > b + 1e-9:
                continue
            cands.append(seg.t0)
            ua = float(seg.local(np.array([max(a, seg.t0)]))[0][0])
            off = seg.part.table.t - ua
            if seg.kind == "cycle":
                off = np.concatenate([off, off + seg.period])
            cands += list(max(a, seg.t0) + off[(off >= -1e-9) & (off <= b - a + 1e-9)])
        for c in sorted(set(cands)):
            if a - 1e-9 <= c <= b + 1e-9:
                now, before = self._contact(np.array([c, c - 1e-9]))[:, k]
                if bool(now) == want and bool(before) != want:
                    return float(c)
        return b

    def _scan(self, t1: float) -> None:
        """The footprints up to track time ``t1``: those kept (lifting off before the
        last change's notice, or found before) and the ones after, found again."""
        tr = self.track
        kept = [g for g in self._landings if g.t_lift < self._cut - 1e-9]
        t0 = kept[-1].t_land if kept else 0.0
        end = tr.duration_s
        stop = t1 if end is None else min(t1, end + 1e-3)
        t = np.arange(t0, max(stop, t0) + _SCAN_S, _SCAN_S)
        con = self._contact(t)
        flips: list[tuple[float, int, bool]] = []
        for k in range(2):
            for i in np.nonzero(con[1:, k] != con[:-1, k])[0]:
                a, b = float(t[i]), float(t[i + 1])
                want = bool(con[i + 1, k])
                for _ in range(8):  # to 40 us, then onto the table's knot (exact)
                    mid = 0.5 * (a + b)
                    if bool(self._contact(np.array([mid]))[0, k]) == want:
                        b = mid
                    else:
                        a = mid
                b = self._knot(a, b, k, want)
                if b > t0 + 1e-9:
                    flips.append((b, k, want))
        flips.sort()
        lift: dict[int, float] = {}
        found: list[Landing] = []
        for time, k, down in flips:
            if not down:
                lift[k] = time
            elif k in lift:
                found.append(Landing(foot=k, t_lift=lift.pop(k), t_land=time, cycles=0.0, x=0.0))
        if found:
            fr = tr.sample_straight(np.array([g.t_land for g in found]))
            # the entry whose turn the step walks: the one in force when it lifts off (a
            # strike that begins an entry ends the step before it)
            lifted = tr.sample_straight(np.array([g.t_lift for g in found])).entry
            for g, c, e, x, y in zip(found, fr.cycles, lifted, fr.foot_pos[:, :, 0],
                                     fr.foot_pos[:, :, 1]):
                g.cycles, g.x, g.y = float(c), float(x[g.foot]), float(y[g.foot])
                g.turn = math.radians(self._rate(g.t_lift, int(e)))  # a rate, for now
                g.trim = math.radians(self._trim(g.t_lift))
        if self._x0 is None:
            self._x0 = float(tr.sample_straight(np.zeros(1)).foot_pos[0, :, 0].mean())
        self._landings = kept + found
        self._frames(len(kept))
        self._by_foot = [[(i, g) for i, g in enumerate(self._landings) if g.foot == k]
                         for k in range(2)]
        self._horizon = t1
        self._tables.clear()  # the frames changed, though their count and horizon may not
        self._cut = math.inf if end is not None else max(t0, t1 - 2.0 * _LOOKAHEAD_S)

    def _frames(self, i0: int) -> None:
        """Turns, frames and outward offsets of the footprints from index ``i0`` on."""
        gs = self._landings
        prev = gs[i0 - 1] if i0 > 0 else None
        prev_c = prev.cycles if prev is not None else 0.0
        for g in gs[i0:]:
            g.turn = g.turn * (g.cycles - prev_c)
            g.trim = g.trim * (g.cycles - prev_c)
            prev_c = g.cycles
        if self.track.duration_s is not None and len(gs) >= 2:
            # the last step brings the feet together: its turn goes to the four before it
            # (those not lifted yet), a quarter each: the swing hip turns by its step's
            # turn, so no step turns more than 5/8 of a cycle's
            # found again (a change of turn since), the last step's turn is given less
            # what the steps kept took of it before
            last = gs[-1]
            if len(gs) - 1 >= i0 and last.t_lift >= self._frozen - 1e-9:
                near = range(max(0, len(gs) - 5), len(gs) - 1)
                kept = [gs[i] for i in near if i < i0]
                takers = [gs[i] for i in near if i >= i0 and gs[i].t_lift >= self._frozen - 1e-9]
                turn = last.turn - sum(g.took[0] for g in kept)
                trim = last.trim - sum(g.took[1] for g in kept)
                for g in takers:
                    g.took = (turn / len(takers), trim / len(takers))
                    g.turn += g.took[0]
                    g.trim += g.took[1]
                last.turn = last.trim = 0.0
        if prev is None:
            theta, gx, gy, x, trim = 0.0, 0.0, 0.0, self._x0, 0.0
        else:
            theta, gx, gy, x, trim = prev.theta, prev.gx, prev.gy, prev.x, prev.trim_sum
        for g in gs[i0:]:
            dx = g.x - x
            gx, gy = gx + dx * math.cos(theta), gy + dx * math.sin(theta)
            theta += g.turn
            trim += g.trim
            g.theta, g.gx, g.gy, g.trim_sum = theta, gx, gy, trim
            x = g.x
        self._clear(i0)

    def _sole(self, g: Landing) -> tuple[float, float, float]:
        """A footprint's sole: centre x, y (set outward) and heading."""
        c, s = math.cos(g.theta), math.sin(g.theta)
        side = 1.0 if g.foot == 0 else -1.0
        return (g.gx - s * (g.y + side * g.out), g.gy + c * (g.y + side * g.out), g.theta)

    def _clear(self, i0: int) -> None:
        """Set each footprint from index ``i0`` on outward (across its heading) as far as it
        takes to keep ``CLEARANCE_M`` from the other sole where that one stands (turned
        soles side by side come closer at a corner)."""
        polys = self.track.polygons
        stance = self.track.sample_straight(np.zeros(1)).foot_pos[0]
        last: list[tuple[float, float, float]] = [  # each foot's sole: centre x, y, heading
            (float(stance[k, 0] - self._x0), float(stance[k, 1]), 0.0) for k in range(2)]
        for g in self._landings[:i0]:
            last[g.foot] = self._sole(g)
        for g in self._landings[i0:]:
            g.out = 0.0
            other = last[1 - g.foot]
            for _ in range(8):  # the gap grows slower than the offset at a slant: again
                at = self._sole(g)
                gap = _gap(polys[g.foot], at[:2], g.theta, polys[1 - g.foot], other[:2], other[2])
                if gap >= CLEARANCE_M - 1e-7:
                    break
                g.out += CLEARANCE_M - gap
            last[g.foot] = self._sole(g)

    def landings(self, until_s: float) -> list[Landing]:
        """The footprints whose strike is at or before ``until_s`` (track time)."""
        self._ensure(until_s)
        return [g for g in self._landings if g.t_land <= until_s]

    def first_lift(self, t_s: float) -> float | None:
        """The first lift-off at or after track time ``t_s`` (None: the walk stands by
        then)."""
        self._ensure(t_s + 1.0)
        return next((g.t_lift for g in self._landings if g.t_lift >= t_s - 1e-9), None)

    def _ensure(self, t_max: float) -> None:
        if t_max > self._horizon:
            end = self.track.duration_s
            self._scan(t_max + _LOOKAHEAD_S if end is None else max(t_max, end) + _LOOKAHEAD_S)

    def trim_deg(self, t: np.ndarray) -> np.ndarray:
        """(N,) the part of the body's heading at track times ``t`` that the trims turned
        (deg): the heading less it is the walk's as steered without them."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        self._ensure(float(np.max(t)) + 0.02)
        if not self.trims:
            return np.zeros(len(t))
        a, b, w = self._body_weights(t)
        sums = np.array([g.trim_sum for g in self._landings] + [0.0])  # the stance's last
        return np.degrees((1.0 - w) * sums[a] + w * sums[b])

    def trimmed_deg(self, before_s: float) -> float:
        """The trims' turn of the steps lifting off before track time ``before_s`` (deg):
        what they add to the heading once walked."""
        self._ensure(before_s)
        done = [g for g in self._landings if g.t_lift < before_s - 1e-9]
        return math.degrees(done[-1].trim_sum) if done else 0.0

    def _lifting(self, t_lift: float) -> tuple[Landing | None, float]:
        """The footprint whose swing lifts off at ``t_lift`` (found again after a change, a
        lift-off may move by a few microseconds), and the cycles its step walks."""
        self._ensure(t_lift + 1.0)
        for i, g in enumerate(self._landings):
            if abs(g.t_lift - t_lift) < _SAME_LIFT_S:
                return g, g.cycles - (self._landings[i - 1].cycles if i else 0.0)
        return None, 0.0

    def step_cycles(self, t_lift: float) -> float:
        """The cycles walked by the step lifting off at ``t_lift`` (0: none does)."""
        return self._lifting(t_lift)[1]

    def planned_turn_deg(self, t_lift: float) -> float:
        """That step's turn, the trims' part left out (deg)."""
        g, _ = self._lifting(t_lift)
        return 0.0 if g is None else math.degrees(g.turn - g.trim)

    # ---------------------------------------------------------------- the maps

    def _frame(self, n: int, shifted: bool = True) -> tuple[float, float, float, float]:
        """(X, gx, gy, theta) of footprint n (-1: the stance), set outward (``shifted``) or
        not."""
        if n < 0:
            return self._x0, 0.0, 0.0, 0.0
        g = self._landings[n]
        side = (g.out if g.foot == 0 else -g.out) if shifted else 0.0
        return g.x, g.gx - math.sin(g.theta) * side, g.gy + math.cos(g.theta) * side, g.theta

    def _table(self, shifted: bool) -> np.ndarray:
        """(K + 1, 4) every footprint's frame, the stance's last (index -1)."""
        key = (len(self._landings), self._horizon, shifted)
        cached = self._tables.get(shifted)
        if cached is None or cached[0] != key:
            rows = [self._frame(i, shifted) for i in range(len(self._landings))]
            cached = (key, np.array(rows + [self._frame(-1)], dtype=float).reshape(-1, 4))
            self._tables[shifted] = cached
        return cached[1]

    def _outward(self, n: np.ndarray) -> np.ndarray:
        """(N, 2) the world offset by which footprints ``n`` are set outward."""
        return self._table(True)[n, 1:3] - self._table(False)[n, 1:3]

    def _body_weights(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        gs = self._landings
        lands = [g.t_land for g in gs]
        n = len(t)
        a = np.empty(n, dtype=np.int64)
        b = np.empty(n, dtype=np.int64)
        w = np.ones(n)
        w_ds = np.ones(n)
        end = self.track.duration_s
        for i, ti in enumerate(t):
            k = bisect.bisect_right(lands, ti) - 1  # the last strike at or before ti
            if k < 0:
                a[i] = b[i] = -1
                continue
            a[i], b[i] = k - 1, k
            if k + 1 < len(gs) and ti < gs[k + 1].t_lift:
                w_ds[i] = float(minimum_jerk(np.array([(ti - gs[k].t_land)
                                                       / (gs[k + 1].t_lift - gs[k].t_land)]))[0])
            if k + 1 < len(gs):  # the double support and part of the next single support
                g = gs[k + 1]
                nxt = g.t_lift + _BODY_SPREAD * (g.t_land - g.t_lift)
            else:
                nxt = end if end is not None and end > gs[k].t_land + 1e-6 else \
                    gs[k].t_land + _SETTLE_S
            span = nxt - gs[k].t_land
            w[i] = 1.0 if ti >= nxt else float(minimum_jerk(np.array([(ti - gs[k].t_land) / span]))[0])
            if k + 1 >= len(gs):
                w_ds[i] = w[i]
        self._w_ds = w_ds
        return a, b, w

    def _foot_weights(self, t: np.ndarray, foot: int
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        mine = self._by_foot[foot]
        lifts = [g.t_lift for _, g in mine]
        n = len(t)
        a = np.full(n, -1, dtype=np.int64)
        b = np.full(n, -1, dtype=np.int64)
        w = np.ones(n)
        for i, ti in enumerate(t):
            k = bisect.bisect_right(lifts, ti) - 1  # the last swing lifting at or before ti
            if k < 0:
                continue
            idx, g = mine[k]
            a[i] = mine[k - 1][0] if k > 0 else -1
            b[i] = idx
            if ti < g.t_land:
                s = (ti - g.t_lift) / (g.t_land - g.t_lift)
                w[i] = float(minimum_jerk(np.array([s]))[0])
        return a, b, w

    def _place(self, xy: np.ndarray, a: np.ndarray, b: np.ndarray, w: np.ndarray,
               shifted: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) straight points placed by the blend of frames a -> b (weight w), and the
        blended heading (N,)."""
        tab = self._table(shifted)
        fa, fb = tab[a], tab[b]
        out = np.zeros((len(xy), 2))
        for f, weight in ((fa, 1.0 - w), (fb, w)):
            lx = xy[:, 0] - f[:, 0]
            c, s = np.cos(f[:, 3]), np.sin(f[:, 3])
            px = f[:, 1] + c * lx - s * xy[:, 1]
            py = f[:, 2] + s * lx + c * xy[:, 1]
            out += weight[:, None] * np.stack([px, py], axis=1)
        return out, (1.0 - w) * fa[:, 3] + w * fb[:, 3]

    # ---------------------------------------------------------------- frames

    def apply(self, fr: TrackFrames) -> TrackFrames:
        """The straight frames ``fr`` turned (see the module)."""
        t = fr.time_s
        if len(t) == 0:
            return fr
        self._ensure(float(np.max(t)) + 0.02)
        tr = self.track
        step = np.diff(t)
        even = len(t) >= 2 and step.min() > 0 and np.ptp(step) < 1e-9 and step[0] <= 0.01
        if even:  # the player's frames: one solve over them and one frame either side
            h = float(step[0])
            wide = np.concatenate([[t[0] - h], t, [t[-1] + h]])
            placed, d = self._turned(tr.sample_straight(wide))
            placed = {k: v[1:-1] for k, v in placed.items()}
            delta, d_lo, d_hi = d[1:-1], d[:-2], d[2:]
        else:  # the times and either side of each in one solve (the player's, with
            # balance: a frame at a time)
            h, n = _FD_S, len(t)
            placed, d = self._turned(tr.sample_straight(np.concatenate([t, t - h, t + h])))
            placed = {k: v[:n] for k, v in placed.items()}
            delta, d_lo, d_hi = d[:n], d[n:2 * n], d[2 * n:]
        angles = fr.angles_deg + delta
        # the legs' change moves: the servos' lag for it, as the plan's own commands have
        # theirs (u = q + b q' / k; the load's part is left as planned, and the rotor's
        # inertia, J q'' / k, a quarter of the lag at the cycle's rate, is left out: a
        # second difference of the change picks up the table's kinks at each strike)
        rad = np.radians
        extra = np.degrees(tr.servo.command(rad(delta), rad((d_hi - d_lo) / (2 * h)),
                                            np.zeros_like(delta), np.zeros_like(delta)))
        return dataclasses.replace(fr, angles_deg=angles, command_deg=fr.command_deg + extra,
                                   **placed)

    def _turned(self, fr: TrackFrames, warm: np.ndarray | None = None
                ) -> tuple[dict, np.ndarray]:
        """The placed fields of ``fr`` (TrackFrames names) and the legs' change (N, J)
        degrees."""
        t = fr.time_s
        ba, bb, bw = self._body_weights(t)
        # the body turns over the double support and a quarter of the single support, and moves
        # from one footprint's outward offset to the next's over the double support
        wd = self._w_ds[:, None]
        shift = (1.0 - wd) * self._outward(ba) + wd * self._outward(bb)
        feet_w = [self._foot_weights(t, k) for k in range(2)]

        def body(xy: np.ndarray) -> np.ndarray:
            return self._place(xy, ba, bb, bw, shifted=False)[0] + shift

        heading = self._place(np.zeros((len(t), 2)), ba, bb, bw)[1]
        foot_pos = fr.foot_pos.copy()
        yaw = np.empty((len(t), 2))
        for k in range(2):
            foot_pos[:, k, :2], yaw[:, k] = self._place(fr.foot_pos[:, k, :2], *feet_w[k])
        torso = fr.torso_pos.copy()
        torso[:, :2] = body(fr.torso_pos[:, :2])
        com = fr.com.copy()
        com[:, :2] = body(fr.com[:, :2])
        rpy = fr.torso_rpy_deg.copy()
        rpy[:, 2] += np.degrees(heading)
        delta = np.zeros_like(fr.angles_deg)
        if np.any(np.abs(yaw - heading[:, None]) > 1e-12) or np.any(heading != 0):
            delta = self._legs_again(fr, torso, heading, foot_pos, yaw, feet_w, warm)
        placed = dict(com=com, zmp=body(fr.zmp), zmp_plan=body(fr.zmp_plan), foot_pos=foot_pos,
                      torso_pos=torso, torso_rpy_deg=rpy, foot_yaw_deg=np.degrees(yaw),
                      heading_deg=np.degrees(heading))
        return placed, delta

    def _legs_again(self, fr: TrackFrames, torso: np.ndarray, heading: np.ndarray,
                    foot_pos: np.ndarray, yaw: np.ndarray, feet_w,
                    warm: np.ndarray | None = None) -> np.ndarray:
        """(N, J) degrees to add to the straight angles: each leg solved for its sole's
        turned place and heading relative to the turned torso, from ``warm`` (N, J)
        degrees (a solution nearby) or the straight angles with the hip turned."""
        r = np.radians(fr.torso_rpy_deg)
        rot_s = rpy_matrix(r[:, 0], r[:, 1], r[:, 2])  # the straight torso's axes
        q = np.radians(fr.angles_deg)
        delta = np.zeros_like(q)
        zero = np.zeros(len(heading))
        for k, s in enumerate(SIDES):
            cols = self._legs[k]
            ik = self._ik[s]
            p_rel, r_rel, _, _ = ik.sole(q[:, cols])
            sole_s = fr.torso_pos + np.einsum("nab,nb->na", rot_s, p_rel)  # straight world
            sole_w = sole_s.copy()
            sole_w[:, :2] = self._place(sole_s[:, :2], *feet_w[k])[0]
            rz_t = rpy_matrix(zero, zero, heading)
            rot_t = rz_t @ rot_s  # the turned torso's axes
            rel = np.einsum("nba,nb->na", rot_t, sole_w - torso)
            rot_rel = np.swapaxes(rot_s, -1, -2) @ rpy_matrix(zero, zero, yaw[:, k] - heading) \
                @ rot_s @ r_rel
            if warm is not None:
                q0 = np.radians(warm[:, cols])
            else:
                q0 = q[:, cols].copy()
                j, sign = self._yaw_joint[k]
                if j is not None:
                    q0[:, j] += (yaw[:, k] - heading) * sign
            res = ik.solve(rel, rot_rel, q0=q0)
            delta[:, cols] = res.q - q[:, cols]
        return np.degrees(delta)
