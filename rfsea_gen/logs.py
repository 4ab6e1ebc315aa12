"""Read time-domain logs: sampled inputs and measurements from a CSV file.

A log is a CSV file with a header row ``t,<name>,...`` (``t`` in seconds,
strictly increasing, finite) and, optionally, a second row of units such as
``s,N*m,rad,m`` (recognised as a first row with a cell that is not a number
and no number but ``1``). Every other row is a sample.

Units are read as in topology files (:mod:`rfsea_gen.units`): a column
whose name has a known unit (``units=``; :func:`log_for` passes the
topology's, which are SI) must state a unit of that dimension or none, and
its values are converted to SI (a column in ``mm`` or ``deg`` is scaled to
``m`` or ``rad``; ``Log.units`` keeps the unit as written and
``Log.factors`` the factor applied). An unknown unit is refused. Units of
other columns are kept as text, unchecked and unscaled. Every column but ``t`` is kept, so a reference column
(a load cell ``F_load``) comes along.

An empty cell or ``nan`` is a missing sample (NaN), allowed in every column
but ``t``: the observers skip the correction on it, as the generated code
does. Any other cell that is not a finite number is an error located as
``row N, column C`` (``N`` is the line of the file, the header being row 1).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DataError
from .files import read_bytes_limited
from .units import UnitError, format_dim, parse_scaled_unit, parse_unit

__all__ = ["Log", "MAX_LOG_BYTES", "SAMPLE_TIME_TOLERANCE", "parse_log", "read_log", "log_for",
           "read_data_text", "data_rows", "cell_number"]

#: The largest log read, in bytes.
MAX_LOG_BYTES = 20_000_000
#: Relative difference allowed between a log's sample time and the expected one.
SAMPLE_TIME_TOLERANCE = 0.01
_MISSING = {"", "nan", "+nan", "-nan"}


@dataclass(frozen=True, eq=False)
class Log:
    """A sampled log.

    Attributes
    ----------
    path : str
        The file (for messages).
    t : ndarray
        Sample times in seconds, strictly increasing.
    columns : dict
        Every column but ``t``, name -> float array (NaN where missing), in file order.
    units : dict
        Name -> the unit as written in the unit row ("" when none), ``t`` included.
    sample_time : float
        The median of ``diff(t)``.
    jitter : float
        ``max |diff(t) - sample_time| / sample_time``.
    factors : dict
        Name -> the factor that took a column given in a scaled unit (``mm``,
        ``deg``, ``ms``) to SI; columns already in SI are absent.
    """

    path: str
    t: np.ndarray
    columns: dict
    units: dict
    sample_time: float
    jitter: float
    factors: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.t.size

    def column(self, name: str) -> np.ndarray:
        """The samples of column ``name`` (``"t"`` gives the times).

        Raises
        ------
        DataError
            When the log has no such column, naming those it has.
        """
        if name == "t":
            return self.t
        if name not in self.columns:
            raise DataError(self.path, "header", f"no column {name} "
                                                 f"(the log has {_listing(self)})")
        return self.columns[name]


def _listing(log_or_header) -> str:
    names = (["t", *log_or_header.columns] if isinstance(log_or_header, Log)
             else list(log_or_header))
    return ", ".join(names)


# --------------------------------------------------------------------------- reading


def read_log(path, needed=(), sample_time=None, units=None) -> Log:
    """Read a log file (see the module docstring and :func:`parse_log`).

    Only a regular file of at most :data:`MAX_LOG_BYTES` UTF-8 bytes is
    read; anything else (a FIFO, a device, a directory) is refused before
    it is opened, so reading never blocks.

    Raises
    ------
    DataError
        Naming the file and the row and/or column of the problem.
    """
    path = Path(path)
    text = read_data_text(path, MAX_LOG_BYTES)
    return parse_log(text, path, needed=needed, sample_time=sample_time, units=units)


def read_data_text(path, limit: int) -> str:
    """The UTF-8 text of a data file (a log, measured FRFs, a profile).

    Only a regular file of at most ``limit`` bytes is read, and never more
    than that; anything else (a FIFO, a device, a directory) is refused
    before it is opened, so reading never blocks.

    Raises
    ------
    DataError
        At key ``file``, saying why.
    """
    path = Path(path)
    data = read_bytes_limited(path, limit, "file", DataError)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise DataError(path, "file", "not UTF-8 text") from None


def parse_log(text: str, path="<string>", needed=(), sample_time=None, units=None) -> Log:
    """Parse the CSV text of a log (``path`` is used in messages only).

    Parameters
    ----------
    text : str
        The file's text.
    needed : iterable of str
        Columns that must be present (besides ``t``, which always must).
    sample_time : float, optional
        The expected sample time in seconds; the log's (the median step of
        ``t``) must be within :data:`SAMPLE_TIME_TOLERANCE` of it.
    units : mapping, optional
        Column name -> unit text (or :class:`~rfsea_gen.units.Dim`) whose
        dimension a unit given in the file must have. ``t`` is always ``s``.
        The unit texts must be valid (they come from a topology).

    Raises
    ------
    DataError
        A one-line message naming the row and/or column of the problem.
    """
    expected = {name: (parse_unit(u), u) if isinstance(u, str) else (u, format_dim(u))
                for name, u in {**(units or {}), "t": "s"}.items()}
    reader = csv.reader(io.StringIO(text.lstrip("\ufeff"), newline=""))
    try:
        header = [h.strip() for h in next(reader, [])]
        if not any(header):
            raise DataError(path, "header", "the file is empty")
        _check_header(path, header, needed)
        unit_texts, factors, cells = _rows(path, reader, header, expected)
    except csv.Error as err:
        raise DataError(path, f"row {reader.line_num}", f"CSV syntax error: {err}") from None
    t = np.array(cells.pop("t")) * factors.get("t", 1.0)
    if t.size < 2:
        raise DataError(path, "file", f"needs at least two samples, has {t.size}")
    steps = np.diff(t)
    ts = float(np.median(steps))
    jitter = float(np.max(np.abs(steps - ts)) / ts)
    if sample_time is not None and abs(ts - sample_time) > SAMPLE_TIME_TOLERANCE * sample_time:
        raise DataError(path, "column t", f"the log's sample time is {ts:.6g} s but the "
                                          f"topology's is {sample_time:.6g} s (more than "
                                          f"{SAMPLE_TIME_TOLERANCE:.0%} apart)")
    columns = {name: np.array(values) * factors.get(name, 1.0)
               for name, values in cells.items()}
    return Log(str(path), t, columns, unit_texts, ts, jitter, factors)


def _check_header(path, header, needed):
    seen = set()
    for k, name in enumerate(header):
        if not name:
            raise DataError(path, "header", f"column {k + 1} has no name")
        if name in seen:
            raise DataError(path, f"column {name!r}", "appears twice in the header")
        seen.add(name)
    for name in ("t", *needed):
        if name not in seen:
            raise DataError(path, "header", f"missing column {name} (the log has "
                                            f"{_listing(header)})")


def data_rows(path, reader, header):
    """``(where, row)`` for each non-blank row of a CSV reader (``where`` is
    ``row N``, the line in the file); a row of another width than the header
    is a DataError there."""
    for row in reader:
        where = f"row {reader.line_num}"
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise DataError(path, where, f"has {len(row)} fields, the header {len(header)}")
        yield where, row


def _rows(path, reader, header, expected):
    """The unit texts, the SI factors of scaled columns and, per column, the
    list of values (as written)."""
    units, factors = {name: "" for name in header}, {}
    cells = {name: [] for name in header}
    t = cells["t"]
    first = True
    for where, row in data_rows(path, reader, header):
        if first and _is_unit_row(row):
            first = False
            units, factors = _units(path, where, header, row, expected)
            continue
        first = False
        for name, cell in zip(header, row):
            cells[name].append(cell_number(path, where, name, cell, missing=name != "t"))
        if len(t) > 1 and t[-1] <= t[-2]:
            raise DataError(path, f"{where}, column t", f"times must increase strictly "
                                                        f"(got {t[-1]:g} after {t[-2]:g})")
    if not t:
        raise DataError(path, "file", "no data rows after the header")
    return units, factors, cells


def _is_unit_row(row) -> bool:
    """A row with a cell that is not a number, and no number but ``1`` (dimensionless):
    a data row with one bad cell stays a data row, so the error names that cell."""
    texts = False
    for cell in row:
        cell = cell.strip()
        if not cell or cell == "1":
            continue
        try:
            float(cell)
        except ValueError:
            texts = True
        else:
            return False
    return texts


def _units(path, where, header, row, expected):
    """The unit row's texts, each checked against the expected dimension, and
    the factor to SI of each known column given in a scaled unit."""
    units, factors = {}, {}
    for name, cell in zip(header, row):
        text = units[name] = cell.strip()
        if not text or name not in expected:
            continue
        want, want_text = expected[name]
        key = f"{where}, column {name}"
        try:
            unit = parse_scaled_unit(text)
        except UnitError as err:
            raise DataError(path, key, f"unit {text!r} is not accepted ({err}); give the "
                                       f"values in {want_text}, the topology's SI unit") from None
        if unit.dim != want:
            raise DataError(path, key, f"unit {text!r} has dimension {format_dim(unit.dim)}, "
                                       f"the topology's {name} is in {want_text}")
        if not unit.is_si:
            factors[name] = float(unit.factor)
    return units, factors


def cell_number(path, where, column, cell: str, missing: bool = False) -> float:
    """The finite number in a CSV cell, or a DataError at ``<where>, column <column>``;
    with ``missing``, an empty cell or ``nan`` is NaN (for any CSV reader here)."""
    text = cell.strip()
    if missing and text.lower() in _MISSING:
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise DataError(path, f"{where}, column {column}",
                        f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise DataError(path, f"{where}, column {column}", f"not finite: {text!r}")
    return value


# --------------------------------------------------------------------------- topology


def log_for(actuator, path) -> Log:
    """Read the log of an actuator: ``t``, every known input and every measured
    coordinate or output by the topology's names, in the topology's units and at
    its observers' sample time (within :data:`SAMPLE_TIME_TOLERANCE`).

    A column named after the topology's estimated inputs or other coordinates
    or outputs (a reference) has its unit checked too.
    """
    top, model = actuator.topology, actuator.model
    units = {x.name: x.unit_text for x in (*top.coordinates, *top.outputs, *top.inputs)}
    return read_log(path, needed=(*model.inputs, *model.outputs),
                    sample_time=actuator.observers.kalman.sample_time, units=units)
