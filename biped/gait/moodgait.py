"""The mood on a robot: gait parameters for a body from the mood's own paper walk.

    params = gait_params("tired", body, config)          # a GaitParams
    f = robot_factors(body, config)                        # the shared factors

A mood's paper walk gives its cycle, stride, clearance, lean, list, turn and arm and head
curves (:func:`mood_figures`); the body scales them by Froude similarity and by ONE set of
factors for every mood (spatial, tempo, lift, arms), so the moods keep their ratios to
each other.  The factors are derived (:func:`robot_factors`: secant steps on plans of the
shipped moods against the joint limits and the servos' drive), cached, and shipped for the
packaged robots.  The rules and what set them on the OP3: docs/gait.md#the-mood-on-a-robot."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped.gait import cache
from biped.gait.body import Body, Side
from biped.gait.curves import JointCurves
from biped.gait.errors import GaitPlanError
from biped.gait.limits import config_limits, limit_arrays
from biped.gait.params import GaitParams
from biped.gait.parts import window_part
from biped.gait.planner import plan_gait
from biped.gait.servo import ServoModel
from biped.gait.support import support_margins
from biped.gait.table import STEP_S, tabulate
from biped.gait.transitions import plan_stop

__all__ = ["gait_params", "robot_factors", "derive_factors", "factors_key", "shipped_factors", "mood_figures", "RobotFactors", "MoodFigures",
           "leg_length_m", "STRIDE_LEGS", "DUTY_SHARE", "LIMIT_MARGIN_DEG"]

STRIDE_LEGS = 0.8  # ROBOTIS's engine on the model: 0.05 m steps walk, 0.06 fall (a cycle)
DUTY_SHARE = 0.10  # the share of a cycle a servo's drive may saturate (see the module)
ARM_SPEED_SHARE = 0.6  # of the servo's no-load speed, for the arm and head swings
LIMIT_MARGIN_DEG = 1.0
CROUCH_LEGS = 0.12  # 30 mm on the OP3: a deeper crouch loads the stance knee more
SUPPORT_SHARE = 0.5  # the robot's double support: this share of the mood's
LIFT_FLOOR = 0.6  # the swing clearance's least share of Froude's (softer servos scuff below it)
MARGIN_SOLE = 0.08
INSET_SOLE = 0.30
SWING_RAMP = 0.0  # minimum jerk: 0.2 walked brisk at 165 steps/min on servos 30 % softer, but
# fell it from 146 steps/min on the nominal ones (docs/gait.md)
SWING_PITCH_DEG = 0.0  # level: a toe-down sole turns about its toe and lifts the ankle higher
_SAMPLES = 256  # phases a paper walk's arm and head curves are fitted on
_MAX_STEPS = 12


@dataclass(frozen=True)
class MoodFigures:
    """A mood's walk, body-independent except the arm and head curves (see the module).
    ``notes``: the curves moved into the joint limits."""

    name: str
    period_s: float
    stride_m: float
    clearance_m: float
    lean_deg: float
    list_deg: float
    turn_deg: float
    double_support: float
    upper: JointCurves
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class RobotFactors:
    """The body's scale (``leg_ratio`` = lambda) and the shared factors, with what set
    each (``spatial_by``, ``tempo_by``: the mood and joint, or the stride cap); ``lift``
    scales Froude's clearance (the stride's ``spatial``: a shorter step lifts less);
    ``arms`` the arm and head swings about their means (as far as the servos' speed lets
    them at the tempo, at least ``spatial``)."""

    leg_ratio: float
    spatial: float
    tempo: float
    spatial_by: str
    tempo_by: str
    lift: float = 1.0
    arms: float = 1.0

    def __str__(self) -> str:
        return (f"leg ratio {self.leg_ratio:.3f}; spatial factor {self.spatial:.3f} "
                f"({self.spatial_by}); lift factor {self.lift:.3f}; arm swing factor "
                f"{self.arms:.3f}; tempo factor {self.tempo:.3f} ({self.tempo_by})")


def leg_length_m(body: Body) -> float:
    """The hip pitch axes' height above the soles with the legs straight (m)."""
    zero = body.forward(np.zeros((1, body.n_joints)))
    axes, anchors = body.joint_axes(zero)
    out = []
    for s in (Side.LEFT, Side.RIGHT):
        leg = body.legs[s]
        hip = leg.joints[leg.pitch[0]]
        sole = body.sole_pose(zero, leg.sole)[0][0]
        out.append(float(anchors[0, hip, 2] - sole[2]))
    return float(np.mean(out))


