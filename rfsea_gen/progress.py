"""Progress on a terminal, and nothing anywhere else.

Library functions that run long take an optional ``progress`` callable and
never print: :func:`rfsea_gen.identify.identify` calls it after each function
evaluation of the fit, :func:`rfsea_gen.simulate.simulate`,
:func:`rfsea_gen.stage.simulate_axis` and :func:`rfsea_gen.stage.simulate_stage`
after each chunk of :data:`CHUNK` samples, always as

    progress(done, total, text)

``done`` units of work are finished out of ``total`` (None when it is not
known in advance), and ``text`` says briefly what is under way.

:func:`progress_bar` makes such a callable for a command line: a tqdm bar on
stderr when stderr is a terminal, and a silent one when it is not, when it is
disabled (``--json``), or when tqdm is not installed. The bar also takes the
text-per-step form of :func:`rfsea_gen.report.build_report` through its
:meth:`ProgressBar.step`::

    with progress_bar("identify", enabled=not args.json, unit="eval") as bar:
        result = identify(derivation, data, fit, progress=bar)
    with progress_bar("report", unit="step") as bar:
        report = build_report(act, progress=bar.step)

:func:`chunked` and :func:`part` are what the library's loops use to call a
``progress`` cheaply: once per chunk of samples, not once per sample.
"""

from __future__ import annotations

import re
import sys
from contextlib import contextmanager
from typing import Callable, Iterator, Optional

__all__ = ["Progress", "CHUNK", "ProgressBar", "progress_bar", "chunked", "part"]

#: ``progress(done, total, text)``; ``total`` is None when not known in advance.
Progress = Callable[[int, Optional[int], str], None]

#: Samples between two calls of ``progress`` in a simulation loop.
CHUNK = 500

#: A step message of ``build_report``: ``[k/n] label``.
_STEP = re.compile(r"\[(\d+)/(\d+)\]\s*(.*)", re.S)


class ProgressBar:
    """A ``progress(done, total, text)`` callable that draws a tqdm bar, or
    nothing (``enabled`` False). Made by :func:`progress_bar`."""

    def __init__(self, bar=None):
        self._bar = bar
        self._steps = 0

    @property
    def enabled(self) -> bool:
        """Whether anything is drawn."""
        return self._bar is not None

    def __call__(self, done: int, total: int | None = None, text: str = "") -> None:
        bar = self._bar
        if bar is None:
            return
        if total != bar.total:
            bar.total = total
            bar.refresh()
        if text:
            bar.set_postfix_str(text, refresh=False)
        bar.update(done - bar.n)  # tqdm limits the redraws to one per mininterval

    def step(self, text: str) -> None:
        """One step of a sequence, given as text: ``[k/n] label`` (step k of n
        starts, as :func:`~rfsea_gen.report.build_report` says it) or any other
        text (one more step, of an unknown number)."""
        match = _STEP.match(text)
        if match:
            k, n, label = int(match[1]), int(match[2]), match[3]
            self(k - 1, n, label)
        else:
            self(self._steps, None if self._bar is None else self._bar.total, text)
        self._steps += 1
        if self._bar is not None:   # steps are few and long: show each one as it starts
            self._bar.refresh()


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed file
        return False


@contextmanager
def progress_bar(desc: str, total: int | None = None, enabled: bool = True, file=None,
                 unit: str = "it") -> Iterator[ProgressBar]:
    """A :class:`ProgressBar` for the duration of a ``with`` block.

    Parameters
    ----------
    desc : str
        Printed before the bar.
    total : int, optional
        The amount of work, if known; the callable may change it.
    enabled : bool
        False (for ``--json``) gives a silent bar.
    file : text stream, optional
        Where the bar goes (default: ``sys.stderr`` at the time of the call).
        Nothing is drawn unless it is a terminal.
    unit : str
        What ``done`` counts.

    Notes
    -----
    Without tqdm installed the bar is silent; nothing fails. The bar is
    cleared from the terminal when the block ends.
    """
    stream = sys.stderr if file is None else file
    bar = None
    if enabled and _is_terminal(stream):
        try:
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, desc=desc, unit=unit, file=stream, leave=False,
                       dynamic_ncols=True, mininterval=0.2)
    try:
        yield ProgressBar(bar)
    finally:
        if bar is not None:
            bar.close()


def chunked(n: int, progress: Progress | None = None, text: str = "",
            size: int = CHUNK) -> Iterator[range]:
    """``range(n)`` in chunks of ``size``, calling ``progress(stop, n, text)``
    after each chunk's body has run::

        for chunk in chunked(N, progress, "axis x"):
            for k in chunk:
                ...
    """
    for start in range(0, n, size):
        stop = min(start + size, n)
        yield range(start, stop)
        if progress is not None:
            progress(stop, n, text)


def part(progress: Progress | None, index: int, parts: int) -> Progress | None:
    """The ``progress`` of part ``index`` (0-based) of ``parts`` equally long parts
    of one piece of work, reported as progress through the whole (None for None)."""
    if progress is None:
        return None

    def report(done, total, text):
        if total is None:
            progress(done, None, text)
        else:
            progress(index * total + done, parts * total, text)
    return report
