"""Domain errors of :mod:`pneu_sim`.

Every error a user can act on (a bad argument, a bad parameter file) is a
:class:`PneuError`; command-line entry points turn it into one line on stderr
and exit code 2, never a traceback.
"""
from __future__ import annotations


class PneuError(Exception):
    """Base class of errors caused by user input (exit code 2 in the CLIs)."""


class ParameterError(PneuError):
    """A parameter file is missing, malformed, lacks a key or holds a bad value.

    Parameters
    ----------
    source : str
        File (or other origin) of the parameters.
    key : str
        Dotted key of the offending parameter (empty if the whole file is bad).
    reason : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, source: str, key: str, reason: str) -> None:
        self.source = source
        self.key = key
        self.reason = reason
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {reason}")


class ScenarioError(PneuError):
    """A scenario argument (environment, delay, loss, ...) is invalid.

    Parameters
    ----------
    argument : str
        Name of the argument as the user typed it (``DELAY``, ``--loss``...).
    reason : str
        What is wrong.
    """

    def __init__(self, argument: str, reason: str) -> None:
        self.argument = argument
        self.reason = reason
        super().__init__(f"argument {argument}: {reason}")