# ------------------------------------------------------------------ the mood's walk


def _servo_map(config):
    from biped.servo.mapping import ServoMap

    return ServoMap(config)


def _swing_clearance(walk) -> float:
    n = 1024
    ph = (np.arange(n) + 0.5) / n
    fr = walk.sample(ph * walk.period_s)
    low = np.stack([fr.foot_points[:, 0:2, 2].min(axis=1),  # left: heel, toe
                    fr.foot_points[:, 2:4, 2].min(axis=1)], axis=1)
    left_air = ph < 0.5  # the right foot supports the first half
    return float(0.5 * (low[left_air, 0].max() + low[~left_air, 1].max()))


def mood_figures(mood, body: Body, config) -> MoodFigures:
    """What ``mood`` (a name, ``name:weight``, a path or a Mood) walks like, for
    ``body`` and ``config`` (see the module)."""
    from biped.synthesis import skeleton
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    m = load_mood(mood)
    human = build_walk(m, "human")
    a = human.angles_at(np.arange(_SAMPLES) / _SAMPLES)
    ix = skeleton.DOF_INDEX
    lean = float(np.mean(a[:, ix["abdomen.x"]] + a[:, ix["chest.x"]]))
    list_deg = float(np.ptp(a[:, ix["pelvis.y"]]) / 2)
    turn_deg = float(np.ptp(a[:, ix["pelvis.z"]]) / 2)
    robot = build_walk(m, config.proportions, interp="smooth")
    r = robot.angles_at(np.arange(_SAMPLES) / _SAMPLES).copy()
    r[:, ix["head.x"]] += r[:, ix["neck.x"]]  # the head relative to the trunk
    r[:, ix["head.z"]] += r[:, ix["neck.z"]]
    smap = _servo_map(config)
    servo_deg = smap.joint_degrees(r)
    joints = [j for arm in body.arms.values() for j in arm.joints]
    if body.head is not None:
        joints += list(body.head.joints)
    names = [body.joint_names[j] for j in joints if body.joint_names[j] in smap.joints]
    cols = [smap.joints.index(n) for n in names]
    curves = JointCurves.fit(tuple(names), servo_deg[:, cols])
    curves, notes = _within_limits(curves, config_limits(body, config)[0])
    return MoodFigures(name=m.name, period_s=human.period_s, stride_m=human.stride_m,
                       clearance_m=_swing_clearance(human), lean_deg=lean, list_deg=list_deg,
                       turn_deg=turn_deg, double_support=m.double_support_share,
                       upper=curves, notes=tuple(notes))


def _within_limits(curves: JointCurves, limits: dict[str, tuple[float, float]]
                   ) -> tuple[JointCurves, list[str]]:
    """``curves`` moved LIMIT_MARGIN_DEG inside ``limits`` (the robot's own, as the track
    checks them: :func:`biped.gait.limits.config_limits`), with a note per curve moved."""
    lo_c, hi_c = curves.extremes_deg()
    shift = np.zeros(len(curves.joints))
    scale = np.ones(len(curves.joints))
    notes = []
    for k, name in enumerate(curves.joints):
        lo, hi = limits[name]
        lo, hi = lo + LIMIT_MARGIN_DEG, hi - LIMIT_MARGIN_DEG
        a, b = lo_c[k], hi_c[k]
        if b - a > hi - lo:
            scale[k] = (hi - lo) / (b - a)
            mean = curves.coef[k][0]
            a, b = mean + (a - mean) * scale[k], mean + (b - mean) * scale[k]
            notes.append(f"{name}: swing scaled by {scale[k]:.2f} to fit {lo:g}..{hi:g} deg")
        if b > hi:
            shift[k] = hi - b - 0.05  # a little more: the room checks use the same margin
        elif a < lo:
            shift[k] = lo - a + 0.05
        if shift[k]:
            notes.append(f"{name}: moved {shift[k]:+.1f} deg into {lo:g}..{hi:g} deg")
    return curves.moved(shift, scale), notes


