"""The parts of biped play that stand alone: schedule, clock, ramp, telemetry, status."""

from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from biped.errors import UsageError
from biped.play.clock import FrameScheduler, VirtualClock
from biped.play.ramp import ramp_frames
from biped.play.schedule import ScheduledWalk, parse_schedule
from biped.play.status import PlayStats, StatusLine, summary_text
from biped.play.telemetry import Telemetry


# --- schedule parsing -------------------------------------------------------------------


def test_parse_schedule_entries_and_counts():
    s = parse_schedule("normal=2,tired:0.5=3,bored")
    assert [(e.spec, e.cycles) for e in s.entries] == [("normal", 2.0), ("tired:0.5", 3.0), ("bored", None)]
    assert s.total_cycles is None
    assert parse_schedule("normal=2,sad=1").total_cycles == 3.0


@pytest.mark.parametrize("bad", ["", "normal=2,,sad", "normal,sad", "normal=x", "normal=0", "normal=-1",
                                 "=3", "normal=inf"])
def test_parse_schedule_rejects_bad_text_with_usage_error(bad):
    with pytest.raises(UsageError) as err:
        parse_schedule(bad)
    assert "--schedule" in str(err.value)
    assert err.value.exit_code == 2


# --- crossfade --------------------------------------------------------------------------


@dataclass(frozen=True)
class _Frames:
    angles: np.ndarray


class _SineWalk:
    """A stand-in walk: every angle a sine of the walk's own phase, with an offset."""

    def __init__(self, period_s: float, offset: float) -> None:
        self.period_s = period_s
        self.offset = offset

    def sample(self, times):
        t = np.asarray(times, float)
        a = self.offset + 20 * np.sin(2 * np.pi * t / self.period_s)
        return _Frames(np.repeat(a[:, None], 55, axis=1))


def test_single_mood_is_sampled_at_exactly_speed_times_t():
    seen = []

    class Rec(_SineWalk):
        def sample(self, times):
            seen.append(float(times[0]))
            return super().sample(times)

    w = ScheduledWalk([Rec(0.6, 0)], [None], speed=1.0)
    ts = [k / 125 for k in range(300)]
    for t in ts:
        w.at(t)
    assert seen == ts
    seen.clear()
    w2 = ScheduledWalk([Rec(0.6, 0)], [None], speed=2.0)
    for t in ts:
        w2.at(t)
    assert seen == [2.0 * t for t in ts]


@settings(max_examples=50, deadline=None)
@given(st.floats(0.4, 2.0), st.floats(0.4, 2.0), st.floats(-30, 30), st.floats(1, 3))
def test_crossfade_never_jumps_and_its_cycle_rate_blends_periods(ta, tb, off, n):
    rate = 200.0
    w = ScheduledWalk([_SineWalk(ta, 0.0), _SineWalk(tb, off)], [n, None])
    frames = []
    t_end = (n + 2) * max(ta, tb) + 1
    k = 0
    while k / rate < t_end:
        f = w.at(k / rate)
        frames.append(f)
        k += 1
    cycles = np.array([f.cycles for f in frames])
    angles = np.array([f.angles[0] for f in frames])
    dphi = np.diff(cycles) * rate
    lo, hi = 1 / max(ta, tb), 1 / min(ta, tb)
    assert np.all(dphi > lo * 0.999) and np.all(dphi < hi * 1.001)
    # the largest per-frame change is bounded by the largest speed of either walk plus the fade
    max_speed = 20 * 2 * np.pi * hi + abs(off) * 1.5 / min(ta, tb) + 20 * 3
    assert np.max(np.abs(np.diff(angles))) * rate < max_speed * 1.05
    # settled in the second mood after the fade: equal to that mood at its cycle count
    last = frames[-1]
    assert last.entry == 1 and last.weight == 1.0
    assert last.angles[0] == pytest.approx(off + 20 * np.sin(2 * np.pi * last.cycles), abs=1e-6)


# --- clock ------------------------------------------------------------------------------


def test_scheduler_on_time_frames_are_due_at_start_plus_k_over_rate():
    clock = VirtualClock(10.0)
    sched = FrameScheduler(clock, 125.0)
    slots = [sched.next_slot() for _ in range(1000)]
    assert [s.index for s in slots] == list(range(1000))
    assert slots[-1].due == 10.0 + 999 / 125.0  # no accumulated drift
    assert all(s.lateness_s == 0.0 for s in slots)
    assert sched.overruns == 0


def test_scheduler_late_frame_sent_once_no_burst_overruns_counted():
    clock = VirtualClock(0.0)
    sched = FrameScheduler(clock, 100.0)
    assert sched.next_slot().index == 0
    clock.advance(0.0355)  # the work of frame 0 took 3.5 periods
    s = sched.next_slot()
    assert s.index == 3 and s.skipped == 2  # frames 1 and 2 dropped, 3 sent late once
    assert s.lateness_s == pytest.approx(0.0055)
    assert sched.overruns == 2
    nxt = sched.next_slot()
    assert nxt.index == 4 and nxt.lateness_s == 0.0


