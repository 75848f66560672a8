"""The ``biped`` command line.

Each sub-command is a module in :mod:`biped.commands` with ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``; this file only finds them, parses the
arguments and turns errors into one line on stderr and an exit status:
2 bad input, 3 a servo's hardware error, 4 the bus or port, 5 a joint too far outside its
limits to switch torque on (:class:`~biped.errors.StartPoseError`), 6 the robot fell
(:class:`~biped.errors.FallError`: in ``play --sim``), 130 interrupted (Ctrl-C),
128 + N ended by signal N while writing a file (143 SIGTERM, 129 SIGHUP).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from types import ModuleType

from biped import __version__, commands
from biped.errors import BipedError
from biped.files.atomic import Terminated

# The order sub-commands are listed in --help; any other module found comes after.
ORDER = ("play", "drive", "dump", "moods", "fit-mood", "plot", "check-config", "scan", "virtual-bus", "calibrate")


def _command_modules() -> list[ModuleType]:
    found = [
        importlib.import_module(f"{commands.__name__}.{info.name}")
        for info in pkgutil.iter_modules(commands.__path__)
        if not info.name.startswith("_")
    ]
    found = [m for m in found if hasattr(m, "NAME") and hasattr(m, "run")]
    rank = {name: i for i, name in enumerate(ORDER)}
    return sorted(found, key=lambda m: (rank.get(m.NAME, len(ORDER)), m.NAME))


class _Parser(argparse.ArgumentParser):
    """Every parser of biped: no abbreviated options (a robot command must not guess that
    ``--cycle`` meant ``--cycles``), and errors in one line."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # argparse's own exits 2 too; keep it one line
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="biped", description="Walk a Dynamixel biped robot in moods.")
    parser.add_argument("--version", action="version", version=f"biped {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in _command_modules():
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _parser=p)
    return parser


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """``parser.parse_args``, except that unrecognised arguments are reported by the
    sub-command's parser (``biped plot: error: ...``), whose options they were meant for."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        args._parser.error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    if not (sys.argv[1:] if argv is None else argv):  # `biped` alone: how to use it
        parser.print_help(sys.stderr)
        return 2
    args = parse_args(parser, argv)
    try:
        return int(args._run(args) or 0)
    except BipedError as err:
        print(f"biped {args.command}: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"biped {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as stop:  # the file being written was removed on the way out
        print(f"biped {args.command}: terminated by {stop}", file=sys.stderr)
        return 128 + stop.signum
    except BrokenPipeError:  # `biped dump | head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
