"""Exit statuses and the user-facing error of the ``refuel`` command (docs/exit-statuses.md).

Kept apart from :mod:`refuel_bringup.cli` so that the subcommand modules, which the CLI imports
by name, import these without importing the CLI back (no module cycle).
"""

from __future__ import annotations

import signal

#: Exit status of a failure reported to the user.
EXIT_FAILURE = 1
#: Exit status of a usage or configuration error (argparse and refuel_core.params use 2 too).
EXIT_USAGE = 2
#: Exit status of a launch in which a node died (exited non-zero or was killed by a signal
#: without being asked to stop).
EXIT_NODE_DIED = 3
#: Exit status of a launch whose lockstep stalled: no new step within ``stall_timeout_s``.
EXIT_STALLED = 4
#: Exit status of a launch that gave way to another refuel graph on the same ROS_DOMAIN_ID (it
#: refused to start, or yielded when both started together).
EXIT_DOMAIN_BUSY = 5
#: Exit status after Ctrl-C (128 + SIGINT, the shell convention).
EXIT_INTERRUPTED = 128 + signal.SIGINT
#: Exit status after SIGTERM (128 + SIGTERM, the shell convention).
EXIT_TERMINATED = 128 + signal.SIGTERM


def exit_status_of_signal(signum: int) -> int:
    """The shell's exit status of a command stopped by signal ``signum`` (128 + signum)."""
    return 128 + int(signum)


class CliError(Exception):
    """A user-facing failure: printed as one line, exits with ``exit_code``."""

    def __init__(self, message: str, exit_code: int = EXIT_FAILURE) -> None:
        super().__init__(message)
        self.exit_code = exit_code


class Terminated(BaseException):
    """Raised in the main thread by the CLI's SIGTERM handler (like KeyboardInterrupt for
    SIGINT), so that a command unwinds and exits with :data:`EXIT_TERMINATED`."""