def _sole_size(body: Body) -> tuple[float, float]:
    """(length, width) of the smaller sole's hull."""
    sizes = [np.ptp(body.legs[s].sole.polygon, axis=0) for s in (Side.LEFT, Side.RIGHT)]
    return float(min(s[0] for s in sizes)), float(min(s[1] for s in sizes))


def params_from(fig: MoodFigures, body: Body, factors: RobotFactors) -> GaitParams:
    """The gait parameters of a mood's figures on ``body`` with ``factors``."""
    lam = factors.leg_ratio
    L = leg_length_m(body)
    length, width = _sole_size(body)
    return GaitParams(period_s=fig.period_s * math.sqrt(lam) / factors.tempo,
                      stride_m=fig.stride_m * lam * factors.spatial,
                      step_height_m=fig.clearance_m * lam * factors.lift,
                      double_support=fig.double_support * SUPPORT_SHARE,
                      crouch_m=CROUCH_LEGS * L,
                      torso_pitch_deg=fig.lean_deg,
                      torso_roll_deg=fig.list_deg * factors.spatial,
                      torso_yaw_deg=fig.turn_deg * factors.spatial,
                      zmp_margin_m=MARGIN_SOLE * length, zmp_inset_m=INSET_SOLE * width,
                      swing_pitch_deg=SWING_PITCH_DEG, swing_ramp=SWING_RAMP,
                      upper=fig.upper.moved(np.zeros(len(fig.upper.joints)),
                                            np.full(len(fig.upper.joints), factors.arms)))


# ------------------------------------------------------------------ the factors


def _config_key(config) -> tuple:
    """What of a config the factors depend on (not where the file is)."""
    import dataclasses

    p = config.proportions
    props = tuple((f.name, getattr(p, f.name)) for f in dataclasses.fields(p) if f.compare)
    return (props, tuple((s.joint, s.dof, s.sign, s.offset_deg, s.min_deg, s.max_deg,
                          s.speed_limit_dps) for s in config.servos))


def _shipped_key() -> tuple:
    from biped.synthesis.mood import MOOD_DIR, mood_names

    return tuple((n, (MOOD_DIR / f"{n}.yaml").read_bytes()) for n in mood_names())


def _body_bytes(body: Body) -> bytes:
    p = Path(body.file)
    return p.read_bytes() if p.is_file() else body.file.encode()


@dataclass(frozen=True)
class _Trial:
    """Every shipped mood planned at one (spatial, tempo): the least room to a joint
    limit (deg) and the longest a servo's drive saturates, over its allowed share
    (``DUTY_SHARE``), each with who."""

    slack_deg: float
    slack_by: str
    duty_ratio: float
    duty_by: str


