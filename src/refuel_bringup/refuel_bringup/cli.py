"""The ``refuel`` command: a registry of subcommands, each in its own lazily imported module.

Adding a subcommand (e.g. ``refuel mission``) takes a module and one line here::

    # refuel_bringup/commands/mission.py
    import argparse

    def add_arguments(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("scenario")

    def run(args: argparse.Namespace) -> int:
        ...            # raise refuel_bringup.cli_errors.CliError("message") on a user error
        return 0

    # and in COMMAND_MODULES below:
    "mission": ("refuel_bringup.commands.mission", "fly one docking mission"),

A module is imported only when its subcommand is used (``refuel --help`` imports none), so heavy
imports (torch, JSBSim, DDS) cost nothing to the other commands. Code that cannot edit this table
(plugins, tests) calls :func:`register` instead.

Exit status (docs/exit-statuses.md): 0 success; 1 failure (a benchmark failed, a damaged bag);
2 usage or configuration error (bad arguments, bad parameter file); 3 a launched node died; 4 a
lockstep stall; 130 interrupted (SIGINT, Ctrl-C); 143 terminated (SIGTERM). Errors print one line
``refuel <command>: error: ...`` to stderr, never a traceback (``REFUEL_DEBUG=1`` shows it).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import FrameType

from refuel_bringup.cli_errors import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    CliError,
    Terminated,
)

__all__ = [
    "EXIT_FAILURE",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "CliError",
    "Command",
    "command_names",
    "load_command",
    "main",
    "register",
]

#: Environment variable that makes internal errors print their traceback.
DEBUG_ENV = "REFUEL_DEBUG"

AddArguments = Callable[[argparse.ArgumentParser], None]
RunCommand = Callable[[argparse.Namespace], int]

#: Subcommand -> (module defining ``add_arguments`` and ``run``, one-line help).
COMMAND_MODULES: dict[str, tuple[str, str]] = {
    "bag": ("refuel_bringup.commands.bag", "inspect, replay, record and repair rosbag2 MCAP bags"),
    "topic": ("refuel_bringup.commands.topic", "list, echo and measure topics on the DDS graph"),
    "node": ("refuel_bringup.commands.node", "list the nodes on the DDS graph"),
    "launch": ("refuel_bringup.commands.launch", "start a node graph from a launch YAML"),
    "bench": ("refuel_bringup.commands.bench", "run the benchmarks (--json for machines)"),
    "faults": ("refuel_bringup.commands.faults", "run the fault-injection suites (issue 18)"),
    "mission": (
        "refuel_bringup.commands.mission",
        "fly, record and evaluate one mission (default: the whole approach)",
    ),
    "evaluate": ("refuel_bringup.commands.evaluate", "docking metrics and plots from bags"),
    "montecarlo": (
        "refuel_bringup.commands.montecarlo", "seeded campaigns (pool or Ray), one table"
    ),
    "paper": (
        "refuel_bringup.commands.paper",
        "the paper's evaluation: Tables 2 and 3 beside ours, ablations, fair baselines",
    ),
    "train": ("refuel_bringup.commands.train", "train the SAC (or DDPG) rendezvous agent"),
}


@dataclass(frozen=True)
class Command:
    """A registered subcommand."""

    name: str
    help: str
    add_arguments: AddArguments
    run: RunCommand


_REGISTERED: dict[str, Command] = {}


def register(name: str, add_arguments: AddArguments, run: RunCommand, help: str = "") -> None:
    """Register (or replace) subcommand ``name`` in this process."""
    if not name or not name.replace("-", "").isalnum():
        raise ValueError(f"invalid subcommand name {name!r}")
    _REGISTERED[name] = Command(name, help, add_arguments, run)


def _help_of(name: str) -> str:
    if name in _REGISTERED:
        return _REGISTERED[name].help
    return COMMAND_MODULES[name][1]


def command_names() -> list[str]:
    """Every known subcommand, sorted."""
    return sorted(set(COMMAND_MODULES) | set(_REGISTERED))


def load_command(name: str) -> Command:
    """The :class:`Command` for ``name``, importing its module on first use."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    module_name, help_text = COMMAND_MODULES[name]
    module = importlib.import_module(module_name)
    if name in _REGISTERED:  # the module registered itself on import
        return _REGISTERED[name]
    add_arguments = getattr(module, "add_arguments", None)
    run = getattr(module, "run", None)
    if not callable(add_arguments) or not callable(run):
        raise CliError(f"{module_name} defines no add_arguments/run", EXIT_FAILURE)
    return Command(name, help_text, add_arguments, run)


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; only ``selected``'s module is imported to fill its arguments."""
    parser = argparse.ArgumentParser(
        prog="refuel",
        description="refuel: probe-and-drogue aerial refuelling simulator and control stack "
        "(ROS 2 Jazzy-compatible DDS node graph).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_names():
        child = sub.add_parser(name, help=_help_of(name), description=_help_of(name))
        if name == selected:
            command = load_command(name)
            command.add_arguments(child)
            child.set_defaults(_run=command.run)
    return parser


def _selected(argv: Sequence[str]) -> str | None:
    names = set(command_names())
    for token in argv:
        if token in names:
            return token
        if not token.startswith("-"):
            return None
    return None


def _raise_terminated(_signum: int, _frame: FrameType | None) -> None:
    raise Terminated


@contextlib.contextmanager
def _sigterm_unwinds() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` in the main thread while a command runs, so it unwinds
    (closing files, stopping children) and exits 143; a command may install its own handler."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``refuel`` console script; returns the exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    selected = _selected(args_list)
    debug = bool(os.environ.get(DEBUG_ENV))
    prog = f"refuel {selected}" if selected else "refuel"
    try:
        parser = build_parser(selected)
        try:
            args = parser.parse_args(args_list)
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
            return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
        run = getattr(args, "_run", None)
        if run is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        with _sigterm_unwinds():
            return int(run(args))
    except CliError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print(f"{prog}: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except BrokenPipeError:
        # Output piped into `head` and closed early: not an error of ours.
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), sys.stdout.fileno())
        return 0
    except Exception as exc:
        return _report_unexpected(prog, exc, debug)


def _report_unexpected(prog: str, exc: Exception, debug: bool) -> int:
    """Known error families become one line with the right status; the rest too, plus a hint."""
    from refuel_core.params import PARAMETER_ERROR_EXIT_CODE, ParameterError

    if isinstance(exc, ParameterError):
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return PARAMETER_ERROR_EXIT_CODE
    kind = type(exc).__name__
    if kind in ("BagError", "LaunchError", "ArgumentError"):
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE if kind in ("LaunchError", "ArgumentError") else EXIT_FAILURE
    if debug:
        traceback.print_exc()
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    print(
        f"{prog}: internal error: {kind}: {first} (set {DEBUG_ENV}=1 for the traceback)",
        file=sys.stderr,
    )
    return EXIT_FAILURE


if __name__ == "__main__":
    # Under ``python -m refuel_bringup.cli`` this file is ``__main__``; plug-ins register their
    # subcommands in ``refuel_bringup.cli``, so run that module's main (one registry).
    from refuel_bringup.cli import main as _main

    sys.exit(_main())
