"""The fused Kalman step as a single-precision build computes it.

A discretised chain of masses couples every state to every other one in one
sample: the zero-order hold gives a dense ``Ad`` whose far entries fall off
like the terms of a Taylor series (1e-10, 1e-14, ... 1e-28 for an 8-mass
chain at 1 kHz). In double those terms are still printed and computed, and
the double build stays the reference. In a float build a term whose largest
contribution is far below the resolution of the state it feeds cannot change
the result that float can hold, but it still costs a product, an addition
and a constant. :func:`add_single_rows` marks, per fused row, the terms a
float build leaves out, so the template prints that row twice (float and
double) only where something is left out; nothing changes for a model whose
terms all matter (the shipped topologies).

Range analysis, with the bounds the fault test already uses: state ``k`` is
within ``bound[k]`` (the fault bound, ``BOUND_MARGIN`` times the largest
state samples within their sensor limits reach), innovation ``j`` within
``limit[j] + sum_k |C[j, k]| bound[k]``; the known inputs have no stated
bound, so their terms are always kept. A term ``c v`` of the row of state
``i`` is left out when ``|c| range(v) <= SINGLE_TOLERANCE * bound[i]``:
with :data:`SINGLE_TOLERANCE` = 2^-40, every term left out moves the new
state by at most 2^-16 of a float ulp at its bound, so the float-double
difference the README states stays that of the float format itself. A row
whose own bound is the fallback for a state no measurement reaches (only
required to be finite) keeps all its terms.

The header keeps every term under AVX as well (``templates/observer.h.j2``):
there GCC's SLP vectoriser computes rows of equal shape several at a time,
which rows with different terms defeat (measured in the README, "Terms a
float build leaves out").
"""

from __future__ import annotations

import numpy as np

from .printing import add_trees

__all__ = ["SINGLE_TOLERANCE", "term_ranges", "single_terms", "add_single_rows"]

#: A term is left out of a float row when its largest contribution is at most
#: this fraction of the row's own state bound (2^-40: 2^-16 of a float ulp).
SINGLE_TOLERANCE = 2.0 ** -40


def term_ranges(bounds, limits, C) -> dict:
    """The largest |value| of each kind of term's variable, by (kind, index).

    Parameters
    ----------
    bounds : array_like
        The fault bound of each Kalman state.
    limits : array_like
        Each measured signal's sensor limit (output order).
    C : array_like
        The measurement matrix (outputs x states): innovation j is
        ``y_j - C[j] x``.

    Returns
    -------
    dict
        ``{("state", k): bound, ("innovation", j): range}``; inputs have none.
    """
    bounds = np.asarray(bounds, dtype=float)
    limits = np.asarray(limits, dtype=float)
    innovation = limits + np.abs(np.atleast_2d(np.asarray(C, dtype=float))) @ bounds
    ranges = {("state", k): float(b) for k, b in enumerate(bounds)}
    ranges.update({("innovation", j): float(r) for j, r in enumerate(innovation)})
    return ranges


def single_terms(terms, ranges, bound, tolerance=None) -> list:
    """The terms of one row that a float build keeps.

    Parameters
    ----------
    terms : list of dict
        The row's printed terms (``rfsea_gen.printing.terms``): ``kind``,
        ``index`` and the coefficient's magnitude as ``double`` text.
    ranges : dict
        :func:`term_ranges`; a variable without a range (an input) is kept.
    bound : float
        The bound of the state the row computes.
    tolerance : float, optional
        A term is left out when ``|c| range <= tolerance * bound``
        (default :data:`SINGLE_TOLERANCE`, read at each call).

    Returns
    -------
    list of dict
        The same term dicts, those that matter, in their order.
    """
    limit = (SINGLE_TOLERANCE if tolerance is None else tolerance) * float(bound)
    kept = []
    for t in terms:
        span = ranges.get((t["kind"], t["index"]))
        if span is None or not np.isfinite(span) or float(t["double"]) * span > limit:
            kept.append(t)
    return kept


def add_single_rows(kf_context: dict, bounds, limits, C, reached) -> dict:
    """Give each fused row of ``kf_context`` that a float build computes with
    fewer terms a ``single`` entry, ``{"terms", "tree"}``: the row without the
    terms float cannot hold (see the module docstring). The other rows are
    left as they are (no key), so a model whose terms all matter has the
    context, and the header, it had before.

    Parameters
    ----------
    kf_context : dict
        The template context's ``kf`` table, with its ``fused`` rows.
    bounds, limits, C : array_like
        As for :func:`term_ranges`.
    reached : array_like of bool
        Per state, whether its bound comes from the measurements (False: the
        fallback bound of an unreached state; its row keeps every term).

    Returns
    -------
    dict
        ``kf_context``, changed in place.
    """
    ranges = term_ranges(bounds, limits, C)
    for row in kf_context["fused"]:
        i = row["index"]
        kept = single_terms(row["terms"], ranges, bounds[i]) if reached[i] else row["terms"]
        if len(kept) < len(row["terms"]):
            row["single"] = add_trees({"terms": kept})
    return kf_context