def _trial(figs: list[MoodFigures], body: Body, config, factors: RobotFactors,
           servo: ServoModel) -> _Trial:
    lim, _ = config_limits(body, config)
    lo, hi = limit_arrays(lim, body.joint_names)
    slack, slack_by, ratio, ratio_by = math.inf, "", 0.0, ""
    for fig in figs:
        p = params_from(fig, body, factors)
        try:
            g = plan_gait(body, p, strict=False)
            T, d = p.period_s, p.double_support / 2
            ev = [0.0, d * T, 0.5 * T, (0.5 + d) * T, T]
            tab = tabulate(g.rig, g.source, 0.0, T, events=ev, fd_events=ev, servo=servo)
            tm = np.arange(0.0, T, 4e-3)
            z, con = tab.sample(tm, ("zmp", "foot_pos"))
            polys = tuple(body.legs[s].sole.polygon for s in (Side.LEFT, Side.RIGHT))
            if support_margins(polys, z["foot_pos"], con, z["zmp"])[1].min() < p.zmp_margin_m:
                raise GaitPlanError("the multi-body ZMP leaves the margin", key="zmp_margin_m")
            # the stop's half step starts as far behind as a cycle's swing and goes half as
            # far: its swing foot stays behind the hip longer as it rises (more ankle
            # dorsiflexion than any cycle's); the left foot's stop is its mirror
            w = plan_stop(g, Side.RIGHT)
            stop = window_part(w, servo, STEP_S, t1=w.lipm_end).table
        except (GaitPlanError, np.linalg.LinAlgError) as err:
            return _Trial(-math.inf, f"{fig.name}: {err}", math.inf, f"{fig.name}: {err}")
        tt = np.arange(0.0, T, 1e-3)
        vals, _ = tab.sample(tt, ("command_deg", "angles_deg"))
        ends, _ = stop.sample(np.arange(stop.start_s, stop.end_s, 1e-3),
                              ("command_deg", "angles_deg"))
        # the arm and head curves were placed LIMIT_MARGIN_DEG inside: for them the room
        # to the limit itself counts (a shifted head is not the stride's doing)
        margin = np.full(body.n_joints, LIMIT_MARGIN_DEG)
        margin[[body.joint_index[n] for n in fig.upper.joints]] = 0.0
        for arr in (vals["command_deg"], vals["angles_deg"], ends["command_deg"],
                    ends["angles_deg"]):
            room = np.minimum(hi - arr.max(axis=0), arr.min(axis=0) - lo) - margin
            j = int(np.argmin(room))
            if room[j] < slack:
                slack, slack_by = float(room[j]), f"{fig.name}: {body.joint_names[j]}"
        # the drive each servo needs for the plan, over the cycle and the stop together
        u = np.abs(np.concatenate([servo.duty(vals["command_deg"], vals["angles_deg"]),
                                   servo.duty(ends["command_deg"], ends["angles_deg"])]))
        share = (u > 1.0).mean(axis=0) / DUTY_SHARE
        j = int(np.argmax(share))
        if share[j] > ratio:
            ratio = float(share[j])
            ratio_by = (f"{fig.name}: {body.joint_names[j]}'s drive saturated "
                        f"{100 * share[j] * DUTY_SHARE:.0f} % of the time")
    return _Trial(slack, slack_by, ratio, ratio_by)


