"""User-facing errors.

Every problem a user can cause (bad parameter, malformed file, diverging run) is raised as a
:class:`HisError` whose message has one line per problem, each naming the offending item; the
CLI prints each line as ``error: <line>`` and exits with code 2.  Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class HisError(Exception):
    """An error caused by input or by a run that failed; one line per problem."""

    exit_code = 2

    def __init__(self, message: str):
        # one line per problem: white space inside a line is folded, line breaks are kept
        lines = [" ".join(line.split()) for line in str(message).splitlines()]
        super().__init__("\n".join(line for line in lines if line))

    @property
    def lines(self) -> list[str]:
        return str(self).splitlines()


class ParameterError(HisError):
    """A missing, unknown, mistyped or out-of-range model parameter."""


class DataError(HisError):
    """A malformed or unusable measured/simulated record (CSV, arrays)."""


class SimulationError(HisError):
    """A simulation that diverged or left the model's range of validity."""


class OutputError(HisError):
    """A result file that cannot be written (folder not writable, a directory in the way)."""


class SimulationWarning(UserWarning):
    """A run that finished but touched a physical limit (e.g. cavitation)."""
