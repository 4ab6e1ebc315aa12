"""A study's table: one row per draw, as CSV or Parquet, and its JSON summary.

Columns, in order: ``design`` (the observers' model), one per choice (its
dotted key), ``draw``, ``status`` (``ok``, ``refused`` or ``failed``),
``reason``, ``error.<parameter>`` (the draw's relative error of each varied
plant parameter), ``rms.<observer>`` and ``peak.<observer>`` (RMS and largest
error of the static estimate, the EFO and the KF after the scenario's
settling time, in the estimated input's unit) and the slowest pole of each
observer (``kf.slowest_pole_hz``, ``efo.slowest_pole_hz``). Numbers are
written with 17 significant digits, so a table is reproduced exactly.
"""

from __future__ import annotations

import csv
import io
import math
import weakref

import numpy as np

from ..errors import UsageError
from .evaluate import OBSERVERS, draw_errors
from .execute import StudyRun

__all__ = ["FORMATS", "columns", "csv_text", "parquet_bytes", "summary", "column"]

#: Table formats: name -> file suffix.
FORMATS = {"csv": ".csv", "parquet": ".parquet"}
#: Percentiles of the summary.
PERCENTILES = (5, 50, 95)


def columns(run: StudyRun) -> list[str]:
    study = run.study
    return (["design", *(c.key for c in study.choices), "draw", "status", "reason"]
            + [f"error.{d.parameter}" for d in study.errors]
            + [f"{stat}.{key}" for key in OBSERVERS for stat in ("rms", "peak")]
            + ["kf.slowest_pole_hz", "efo.slowest_pole_hz"])


#: The completed rows of each run, formed once.
_COMPLETED: "weakref.WeakKeyDictionary[StudyRun, list]" = weakref.WeakKeyDictionary()


def _complete(run: StudyRun) -> list[dict]:
    """Every row with every column: a lost task's rows get their errors and NaNs."""
    if run not in _COMPLETED:
        _COMPLETED[run] = _completed(run)
    return _COMPLETED[run]


def _completed(run: StudyRun) -> list[dict]:
    names = columns(run)
    out = []
    for row in run.rows:
        full = {name: math.nan for name in names}
        full.update({f"error.{k}": v for k, v in draw_errors(run.study, row["draw"]).items()})
        full.update(row)
        out.append(full)
    return out


def column(run: StudyRun, name: str) -> np.ndarray:
    """One column as an array (numbers as floats, the rest as objects)."""
    values = [row.get(name, math.nan) for row in _complete(run)]
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError):
        return np.array(values, dtype=object)


def _cell(value) -> str:
    if isinstance(value, float):
        value = float(value)   # a numpy float prints as one
        return repr(value) if math.isfinite(value) else "nan" if math.isnan(value) else \
            ("inf" if value > 0 else "-inf")
    return str(value)


def csv_text(run: StudyRun) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    names = columns(run)
    writer.writerow(names)
    for row in _complete(run):
        writer.writerow([_cell(row[name]) for name in names])
    return out.getvalue()


def parquet_bytes(run: StudyRun) -> bytes:
    """The table as Parquet (needs pyarrow: ``pip install 'rfsea-gen[parquet]'``)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise UsageError("--format", "parquet", "needs pyarrow: pip install "
                         "'rfsea-gen[parquet]'") from None
    rows = _complete(run)
    table = pa.table({name: [row[name] for row in rows] for name in columns(run)})
    out = io.BytesIO()
    pq.write_table(table, out)
    return out.getvalue()


def _finite(value):
    return value if isinstance(value, (int, str)) or math.isfinite(value) else None


def _stats(values: np.ndarray) -> dict:
    values = values[np.isfinite(values)]
    if not values.size:
        return {f"p{p}": None for p in PERCENTILES} | {"max": None}
    return ({f"p{p}": float(np.percentile(values, p)) for p in PERCENTILES}
            | {"max": float(values.max())})


def summary(run: StudyRun) -> dict:
    """Per observers' model: how many draws were ok, refused or failed, and the
    5th, 50th and 95th percentile and the largest RMS error of each observer;
    per combination of choices too when the study has choices. Strict JSON:
    no NaN (a percentile of no draw is null)."""
    study = run.study
    rows = _complete(run)
    out = {"study": study.name, "description": study.description, "draws": study.draws,
           "seed": study.seed, "scenario": f"{study.scenario.kind} {study.scenario.name}",
           "plant": study.plant.name, "runs": len(rows), "designs": {}}
    for top in study.designs:
        mine = [r for r in rows if r["design"] == top.name]
        out["designs"][top.name] = _group(mine)
    if study.choices:
        out["combinations"] = []
        for choice in study.combinations:
            for top in study.designs:
                mine = [r for r in rows if r["design"] == top.name
                        and all(r[k] == v for k, v in choice.items())]
                out["combinations"].append({"design": top.name,
                                            **{k: _finite(v) for k, v in choice.items()},
                                            **_group(mine)})
    return out


def _group(rows: list[dict]) -> dict:
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "refused", "failed")}
    reasons = sorted({r["reason"] for r in rows if r["status"] != "ok"})
    return {**counts, "reasons": reasons[:5],
            "rms": {key: _stats(np.array([r[f"rms.{key}"] for r in rows], float))
                    for key in OBSERVERS}}