def _derive(body: Body, config, figs: list[MoodFigures]) -> RobotFactors:
    """Secant steps on the two factors at once: the tempo scales the joint speeds about
    in proportion, the spatial factor the joint excursions about linearly."""
    from biped.synthesis.proportions import load_proportions

    L = leg_length_m(body)
    lam = L / load_proportions("human").leg_length
    servo = ServoModel.from_body(body)
    longest = max(figs, key=lambda f: f.stride_m)
    cap = min(1.0, STRIDE_LEGS * L / (longest.stride_m * lam))
    spatial, tempo = cap, 0.5
    spatial_by = f"the stride cap: {longest.name} {STRIDE_LEGS:g} leg lengths"
    feasible, bad = 0.0, math.inf  # the largest spatial factor seen to keep the limits,
    history: list[tuple[float, float]] = []  # the smallest seen not to; (factor, room)
    duties: list[tuple[float, float]] = []  # (tempo, duty ratio)
    tempo_ok, tempo_bad = 0.0, math.inf  # the fastest seen within the duty, the slowest not
    bracket_tempo, bracket_spatial = tempo, spatial
    for _ in range(_MAX_STEPS):
        arms = _arm_factor(figs, body, lam, tempo, spatial, servo)
        f = RobotFactors(lam, spatial, tempo, "", "", max(spatial, LIFT_FLOOR), arms)
        tr = _trial(figs, body, config, f, servo)
        # the room depends on the tempo too (a slower walk sways further over the stance
        # foot): what was seen at a tempo more than 5 % away no longer brackets the factor
        if abs(tempo / bracket_tempo - 1.0) > 0.05:
            feasible, bad, history, bracket_tempo = 0.0, math.inf, [], tempo
        if tr.slack_deg >= -1e-6:
            feasible = max(feasible, spatial)
        else:
            bad = min(bad, spatial)
        if tr.slack_deg < 0.0 or spatial < cap:
            spatial_by = (f"the joint limits: {tr.slack_by}" if math.isfinite(tr.slack_deg)
                          else f"the plan: {tr.slack_by}")
        # done when no larger factor is left to try: at the cap, within 2 % of one seen
        # to break a limit, or less than 0.3 deg from the nearest limit
        spatial_done = tr.slack_deg >= -1e-6 and (spatial >= cap or bad - spatial < 0.02 * spatial
                                                  or tr.slack_deg < 0.3)
        # the duty depends on the stride too: what was seen at a spatial factor more than
        # 2 % away no longer brackets the tempo
        if abs(spatial / bracket_spatial - 1.0) > 0.02:
            tempo_ok, tempo_bad, duties, bracket_spatial = 0.0, math.inf, [], spatial
        if tr.duty_ratio <= 1.0:
            tempo_ok = max(tempo_ok, tempo)
        else:
            tempo_bad = min(tempo_bad, tempo)
        tempo_done = tr.duty_ratio <= 1.0 and (tr.duty_ratio > 0.9 or tempo >= 1.0
                                               or tempo_bad - tempo < 0.01 * tempo)
        if spatial_done and tempo_done:
            by = f"the servos' drive: {tr.duty_by}" if tempo < 1.0 else "Froude's cadence"
            return RobotFactors(lam, spatial, tempo, spatial_by, by, max(spatial, LIFT_FLOOR),
                                arms)
        # the saturated share grows steeply with the cadence (the back-EMF with the speeds,
        # the inertia with their square): a power law through the last two trials
        if math.isfinite(tr.duty_ratio) and tr.duty_ratio > 0:
            duties.append((tempo, tr.duty_ratio))
            power = 3.0
            if len(duties) >= 2 and abs(math.log(duties[-1][0] / duties[-2][0])) > 1e-3:
                (t0, r0), (t1, r1) = duties[-2], duties[-1]
                if r0 > 0 and r1 > 0 and r1 != r0:
                    power = min(8.0, max(1.0, math.log(r1 / r0) / math.log(t1 / t0)))
            nxt = tempo * (0.95 / tr.duty_ratio) ** (1.0 / power)
        elif math.isfinite(tr.duty_ratio):
            nxt = tempo * 1.25  # nothing saturates yet
        else:
            nxt = tempo * 0.8
        if not tempo_ok < nxt < tempo_bad:  # keep within what is known
            nxt = (tempo_ok + tempo_bad) / 2 if math.isfinite(tempo_bad) else nxt
        tempo = min(1.0, nxt)
        if spatial_done:
            continue
        if not math.isfinite(tr.slack_deg):
            nxt = (feasible + spatial) / 2 if feasible > 0 else spatial * 0.8
        else:
            history.append((spatial, tr.slack_deg))
            if len(history) >= 2 and abs(history[-1][0] - history[-2][0]) > 1e-6 \
                    and history[-1][1] != history[-2][1]:
                (s0, r0), (s1, r1) = history[-2], history[-1]
                nxt = s1 + (0.15 - r1) * (s1 - s0) / (r1 - r0)  # aim a little inside
            else:
                nxt = spatial * (0.9 if tr.slack_deg < 0 else 1.1)
        nxt = min(max(nxt, 0.7 * spatial), 1.3 * spatial, cap)
        if nxt <= feasible or nxt >= bad:  # keep within what is known
            nxt = (feasible + min(bad, cap)) / 2 if feasible > 0 else min(nxt, 0.9 * bad)
        spatial = nxt
    raise GaitPlanError(f"no spatial and tempo factors make every shipped mood walk on "
                        f"{body.file} within its limits and its servos' drive "
                        f"({spatial_by})", key="factors")


