"""The exception tree of biped.

Exit statuses: 1 a bug or other failure, 2 bad input (:class:`InputError`), 3 a servo's
hardware error (:class:`HardwareError`), 4 the bus or the port (:class:`BusError`), 5 a
start pose outside the limits (:class:`StartPoseError`), 6 the robot fell
(:class:`FallError`); the command line adds 130 for Ctrl-C and 128 + N for signal N.

Every error the program raises on purpose is a :class:`BipedError`.  Each class also
inherits the built-in exception a Python user would expect (``ValueError`` for bad
input, ``TimeoutError`` for a servo that does not answer, ``OSError`` for a lost port),
so callers can catch either.  ``exit_code`` is what ``biped`` exits with when the error
reaches the command line; the message is printed as one line, never as a traceback.
"""

from __future__ import annotations


class BipedError(Exception):
    """Base of every error biped raises on purpose."""

    exit_code: int = 1


# --- bad input: files, options, moods, configs -> exit 2 -------------------------------


class InputError(BipedError, ValueError):
    """Bad input from the user: names the file, the line, the key and the rule broken.

    ``str(err)`` is the one line the command line prints, e.g.
    ``config/servos.yaml:12: servos[3].id: 300 is out of range; valid: 0..252``.
    """

    exit_code = 2

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        key: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.key = key
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = self.file + (f":{self.line}" if self.line is not None else "") + ": "
        key = f"{self.key}: " if self.key else ""
        return f"{where}{key}{self.message}"


class UsageError(InputError):
    """A command-line option with a value that breaks a rule (rate <= 0, ...)."""


class OutputError(UsageError):
    """A file biped was asked to write cannot be written (no such directory, no permission,
    a read-only file system, a full disk); the target is left as it was."""


class MoodError(InputError):
    """A mood file that cannot be read, or a mood that breaks a rule of the method."""


class RuleError(MoodError):
    """A mood breaks one or more rules of the paper's section 4; lists every breach.
    ``checked_for`` says on which body, where it is not the human one the mood is for."""

    def __init__(self, breaches: list[str], *, file: str | None = None,
                 checked_for: str | None = None) -> None:
        self.breaches = list(breaches)
        self.checked_for = checked_for
        where = f" ({checked_for})" if checked_for else ""
        super().__init__(
            f"breaks {len(self.breaches)} rule(s){where}: " + "; ".join(self.breaches), file=file
        )


class ReachError(MoodError):
    """A hand target that the arm cannot reach."""


class ConfigError(InputError):
    """A robot configuration (servos.yaml) that breaks a rule."""


class ModelNotFoundError(InputError, LookupError):
    """A Dynamixel model number or name the control tables lack."""


# --- the servo bus -> exit 4 for the port, 3 for a servo's hardware error -------------


class BusError(BipedError, OSError):
    """Anything that goes wrong talking to the servos."""

    exit_code = 4


class PortError(BusError):
    """The serial port cannot be opened, is busy, or was lost (adapter unplugged)."""

    exit_code = 4


class ServoError(BusError):
    """A failure that concerns one servo; ``servo_id`` names it (None for broadcast)."""

    def __init__(self, servo_id: int | None, reason: str) -> None:
        self.servo_id = servo_id
        self.reason = reason
        who = "broadcast" if servo_id is None else f"servo {servo_id}"
        super().__init__(f"{who}: {reason}")

    def __str__(self) -> str:  # OSError's own __str__ would add errno noise
        who = "broadcast" if self.servo_id is None else f"servo {self.servo_id}"
        return f"{who}: {self.reason}"


class ServoTimeoutError(ServoError, TimeoutError):
    """A servo did not answer in time."""


class CorruptPacketError(ServoError):
    """A reply failed its checksum/CRC or was malformed."""


class StatusPacketError(ServoError):
    """The status packet's error byte reported a fault (instruction, range, access ...)."""

    def __init__(self, servo_id: int | None, reason: str, error_byte: int = 0) -> None:
        self.error_byte = error_byte
        super().__init__(servo_id, reason)


class HardwareError(ServoError):
    """A servo reports a hardware error (overload, overheating, voltage ...); it drops
    torque by itself and only a reboot restores it."""

    exit_code = 3

    def __init__(self, servo_id: int | None, reason: str, status: int = 0) -> None:
        self.status = status
        super().__init__(servo_id, reason)


class NothingAnswersError(BusError):
    """No servo answers at the bus's protocol and baud rate; the message says what to check
    and, where servos answer at another protocol or baud rate, which one."""

    exit_code = 4


class ServoMismatchError(BusError):
    """The servos on the bus differ from the config; lists every difference."""

    exit_code = 4

    def __init__(self, differences: list[str]) -> None:
        self.differences = list(differences)
        super().__init__("; ".join(self.differences))

    def __str__(self) -> str:
        return "servos differ from the config: " + "; ".join(self.differences)


# --- the robot's own state -> exit 5 ------------------------------------------------------


class StartPoseError(BipedError, ValueError):
    """A joint stands too far outside its limits to start: switching torque on would snap it
    to its limit.  The robot was posed by hand, fell, or the config's offset for it is
    wrong; nothing was sent and torque stays off.  A ``ValueError``: a present angle outside
    its allowed range.  Exit 5, as it is neither bad input on the command line (2) nor a
    failure of the servos (3) or of the bus (4): the bus works, the pose is the problem."""

    exit_code = 5


# --- the robot fell -> exit 6 ----------------------------------------------------------------


class FallError(BipedError):
    """The robot fell during the walk: the simulated one (``biped play --sim``), or a real one
    whose IMU saw it (exit 6, whatever else the walk did).  ``fell_at_s``: seconds into the
    walk (negative: during the ramp to its first frame)."""

    exit_code = 6

    def __init__(self, message: str, *, fell_at_s: float | None = None) -> None:
        self.fell_at_s = fell_at_s
        super().__init__(message)