# --- ramp -------------------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-150, 150), st.floats(-150, 150), st.floats(10, 400)),
                min_size=1, max_size=20), st.sampled_from([50.0, 125.0, 300.0]))
def test_ramp_respects_every_speed_limit_and_ends_exactly(joints, rate):
    start = np.array([j[0] for j in joints])
    end = np.array([j[1] for j in joints])
    limit = np.array([j[2] for j in joints])
    frames = ramp_frames(start, end, limit, rate, fraction=0.5)
    path = np.vstack([start, frames])
    step = np.abs(np.diff(path, axis=0)) * rate
    assert np.all(step <= 0.5 * limit + 1e-9)
    assert np.array_equal(frames[-1], end)


# --- telemetry --------------------------------------------------------------------------


def test_telemetry_is_published_whole_only_at_close(tmp_path):
    path = tmp_path / "t.csv"
    tel = Telemetry(path, ["a", "b"], flush_every=2)
    for k in range(5):
        tel.row(stage="walk", time_s=k / 100, lateness_s=0.0001, mood="normal", cycles=k / 60,
                commanded=np.array([2048 + k, 2000]), present=None if k % 2 else np.array([2047, 2001]),
                read_errors=0, error="")
    assert not path.exists() and tel.partial.exists()
    tel.close()
    tel.close()
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 5 and not tel.partial.exists()
    assert rows[0]["a.cmd.steps"] == "2048" and rows[0]["b.present.steps"] == "2001"
    assert rows[1]["a.present.steps"] == ""


# --- status -----------------------------------------------------------------------------


def test_status_line_silent_off_a_terminal_and_summary_has_the_figures(capsys):
    import io

    buf = io.StringIO()
    line = StatusLine(buf)
    assert not line.enabled
    line.show("x", 0.0)
    assert buf.getvalue() == ""
    st_ = PlayStats(["a", "b"], 125.0)
    for k in range(10):
        st_.add_lateness(k * 1e-4)
    st_.add_tracking(np.array([1.0, 2.0]), np.array([1.5, 2.0]))
    st_.walk_frames, st_.first_walk_due, st_.last_walk_due = 126, 0.0, 1.0
    from biped.servo.mapping import LimitReport

    text = summary_text(st_, {"a": LimitReport("a", 3, 2.5), "b": LimitReport("b", 0, 0.0)},
                        torque="torque: off")
    assert "125.00 Hz" in text and "a 3 (largest 2.5°)" in text and "a 0.50/0.50" in text
    assert "max 0.900 ms" in text and text.endswith("torque: off")


def test_lateness_summary_is_exact_to_a_bin_and_its_memory_is_flat():
    from biped.play.status import PlayStats

    rng = np.random.default_rng(3)
    late = np.concatenate([rng.exponential(20e-6, 20_000), [0.0125, 0.25]])  # two stalls
    stats = PlayStats(joints=("a",), rate_hz=125.0)
    size = stats.lateness_bins.nbytes
    for x in late:
        stats.add_lateness(float(x))
    p50, p99, mx = stats.lateness_ms()
    assert mx == pytest.approx(250.0)  # the exact maximum, beyond the last bin
    assert stats.worst_lateness_ms() == mx and stats.last_lateness == late[-1]
    for got, q in ((p50, 50), (p99, 99)):
        want = np.percentile(late, q) * 1e3
        assert want - 1e-9 <= got <= want + 0.001 + 1e-9  # upper edge of a 1 us bin
    assert stats.lateness_bins.nbytes == size and stats.lateness_bins.sum() == len(late)


def test_a_play_request_is_checked_once_into_its_four_parts(tmp_path):
    from biped import defaults
    from biped.play.session import PlayRequest, check_request

    asked = check_request(PlayRequest(schedule="normal=2,tired=1", dry_run=True, fast=True,
                                      rate_hz=50, telemetry=tmp_path / "t.csv"))
    walk, robot = asked.walk, asked.robot
    assert [e.spec for e in walk.schedule.entries] == ["normal", "tired"]
    assert walk.cycles == 3 and walk.asked_cycles is None and walk.rate_hz == 50
    assert walk.robot and walk.gait is defaults.Gait.ROBOT
    assert robot.dry_run and robot.fast and not robot.sim and robot.config is None
    assert asked.sim is None and asked.outputs.telemetry == tmp_path / "t.csv"
    # the paper's walk with a steered schedule: refused in one line naming the option
    with pytest.raises(UsageError, match="steers the robot gait") as e:
        check_request(PlayRequest(schedule="normal=2@90", gait="paper", dry_run=True))
    assert e.value.key == "--schedule"
