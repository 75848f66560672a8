"""SimRobot: the config's servos as emulated Dynamixels whose shafts are the simulated OP3's
joints, on the same packets, bus and clock as ``--dry-run``.

    robot = SimRobot.from_config(config, clock=clock)          # standing in the rest pose
    bus = open_bus(config, open_port(config, Backend.EMULATED, chain=robot.chain, clock=clock))
    ...                                                          # play: sync writes, reads
    report = robot.report(walk_start, walk_end, planned_m=..., clamped_frames=...)

One :class:`SimRobot` holds the :class:`~biped.sim.world.SimWorld`; each servo's motion is a
:class:`PhysicsMotion` on one of its joints (the config's ``joint`` names are the OP3's joint
names).  Positions: steps <-> radians through the servo model's resolution and zero position
(XM430: 2048 = 0 rad, 4096 steps a turn); the homing offset stays the servo's business.

The shaft of a real XM430 in position mode follows a setpoint that its profile moves toward
Goal Position at Profile Velocity; here that setpoint is the joint's position actuator's
target, advanced every physics step for all joints at once.  Present Position, Velocity and
Load come from the simulation (load: the actuator's torque as a signed fraction of the
model's full torque, the actuator's force range in the robot file: 4.1 N*m).  Torque off
leaves the joint limp.  The torque limit the registers allow (:meth:`EmulatedServo.torque_limit`)
scales the actuator's force range.  A servo whose output stays at its limit for
:data:`OVERLOAD_AFTER_S` raises Overload through its own hardware-error path (Hardware Error
Status bit 5 on 2.0, error bit 5 on 1.0; torque off until reboot with the factory Shutdown).

Time: the servos power on with torque off, and the robot stands held in its start pose (as
one holds an OP3 while its servos come on) until the first servo turns torque on: that
instant on the chain's clock is the world's time 0 (:attr:`SimRobot.start`), so the time a
client spends scanning and preparing the bus, or waiting on a pseudo-terminal, does not
fold the robot.  From then on each ``state(now)`` steps the world to ``now - start`` (one
step for every servo read at the same instant): in real time with the player's RealClock,
in virtual time with a VirtualClock (``--fast``).  Between packets nothing is simulated;
the first packet after a pause catches up.

The config's IMU (the OP3's OpenCR, id 200) is on the chain too: its gyro and accelerometer
read the torso's angular velocity and specific force (gravity's reaction included: +1 g up
standing still) at the time of the read (:meth:`SimRobot.imu_state`), converted as a real
board's registers are (:mod:`biped.imu.reading`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from biped.emulator.engine.chain import EmulatedChain, imu_devices
from biped.emulator.motion import MotionState
from biped.emulator.servo import EmulatedServo
from biped.errors import ConfigError, UsageError
from biped.sim import OP3_XML, require_mujoco
from biped.sim.report import SimReport, TorsoMonitor
from biped.sim.world import SimWorld
from biped.sim.worlds import WorldOptions

mujoco = require_mujoco()

__all__ = ["SimRobot", "PhysicsMotion", "OVERLOAD_AFTER_S", "SATURATED"]

#: Seconds a servo's output must stay at its torque limit before it reports Overload.  The
#: e-Manual (X series, Shutdown(63) / Hardware Error Status(70)) says only "persistent load
#: that exceeds maximum output" and gives no time; this is biped's choice: far longer than
#: a step of a walk at its limit (tens of milliseconds), short enough that a servo held
#: against the robot's weight trips within a test.
OVERLOAD_AFTER_S = 2.0
#: The output counts as at its limit above this fraction of it.
SATURATED = 0.99
# Longest stretch of physics steps computed at once (a long pause between packets).
_CHUNK = 2048


class PhysicsMotion:
    """The shaft of one emulated servo: joint ``index`` of ``robot``'s world.

    Implements :class:`biped.emulator.motion.Motion` in the servo's units (steps, steps/s,
    fractions of full load)."""

    __slots__ = ("robot", "index", "zero", "rad_per_step", "steps_per_rad", "still_steps_s",
                 "servo")

    def __init__(self, robot: SimRobot, index: int, *, zero_position: float,
                 rad_per_step: float, still_steps_s: float = 0.0) -> None:
        self.robot = robot
        self.index = int(index)
        self.zero = float(zero_position)
        self.rad_per_step = float(rad_per_step)
        self.steps_per_rad = 1.0 / self.rad_per_step
        #: below this speed the servo reports 0 (half its Present Velocity unit: what the
        #: register would round to 0 anyway), so Moving reads 0 when it stands still
        self.still_steps_s = float(still_steps_s)
        #: the emulated servo this is the shaft of (its hardware errors are raised on it)
        self.servo: EmulatedServo | None = None

    @classmethod
    def for_model(cls, robot: SimRobot, index: int, model) -> PhysicsMotion:
        """The motion of a servo of ``model`` (a :class:`~biped.servo.models.ModelSpec`)."""
        steps_per_rev = model.resolution * 360.0 / model.range_deg
        unit_steps_s = model.velocity_unit_rpm / 60.0 * steps_per_rev
        return cls(robot, index, zero_position=model.zero_position,
                   rad_per_step=2.0 * math.pi / steps_per_rev, still_steps_s=0.5 * unit_steps_s)

    def place(self, position: float) -> None:
        self.robot.place(self.index, (float(position) - self.zero) * self.rad_per_step)

    def command(self, now: float, goal: float, speed: float, torque: bool,
                torque_limit: float = 1.0) -> None:
        r = self.rad_per_step
        self.robot.command(self.index, now, (float(goal) - self.zero) * r, float(speed) * r,
                           bool(torque), float(torque_limit))

    def state(self, now: float) -> MotionState:
        robot = self.robot
        if now > robot.now:
            robot.advance(now)
        i = self.index
        v = robot.velocity_list[i] * self.steps_per_rad
        if -self.still_steps_s < v < self.still_steps_s:
            v = 0.0
        return MotionState(self.zero + robot.position_list[i] * self.steps_per_rad, v,
                           robot.load_list[i])


class SimRobot:
    """The simulated OP3 behind a chain of emulated servos.  Build it with :meth:`from_config`.

    Arrays over the world's actuators (``world.joint_names`` order), as of the last step:
    :attr:`position` (rad), :attr:`velocity` (rad/s), :attr:`force` (N*m), and the servos'
    orders: :attr:`goal` (rad), :attr:`speed` (rad/s), :attr:`setpoint` (the actuators'
    targets, rad), :attr:`torque_on`, :attr:`torque_limit` (fractions of :attr:`full_torque`).
    """

    def __init__(self, world: SimWorld, *, monitor_hz: float = 100.0,
                 overload_after_s: float = OVERLOAD_AFTER_S, latency_s: float = 0.0) -> None:
        self.world = world
        #: from a command reaching the servo to its shaft acting on it
        self.latency_s = float(latency_s)
        self._pending: deque[tuple[float, int, float, float]] = deque()
        self.overload_after_s = float(overload_after_s)
        if not (math.isfinite(self.overload_after_s) and self.overload_after_s > 0):
            raise UsageError(f"{overload_after_s!r} must be a finite number > 0 (s)",
                             key="overload_after_s")
        m, d = world.model, world.data
        nu = m.nu
        self.joint_names = world.joint_names
        self.full_torque = m.actuator_forcerange[:, 1].copy()
        if not (m.actuator_forcelimited.all() and (self.full_torque > 0).all()):
            raise UsageError("every actuator of the robot model needs a force range (the "
                             "servo's stall torque)", key="actuator.forcerange")
        self._qadr = m.jnt_qposadr[m.actuator_trnid[:, 0]].copy()
        self._vadr = m.jnt_dofadr[m.actuator_trnid[:, 0]].copy()
        self.position = d.qpos[self._qadr].copy()
        self.velocity = d.qvel[self._vadr].copy()
        self.force = d.actuator_force.copy()
        # the same as Python floats, for the servos' reads (numpy scalars are slow there)
        self.position_list: list[float] = self.position.tolist()
        self.velocity_list: list[float] = self.velocity.tolist()
        self.load_list: list[float] = (self.force / self.full_torque).tolist()
        # Every actuator holds its initial target, torque on, until a servo says otherwise;
        # the joints no servo drives keep that for good.
        self.goal = d.ctrl.copy()
        self.setpoint = d.ctrl.copy()
        self.speed = np.full(nu, np.inf)
        self.torque_on = world.torque_enabled()
        self.torque_limit = np.ones(nu)
        self._torque_l, self._limit_l = self.torque_on.tolist(), self.torque_limit.tolist()
        self._saturation = np.empty(nu)
        # sim time at which each output's present stretch at its limit began (now when free)
        self._limited_since = np.zeros(nu)
        self._update_saturation()
        self._kdt = np.arange(1, _CHUNK + 1)[:, None] * world.timestep  # (steps, 1), s
        self._absf, self._free = np.empty(nu), np.empty(nu, dtype=bool)  # scratch of _step
        self.driven = np.zeros(nu, dtype=bool)
        self.motions: list[PhysicsMotion | None] = [None] * nu
        self.monitor = TorsoMonitor(world, monitor_hz)
        self.video = None
        #: (why, sim time) a video's recording stopped before its end, else None
        self.video_failure: tuple[str, float | None] | None = None
        #: whether the player has said so already (during the walk)
        self.video_said = False
        self.chain: EmulatedChain | None = None
        #: the chain clock's time of world time 0: the first torque on (None before it)
        self.start: float | None = None
        #: the latest chain-clock time the world was brought to
        self.now = -math.inf
        #: (sim time, joint) of every Overload raised
        self.overloads: list[tuple[float, str]] = []
        self.steps = 0
        #: the world asked for (with from_config), and the IMU's gyro noise (RMS) and bias,
        #: rad/s; the noise's generator is seeded, so a walk is repeatable
        self.options: WorldOptions | None = None
        self.gyro_noise = self.gyro_bias = 0.0
        self._rng = np.random.default_rng(18)
        #: the pushes asked for (:meth:`schedule_pushes`) and, once scheduled, the world
        #: times at which the force on the torso changes, with its change
        self.pushes: list = []
        self.push_starts: list[float] = []
        self._forces: deque[tuple[float, float, float]] = deque()
        self._force = np.zeros(2)

    # --- construction --------------------------------------------------------------------

    @classmethod
    def from_config(cls, config, *, clock: Callable[[], float],
                    floor_friction: float = 1.0, torso_mass_scale: float = 1.0,
                    world: WorldOptions | None = None,
                    wire_timing: bool = False,
                    pose: Mapping[str, float] | Sequence[float] | None = None,
                    monitor_hz: float = 100.0, overload_after_s: float = OVERLOAD_AFTER_S,
                    robot_xml: str | Path = OP3_XML, power: bool = True) -> SimRobot:
        """The robot of ``config`` (a :class:`~biped.servo.config.RobotConfig`) standing on
        the floor, with its chain of emulated servos (:attr:`chain`) on the config's protocol
        and baud rate, running on ``clock``.

        ``pose``: the servos' angles to stand in, degrees (the servo's own angle from its
        zero position): a mapping joint -> degrees (joints left out keep the rest pose) or
        one angle per servo in config order; default the config's rest pose
        (``ServoMap(config).rest_deg``).  The servos start at those positions (whole steps)
        with torque off, as after power-on, the robot held standing until the first torque
        on (see the module's docstring); the joints of the model the config has no servo
        for are held at 0 rad by their actuators for good (:attr:`undriven_joints`).
        ``monitor_hz``: the torso trace's rate; ``overload_after_s``: see
        :data:`OVERLOAD_AFTER_S`; ``power``: the servos' power at start, with an OpenCR in
        the config (see :class:`~biped.emulator.engine.chain.EmulatedChain`)."""
        from biped.servo.mapping import ServoMap

        servos = tuple(config.servos)
        file = None if config.path is None else str(config.path)
        probe_names = _joint_names(Path(robot_xml))
        for i, spec in enumerate(servos):
            if spec.joint not in probe_names:
                raise ConfigError(f"joint {spec.joint!r} is not a joint of the simulated robot; "
                                  f"valid: {', '.join(probe_names)}", file=file, line=spec.line,
                                  key=f"servos[{i}].joint")
        deg = _pose_degrees(servos, ServoMap(config).rest_deg, pose)
        steps = [int(s.model.position_of(a)) for s, a in zip(servos, deg)]
        # the world stands in the angles of those whole steps, so the registers agree with it
        q0 = {s.joint: math.radians(float(s.model.degrees_of(p))) for s, p in zip(servos, steps)}
        opts = world if world is not None else WorldOptions(friction=floor_friction,
                                                             torso_mass=torso_mass_scale)
        sim_world = SimWorld(q0, floor_friction=opts.friction, torso_mass_scale=opts.torso_mass,
                             slope_deg=opts.slope_deg, kp_scale=opts.kp_scale,
                             board_mm=opts.board_mm, robot_xml=robot_xml)
        robot = cls(sim_world, monitor_hz=monitor_hz, overload_after_s=overload_after_s,
                    latency_s=opts.latency_ms / 1000.0)
        robot.options = opts
        robot.gyro_noise = math.radians(opts.gyro_noise_dps)
        robot.gyro_bias = math.radians(opts.gyro_bias_dps)
        emulated = []
        for spec, position in zip(servos, steps):
            index = sim_world.joint_names.index(spec.joint)
            motion = PhysicsMotion.for_model(robot, index, spec.model)
            robot.motions[index] = motion
            robot.driven[index] = True
            servo = EmulatedServo(spec.id, spec.model, position=position, motion=motion)
            motion.servo = servo
            emulated.append(servo)
        robot.chain = EmulatedChain(emulated, protocol=config.bus.protocol,
                                    baudrate=config.bus.baudrate, wire_timing=wire_timing,
                                    clock=clock, devices=imu_devices(config, power=power,
                                                                     source=robot.imu_state))
        return robot

    @property
    def undriven_joints(self) -> tuple[str, ...]:
        """Joints of the model no servo drives: held at 0 rad by their actuators."""
        return tuple(n for n, on in zip(self.joint_names, self.driven) if not on)

    def describe(self) -> str:
        """One line: what is simulated."""
        held = self.undriven_joints
        rest = (f"; {len(held)} joint(s) without a servo held at 0: {', '.join(held)}"
                if held else "")
        w = self.world
        world = self.options or WorldOptions(friction=w.floor_friction,
                                             torso_mass=w.torso_mass_scale,
                                             slope_deg=w.slope_deg, kp_scale=w.kp_scale,
                                             latency_ms=1000.0 * self.latency_s)
        return (f"simulated OP3: {int(self.driven.sum())} servo(s) on its joints, physics step "
                f"{1000 * w.timestep:g} ms, floor friction {w.floor_friction:g}, world "
                f"{world}{rest}")

    # --- the servos' side -------------------------------------------------------------

    def place(self, index: int, q: float) -> None:
        """A servo's power-on at ``q`` rad: its goal and profile start there.  The joint
        itself is where the world put it (the builder stood the robot in the servos'
        positions; under its weight a joint sits a little off its target, as a real one)."""
        self.goal[index] = self.setpoint[index] = q

    def command(self, index: int, now: float, goal: float, speed: float, torque: bool,
                torque_limit: float) -> None:
        """From ``now``: joint ``index`` toward ``goal`` rad at ``speed`` rad/s, torque on or
        off, at most ``torque_limit`` of its full torque."""
        if torque and self.start is None:
            self.start = now  # the hand lets go: the world's time starts
        if now > self.now:
            self.advance(now)
        if self.latency_s > 0 and self.start is not None:
            self._pending.append((now + self.latency_s, index, goal, speed))
        else:
            self.goal[index] = goal
            self.speed[index] = speed
        if torque != self._torque_l[index]:
            if torque:  # a servo's profile starts where the shaft is
                self.setpoint[index] = self.position[index]
            else:  # no current from now on, before the next step says so
                self.force[index] = self.load_list[index] = 0.0
            self.torque_on[index] = self._torque_l[index] = torque
            self._limited_since[index] = self.world.time
            self.world.set_torque_enabled(int(index), torque)
            self._update_saturation()
        limit = min(max(torque_limit, 0.0), 1.0)
        if limit != self._limit_l[index]:
            self.torque_limit[index] = self._limit_l[index] = limit
            self._limited_since[index] = self.world.time
            self.world.set_force_limit(int(index), float(limit * self.full_torque[index]))
            self._update_saturation()

    def _update_saturation(self) -> None:
        limit = self.torque_limit * self.full_torque
        self._saturation[:] = np.where(self.torque_on & (limit > 0), SATURATED * limit, np.inf)

    def imu_state(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        """What an IMU in the torso reads at ``now`` (the chain's clock): angular velocity
        (rad/s) and specific force (m/s^2) in the torso's axes (x forward, y left, z up).
        Held in its start pose (before the first torque on) the torso is still: no rotation,
        gravity's reaction in its axes."""
        self.advance(now)
        w = self.world
        if self.start is None:
            return np.zeros(3), w.torso_rotation().T @ -w.model.opt.gravity
        gyro = w.torso_angular_velocity()
        if self.gyro_noise or self.gyro_bias:
            gyro = gyro + self.gyro_bias + self.gyro_noise * self._rng.standard_normal(3)
        return gyro, w.torso_specific_force()

    # --- pushes -----------------------------------------------------------------------

    def schedule_pushes(self, pushes, walk_start: float) -> None:
        """Each :class:`~biped.sim.worlds.Push` ``t_s`` after ``walk_start`` (the chain's
        clock: the walk's first frame), not before now."""
        self.pushes = list(pushes)
        self.push_starts = []
        events = []
        for p in self.pushes:
            t0 = max(self.sim_time(walk_start) + p.t_s, self.world.time)
            self.push_starts.append(t0)
            events += [(t0, p.fx, p.fy), (t0 + p.duration_s, -p.fx, -p.fy)]
        self._forces = deque(sorted(events))

    # --- time -------------------------------------------------------------------------

    def advance(self, now: float) -> int:
        """Step the world to ``now`` on the chain's clock; returns the physics steps taken
        (0 when it is there already, as for every servo read at the same instant)."""
        if now <= self.now:
            return 0
        self.now = now
        if self.start is None:
            return 0  # held in the start pose until the first torque on
        taken = 0
        while self._pending and self._pending[0][0] <= now:  # commands still on their way
            t, index, goal, speed = self._pending.popleft()
            taken += self._step_to(t)
            self.goal[index], self.speed[index] = goal, speed
        taken += self._step_to(now)
        if taken:
            self._overload(now)
        return taken

    def _step_to(self, now: float) -> int:
        taken = 0
        while self._forces and self._forces[0][0] <= now - self.start:
            t, fx, fy = self._forces.popleft()
            taken += self._step_world_to(t + self.start)
            self._force += (fx, fy)
            if np.all(np.abs(self._force) < 1e-9):
                self._force[:] = 0.0
            self.world.set_push(*self._force)
        return taken + self._step_world_to(now)

    def _step_world_to(self, now: float) -> int:
        w = self.world
        n = math.ceil((now - self.start - w.time) / w.timestep - 1e-6)
        taken = 0
        while taken < n:
            taken += self._step(min(n - taken, _CHUNK))
        return max(n, 0)

    def _step(self, n: int) -> int:
        """``n`` physics steps, the setpoints moving toward the goals at the profile speeds."""
        w = self.world
        m, d = w.model, w.data
        dt = w.timestep
        reach = self._kdt[:n] * self.speed  # (n, nu): how far each profile gets; inf * dt = inf
        sp = self.setpoint + np.maximum(np.minimum(self.goal - self.setpoint, reach), -reach)
        ctrl, force = d.ctrl, d.actuator_force
        level, since, absf, free = self._saturation, self._limited_since, self._absf, self._free
        monitor, video = self.monitor, self.video
        half = 0.5 * dt
        next_sample = monitor.next_due - half
        next_frame = video.next_frame_time() - half if video is not None else math.inf
        step, absolute, below, copyto = mujoco.mj_step, np.abs, np.less, np.copyto
        for k in range(n):
            ctrl[:] = sp[k]
            step(m, d)
            t = d.time
            # an output below its limit starts its stretch at the limit afresh
            copyto(since, t, where=below(absolute(force, out=absf), level, out=free))
            if t >= next_sample:
                monitor.sample()
                next_sample = monitor.next_due - half
            if t >= next_frame:
                video.capture()
                next_frame = video.next_frame_time() - half
        self.setpoint = sp[-1].copy()
        q, v, f = d.qpos[self._qadr], d.qvel[self._vadr], force.copy()
        self.position, self.velocity, self.force = q, v, f
        self.position_list, self.velocity_list = q.tolist(), v.tolist()
        self.load_list = (f / self.full_torque).tolist()
        self.steps += n
        return n

    def _overload(self, now: float) -> None:
        """Overload on every servo whose output has stayed at its limit long enough (checked
        at the instants of the packets: every frame)."""
        if self.world.time - self._limited_since.min() < self.overload_after_s:
            return  # (the longest stretch, without an array for it: every frame asks)
        limited = self.world.time - self._limited_since
        for i in np.flatnonzero((limited >= self.overload_after_s) & self.torque_on):
            self._limited_since[i] = self.world.time
            motion = self.motions[i]
            if motion is None or motion.servo is None:
                continue
            self.overloads.append((self.world.time, self.joint_names[i]))
            motion.servo.raise_hardware_error("overload", now)

    # --- pictures and the report --------------------------------------------------------

    def attach_video(self, path: str | Path, fps: float = 30.0, *, width: int = 640,
                     height: int = 480):
        """Record the side camera into ``path`` (.mp4 or .gif) every ``1 / fps`` s of sim
        time from now on, as the world steps; :meth:`close` finishes the file.  Raises
        :class:`~biped.sim.video.VideoUnavailable` where no off-screen GL or writer works."""
        from biped.sim.video import VideoRecorder

        if self.video is not None:
            raise UsageError("a video is being recorded already", key="--video")
        self.video = VideoRecorder(self.world, path, fps=fps, width=width, height=height)
        return self.video

    def sim_time(self, t: float) -> float:
        """A time on the chain's clock as world time (seconds since the first torque on)."""
        return t - (self.start if self.start is not None else 0.0)

    def report(self, walk_start_s: float, walk_end_s: float, planned_m: float,
               clamped_frames: int, steady: tuple[float, float] | None = None) -> SimReport:
        """The report of the walk that ran from ``walk_start_s`` to ``walk_end_s`` (times on
        the chain's clock; ``steady``: its steady part, the same clock); the world is
        stepped to the walk's end first if it is behind."""
        if isinstance(walk_end_s, (int, float)) and math.isfinite(walk_end_s):
            self.advance(walk_end_s)
        sim_steady = None if steady is None else tuple(self.sim_time(t) for t in steady)
        driven = [n for n, on in zip(self.joint_names, self.driven) if on]
        return self.monitor.report(self.sim_time(walk_start_s), self.sim_time(walk_end_s),
                                   planned_m=planned_m, clamped_frames=clamped_frames,
                                   steady=sim_steady, joints=driven)

    def close(self) -> Path | None:
        """Finish the video, if one is recorded; returns its path (None: none was recorded,
        or its recording failed: :attr:`video_failure` says why)."""
        video, self.video = self.video, None
        if video is None:
            return None
        path = video.close()
        if video.failure is not None:
            self.video_failure = (video.failure, video.failed_at_s)
        return path

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _joint_names(robot_xml: Path) -> tuple[str, ...]:
    """The joints the robot file's actuators drive, in actuator order (read as XML, so that a
    config naming another joint is told so before any world is built)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(robot_xml).getroot()
    except (OSError, ET.ParseError) as err:
        raise UsageError(f"cannot read the robot model: {err}", file=str(robot_xml)) from None
    return tuple(a.get("joint", "") for block in root.iter("actuator") for a in block)


def _pose_degrees(servos, rest_deg, pose) -> np.ndarray:
    deg = np.array(rest_deg, dtype=np.float64)
    if pose is None:
        return deg
    if isinstance(pose, Mapping):
        index = {s.joint: i for i, s in enumerate(servos)}
        for name, value in pose.items():
            if name not in index:
                raise UsageError(f"no servo on joint {name!r}; valid: {', '.join(index)}",
                                 key=f"pose.{name}")
            deg[index[name]] = _finite(value, f"pose.{name}")
        return deg
    values = np.asarray(pose, dtype=np.float64).reshape(-1)
    if values.shape != deg.shape or not np.isfinite(values).all():
        raise UsageError(f"need {len(deg)} finite angles in degrees (one per servo, config "
                         f"order), got {values.shape[0]}", key="pose")
    return values


def _finite(value, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value):
        raise UsageError(f"{value!r} is not a finite angle in degrees", key=key)
    return float(value)
