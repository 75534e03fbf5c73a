"""Exit statuses and the user-facing error of the ``refuel`` command.

Kept apart from :mod:`refuel_bringup.cli` so that the subcommand modules, which the CLI imports
by name, import these without importing the CLI back (no module cycle).
"""

from __future__ import annotations

#: Exit status of a failure reported to the user.
EXIT_FAILURE = 1
#: Exit status of a usage or configuration error (argparse and refuel_core.params use 2 too).
EXIT_USAGE = 2
#: Exit status after Ctrl-C (128 + SIGINT, the shell convention).
EXIT_INTERRUPTED = 130


class CliError(Exception):
    """A user-facing failure: printed as one line, exits with ``exit_code``."""

    def __init__(self, message: str, exit_code: int = EXIT_FAILURE) -> None:
        super().__init__(message)
        self.exit_code = exit_code
