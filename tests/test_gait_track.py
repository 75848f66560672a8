"""biped.gait.track: the playable walk, tabulated and interpolated.

Checked on the OP3 with every shipped mood at the derived factors: the same frames at
any rate; within 0.05 deg of the engine's own sample; schedule changes without a jump in
command or speed; a stop (a new plan; the track it is asked of stays as it is) leaves
the frames before its notice unchanged and ends standing; the multi-body ZMP inside the support polygon with the margin in every frame,
start, changes and stop included; commands within the joint and speed limits.
"""

import numpy as np
import pytest

from biped.gait.body import Side
from biped.gait.errors import GaitPlanError
from biped.gait.moodgait import DUTY_SHARE, gait_params
from biped.gait.params import GaitParams
from biped.gait.planner import plan_gait
from biped.gait.servo import ServoModel
from biped.gait.track import STOP_NOTICE_S, GaitTrack, TrackEntry
from biped.gait.transitions import plan_change, plan_start, plan_stop
from biped.synthesis.mood import mood_names



@pytest.fixture(scope="module")
def tracks(op3):
    body, config = op3
    return {m: GaitTrack(body, [(m, 3)], config=config) for m in mood_names()}


@pytest.fixture(scope="module")
def schedule(op3, tracks):
    body, config = op3
    return GaitTrack(body, [("normal", 2), ("tired", 2), ("brisk", 2)], config=config)


def open_track(op3, mood="normal"):
    body, config = op3
    return GaitTrack(body, [(mood, None)], config=config)  # the tables come from the cache


def test_any_rate_samples_the_same_frames(tracks):
    tr = tracks["normal"]
    a = tr.sample(np.arange(0, 500) / 100.0)
    b = tr.sample(np.arange(0, 625) / 125.0)
    # 100 Hz and 125 Hz share every 40 ms: the same numbers there
    assert np.array_equal(a.command_deg[::4], b.command_deg[::5][:len(a.command_deg[::4])])
    assert np.array_equal(a.angles_deg[::4], b.angles_deg[::5][:len(a.angles_deg[::4])])
    # one at a time, in any order, is the same too
    t = np.array([3.21, 0.5, 4.0])
    whole = tr.sample(t)
    for i, ti in enumerate(t):
        assert np.array_equal(tr.sample(ti).command_deg[0], whole.command_deg[i])


def test_the_tables_read_back_within_0_05_deg_of_the_engine(op3):
    body, config = op3
    servo = ServoModel.from_body(body)
    p = gait_params("brisk", body, config)  # the fastest walk
    g = plan_gait(body, p)
    tr = GaitTrack(body, [TrackEntry(p, 3, "brisk")], config=config)
    rng = np.random.default_rng(3)
    cycle = next(s for s in tr.timeline if s.kind == "cycle")
    t = cycle.t0 + rng.uniform(0.0, p.period_s, 300)
    fr = tr.sample(t)
    eng = g.sample(t - cycle.t0, servo=servo)
    assert np.abs(fr.angles_deg - eng.angles_deg).max() < 0.05
    assert np.abs(fr.command_deg - eng.command_deg).max() < 0.05
    # the windows too: the start, a stop from the left foot, a change
    for win in (plan_start(g), plan_stop(g, Side.LEFT)):
        part = next(pt for name, pt in tr.parts()
                    if name.startswith(win.kind) and ("left" in name or win.kind == "start"))
        tt = rng.uniform(part.table.start_s, part.table.end_s, 200)
        vals, _ = part.table.sample(tt)
        ref = win.sample(tt, servo=servo)
        assert np.abs(vals["angles_deg"] - ref.angles_deg).max() < 0.05
        assert np.abs(vals["command_deg"] - ref.command_deg).max() < 0.05
    # and a change of mood
    q = gait_params("tired", body, config)
    both = GaitTrack(body, [TrackEntry(p, 2, "brisk"), TrackEntry(q, 2, "tired")],
                     config=config)
    win = plan_change(g, plan_gait(body, q))
    part = next(pt for name, pt in both.parts() if name.startswith("change"))
    tt = rng.uniform(0.0, win.duration, 200)
    vals, _ = part.table.sample(tt)
    ref = win.sample(tt, servo=servo)
    assert np.abs(vals["angles_deg"] - ref.angles_deg).max() < 0.05
    assert np.abs(vals["command_deg"] - ref.command_deg).max() < 0.05


