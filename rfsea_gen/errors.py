"""The errors rfsea-gen raises for bad input, in one hierarchy.

Every error a user can cause (a broken topology file, a bad data file, an
impossible design, a bad command-line value, an output that cannot be
written) is an :class:`RfseaError`: it names the file (or option), the key
and the problem, and ``str(err)`` is the one-line message the command line
prints before exiting with status 2. Anything else is a bug.

Like python-control's ``exception.py``, the classes only sort errors by
where the problem lies; the message says what it is.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["RfseaError", "TopologyError", "DataError", "DesignError", "ControlError",
           "StudyError", "UsageError", "OutputError", "one_line"]


def one_line(text) -> str:
    """``text`` with every unprintable character escaped, so it prints as one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


class RfseaError(ValueError):
    """A problem with the user's input, located by ``path`` and ``key``.

    Parameters
    ----------
    path : str or Path
        The file (or command-line option) at fault; empty when none is.
    key : str
        Where in it: a dotted key, a column, a row; empty when the whole.
    message : str
        What is wrong, in words that suggest the fix.
    """

    def __init__(self, path: str | Path, key: str, message: str):
        self.path, self.key, self.message = str(path), str(key), str(message)
        # one line, whatever the file put into a key or a quoted name
        super().__init__(": ".join(one_line(t) for t in (self.path, self.key, self.message)
                                   if t))


class TopologyError(RfseaError):
    """A topology file that cannot be read, validated or derived."""


class DataError(RfseaError):
    """A data file (measured FRFs, a profile, a log) that cannot be used, or a fit
    that the data cannot support."""


class DesignError(TopologyError):
    """An observer or controller design that cannot work with the topology's settings;
    ``key`` names the setting that makes it impossible."""


class ControlError(DesignError):
    """A control setting that cannot work: an unstable loop, a bad mode or profile."""


class StudyError(RfseaError):
    """A study file that cannot be read or run: its topologies, distributions,
    choices or scenario."""


class UsageError(RfseaError):
    """A bad command-line value; ``path`` is the option."""


class OutputError(RfseaError):
    """An output that cannot be written."""