def _arm_factor(figs: list[MoodFigures], body: Body, lam: float, tempo: float,
                spatial: float, servo: ServoModel) -> float:
    """How far the arm and head curves swing about their means at ``tempo``: as far as
    the mood's own (1) where the fastest of them turns at most ``ARM_SPEED_SHARE`` of its
    servo's no-load speed (the drive over the back-EMF), at least ``spatial``."""
    drive = np.broadcast_to(np.asarray(servo.drive_nm, dtype=float), (body.n_joints,))
    emf = np.broadcast_to(np.asarray(servo.damping_nms_per_rad, dtype=float), (body.n_joints,))
    with np.errstate(divide="ignore"):
        no_load = np.degrees(np.where(emf > 0, drive / emf, np.inf))
    phase = np.arange(_SAMPLES) / _SAMPLES
    best = 1.0
    for fig in figs:
        if not fig.upper.joints:
            continue
        period = fig.period_s * math.sqrt(lam) / tempo
        peak = np.abs(fig.upper.at(phase, 1)).max(axis=0) / period
        top = ARM_SPEED_SHARE * no_load[[body.joint_index[n] for n in fig.upper.joints]]
        with np.errstate(divide="ignore"):
            best = min(best, float(np.min(np.where(peak > 0, top / peak, np.inf))))
    return max(min(best, 1.0), spatial)


def factors_key(body: Body, config) -> str:
    """The factors' cache key: the robot file's bytes, the config's proportions and limits,
    the shipped moods' bytes (and the code's source: :func:`biped.gait.cache.digest`)."""
    return cache.digest(_body_bytes(body), _config_key(config), _shipped_key(), "factors")


#: the factors of the packaged robots, derived ahead (``tools/ship_factors.py``), by key
SHIPPED_FACTORS = Path(__file__).resolve().parents[1] / "robots" / "factors.json"


def shipped_factors() -> dict[str, dict]:
    """{key: the fields of a RobotFactors} shipped with biped ({} if unreadable: derived)."""
    import json

    try:
        data = json.loads(SHIPPED_FACTORS.read_text())
        return {k: v["factors"] for k, v in data["factors"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def derive_factors(body: Body, config) -> RobotFactors:
    """The factors derived afresh (no cache read; tens of seconds)."""
    from biped.synthesis.mood import mood_names

    return _derive(body, config, [figures(n, body, config) for n in mood_names()])


def robot_factors(body: Body, config, *, on_derive=None) -> RobotFactors:
    """The body's spatial, lift and tempo factors (see the module); cached, and shipped for
    the packaged robots (:data:`SHIPPED_FACTORS`, read when its key matches).
    ``on_derive`` (no arguments) is called before they are derived, when no cache has them
    (tens of seconds: a caller can say so)."""
    key = factors_key(body, config)
    hit = cache.memo(key)
    if hit is not None:
        return hit
    shipped = shipped_factors().get(key)
    if shipped is not None:
        try:
            f = RobotFactors(**shipped)
        except TypeError:  # a file from another version of the fields: derive
            f = None
        if f is not None:
            cache.remember(key, f)
            return f
    disk = cache.load(key, "factors")
    if disk is not None:
        f = RobotFactors(**disk[1])
        cache.remember(key, f)
        return f
    if on_derive is not None:
        on_derive()
    f = derive_factors(body, config)
    cache.store(key, "factors", {}, f.__dict__, value=f)
    return f


def figures(mood, body: Body, config) -> MoodFigures:
    """:func:`mood_figures`, cached in this process."""
    from biped.synthesis.mood import Mood

    if isinstance(mood, Mood):
        return mood_figures(mood, body, config)
    key = cache.digest(_body_bytes(body), _config_key(config), _mood_key(mood), "figures")
    hit = cache.memo(key)
    if hit is None:
        hit = mood_figures(mood, body, config)
        cache.remember(key, hit)
    return hit


def _mood_key(spec: str) -> tuple:
    """A mood spec with the bytes of the files it reads (a shipped mood or a path)."""
    from biped.synthesis.mood import MOOD_DIR

    files = sorted(MOOD_DIR.glob("*.yaml"))
    path = Path(spec.rsplit(":", 1)[0]).expanduser()
    extra = [path.read_bytes()] if path.is_file() else []
    return (spec, tuple(f.read_bytes() for f in files), tuple(extra))


def gait_params(mood, body: Body, config, factors: RobotFactors | None = None) -> GaitParams:
    """The gait parameters of ``mood`` on ``body`` (see the module); ``factors``: default
    :func:`robot_factors` of the body and config."""
    f = factors if factors is not None else robot_factors(body, config)
    return params_from(figures(mood, body, config), body, f)