def test_cycles_entries_and_labels(schedule):
    tr = schedule
    assert tr.duration_s is not None
    t = np.arange(0.0, tr.duration_s + 1.0, 0.01)
    fr = tr.sample(t)
    assert fr.cycles[0] == 0.0 and fr.cycles[-1] == pytest.approx(6.0)
    assert (np.diff(fr.cycles) >= -1e-12).all()
    assert list(np.unique(fr.entry)) == [0, 1, 2]
    # inside a change the weight runs 0 -> 1 and the label says so
    i = int(np.argmax((fr.entry == 1) & (fr.weight > 0.35) & (fr.weight < 0.45)))
    assert tr.label(fr.entry[i], fr.weight[i]) == f"normal->tired {fr.weight[i]:.0%}"
    assert tr.label(2, 1.0) == "brisk"
    # the paper's walk says a change in the same words
    from biped.play.schedule import ScheduledWalk
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    labels = [e.label for e in tr.entries]
    paper = ScheduledWalk([build_walk(load_mood(m), "op3") for m in labels], [2, 2, 2],
                          labels=labels)
    for k, w in ((0, 1.0), (fr.entry[i], fr.weight[i]), (2, 0.5), (2, 1.0)):
        assert paper.mood_label(k, w) == tr.label(k, w)
    # each entry starts at a right strike, its first cycle is the change
    starts = [float(t[np.argmax(fr.entry == k)]) for k in (1, 2)]
    assert fr.cycles[np.searchsorted(t, starts[0])] == pytest.approx(2.0, abs=0.02)
    assert fr.cycles[np.searchsorted(t, starts[1])] == pytest.approx(4.0, abs=0.02)
    assert tr.planned_advance_m() > 0


def test_schedule_changes_have_no_jump_in_command_or_speed(schedule):
    tr = schedule
    t = np.arange(0.0, tr.duration_s, 1e-3)
    fr = tr.sample(t)
    # the servos' drives keep up but for the walk's allowed share
    assert tr.checks.saturated()[1] <= DUTY_SHARE
    for arr in (fr.command_deg, fr.angles_deg):
        v = np.diff(arr, axis=0) / 1e-3  # deg/s
        a = np.diff(v, axis=0) / 1e-3  # deg/s^2
        # around each part's joint (start -> cycle -> change -> cycle -> ... -> stop)
        # neither the angle nor the speed jumps: no larger step there than anywhere else
        joints = np.array([s.t0 for s in tr.timeline[1:]])
        for d, tt in ((v, t[:-1]), (a, t[1:-1])):
            near = (np.abs(tt[:, None] - joints[None, :]) < 0.003).any(axis=1)
            assert np.abs(d[near]).max() <= np.abs(d[~near]).max() * 1.05


@pytest.mark.parametrize("when", [3.05, 3.4, 3.9])  # either half of the cycle
def test_a_stop_changes_nothing_before_its_notice_and_ends_standing(op3, when):
    walking = open_track(op3)
    assert walking.duration_s is None
    before = walking.sample(np.arange(0.0, when + 2.0, 1 / 125))
    tr = walking.with_stop(when)
    end = tr.duration_s
    assert end is not None and end > when + STOP_NOTICE_S
    assert tr.with_stop(when + 1.0) is tr  # asked again: the same stop
    # a stop is a new plan: the walk it was asked of goes on as it was
    assert walking.duration_s is None
    assert np.array_equal(walking.sample(before.time_s).command_deg, before.command_deg)
    after = tr.sample(before.time_s)
    keep = before.time_s < when + STOP_NOTICE_S
    assert np.array_equal(before.command_deg[keep], after.command_deg[keep])
    assert np.array_equal(before.angles_deg[keep], after.angles_deg[keep])
    # it changes something later, and ends standing still, both feet down side by side
    assert not np.array_equal(before.command_deg, after.command_deg)
    tail = tr.sample(end - 0.3 + np.arange(0, 0.6, 0.01))
    assert np.abs(np.diff(tail.command_deg, axis=0)).max() < 1e-9
    assert tail.contact.all()
    feet = tail.foot_pos[-1]
    assert feet[0, 0] == pytest.approx(feet[1, 0], abs=1e-9)
    assert np.abs(tail.com[-1, :2] - feet[:, :2].mean(axis=0)).max() < 1e-6
    assert np.abs(tr.end_pose_deg - tail.angles_deg[-1]).max() < 1e-9
    # whole steps only: the stop's cycle count ends on a half-cycle
    assert (2 * tail.cycles[-1]) == pytest.approx(round(2 * tail.cycles[-1]))


def test_a_stop_begins_at_the_strike_that_ends_the_step_in_progress(op3):
    """Either foot: over a cycle the stop begins at the right foot's strike or the left's,
    the earliest that keeps the notice, and never later than half a cycle after it."""
    sides = set()
    first = open_track(op3)
    cycle = next(seg for seg in first.timeline if seg.kind == "cycle")
    T = first.entries[0].params.period_s
    # from the first notice a strike of the periodic stretch can serve, over a cycle
    earliest = cycle.t0 + first._walks[cycle.walk].stops[Side.RIGHT].diverge_s - STOP_NOTICE_S
    for when in np.linspace(earliest, earliest + T, 9):
        tr = first.with_stop(when)  # one walk, stopped at each time in turn
        end = tr.duration_s
        stop = tr.timeline[-1]
        strike = stop.t0 - stop.local0
        sides.add(next(s for s, p in tr._walks[stop.walk].stops.items() if p is stop.part))
        T = tr.entries[0].params.period_s
        assert strike + stop.local0 >= when + STOP_NOTICE_S - 1e-9
        assert strike + stop.local0 - T / 2 < when + STOP_NOTICE_S
        assert end == pytest.approx(strike + stop.part.duration)
    assert sides == {Side.LEFT, Side.RIGHT}


def test_a_scheduled_walk_can_stop_early_but_not_later(schedule):
    tr = schedule  # shared with other tests: a stop leaves it as it is
    planned = tr.duration_s
    stopped = tr.with_stop(3.0)
    early = stopped.duration_s
    assert early < planned and tr.duration_s == planned
    fr = stopped.sample(np.arange(0, early + 0.5, 0.01))
    assert fr.entry.max() <= 1  # stopped in the normal or the first tired cycle
    assert tr.with_stop(planned - 0.5).duration_s == planned


def test_a_count_walks_the_nearest_whole_cycles_a_half_up_as_play_counts(op3, tracks):
    from biped.gait.track import round_cycles
    from biped.play.robot_walk import whole_cycles

    body, config = op3
    tr = GaitTrack(body, [("normal", 2.5)], config=config)  # the tables: tracks' cache
    assert tr.entries[0].cycles == 3 and tr.duration_s == tracks["normal"].duration_s
    assert whole_cycles([("normal", 2.5)])[0] == [3]
    assert [round_cycles(n) for n in (0.5, 1.49, 1.5, 2.5, 3.5, 4.5)] == [1, 1, 2, 3, 4, 5]
    for n in np.arange(0.25, 8.0, 0.25):  # an entry before the last: at least one cycle
        assert whole_cycles([("normal", n), ("tired", None)])[0][0] == max(1, round_cycles(n))


def test_every_frame_keeps_the_zmp_margin_through_start_changes_and_stop(schedule):
    tr = schedule
    fr = tr.sample(np.arange(-0.1, tr.duration_s + 0.2, 1 / 250))
    margin = min(e.params.zmp_margin_m for e in tr.entries)
    assert fr.zmp_margin_m.min() >= margin
    assert tr.checks.min_zmp_margin_m >= margin
    assert fr.contact.any(axis=1).all()  # never both feet in the air


@pytest.mark.parametrize("mood", mood_names())
def test_every_shipped_mood_keeps_the_joint_and_speed_limits(tracks, mood):
    c = tracks[mood].checks
    assert c.within_limits, str(c)
    # the drive saturates for no more than the share the tempo was derived for
    assert c.saturated()[1] <= DUTY_SHARE, str(c)
    assert c.min_zmp_margin_m >= tracks[mood].entries[0].params.zmp_margin_m


def test_a_walk_that_cannot_be_balanced_names_the_mood_and_the_parameter(op3):
    body, config = op3
    with pytest.raises(GaitPlanError) as e:
        GaitTrack(body, [TrackEntry(GaitParams(stride_m=0.5, crouch_m=0.01), 2, "giant")])
    assert str(e.value).startswith("crouch_m: giant: ") and "\n" not in str(e.value)
    with pytest.raises(GaitPlanError, match="^stride_m: .*r_|^stride_m: .*l_"):
        GaitTrack(body, [TrackEntry(GaitParams(stride_m=0.16, period_s=2.0), 2, "long")],
                  config=config)


def test_bad_schedules_are_refused(op3):
    body, config = op3
    from biped.errors import InputError

    with pytest.raises(InputError, match="entry 1 needs a number of cycles"):
        GaitTrack(body, [("normal", None), ("tired", 2)], config=config)
    with pytest.raises(InputError, match="a mood needs the robot config"):
        GaitTrack(body, [("normal", 2)])
