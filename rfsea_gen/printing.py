"""Print numbers, rows and sums as the templates write them.

Everything the generated files contain as a number is printed here, once,
so a value reads back exactly: ``literal`` for doubles, ``literal_single``
for the float32 twin of each C constant. ``terms`` turns a matrix row into
printed terms and ``add_trees`` gives each such row its addition order;
``linear_combination`` prints a row's terms as a sum in that order, with the
signs folded into the additions, given how the target language spells one
product.

Notes
-----
Nothing here knows a template's variable names or the context's layout:
:mod:`rfsea_gen.context` decides what is printed, :mod:`rfsea_gen.render`
registers ``linear_combination`` for the templates.
"""

from __future__ import annotations

import heapq
from typing import Callable

import numpy as np

__all__ = ["literal", "literal_single", "comment_text", "matrix_literals", "terms", "add_trees",
           "linear_combination", "linear_text", "state_combination"]


def literal(value: float) -> str:
    """Shortest text that reads back as the same double."""
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"cannot print a non-finite constant ({value})")
    text = repr(value + 0.0)  # + 0.0 turns -0.0 into 0.0
    return text if any(c in text for c in ".en") else text + ".0"


def literal_single(value: float) -> str:
    """Shortest text that reads back as the float32 nearest to ``value``."""
    with np.errstate(over="ignore"):    # refused just below, in one line
        single = np.float32(value)
    if not np.isfinite(single):
        raise ValueError(f"constant {value!r} overflows single precision")
    text = np.format_float_scientific(single, unique=True, trim="-", exp_digits=2)
    mantissa, exponent = text.split("e")
    mantissa = mantissa if "." in mantissa else mantissa + ".0"
    return f"{mantissa}e{exponent}" if int(exponent) else mantissa


def comment_text(text: str) -> str:
    """Text safe in a C block comment and a Python docstring.

    Defence in depth: topology.py already refuses such text in descriptions.
    """
    text = "".join(c if 32 <= ord(c) < 127 else "?" for c in str(text))
    for bad, good in (("*/", "* /"), ("/*", "/ *"), ("\\", "/"), ('"' * 3, "'" * 3),
                      ("{", "("), ("}", ")")):
        text = text.replace(bad, good)
    while "??" in text:   # a trigraph (??/ is a backslash) in a C comment: break it up
        text = text.replace("??", "? ?")
    return text


def matrix_literals(matrix) -> list:
    return [[literal(v) for v in row] for row in np.atleast_2d(matrix)]


# --------------------------------------------------------------------------- terms and sums


def terms(row, kind, names=None):
    """Nonzero coefficients of a row as printed terms.

    Each term names its variable by ``kind`` (state, innovation, input,
    measured, filter) and ``index`` (and ``name`` where it has one), so each
    template can spell it in its own language.
    """
    out = []
    for index, value in enumerate(row):
        if value == 0:
            continue
        out.append({"kind": kind, "index": index, "name": names[index] if names else "",
                    "negative": bool(value < 0), "one": bool(abs(value) == 1.0),
                    "double": literal(abs(value)), "single": literal_single(abs(value))})
    return out


#: When each kind of term is ready within one step, in operation latencies:
#: inputs and samples are known before the step starts, states are carried
#: over from the previous step, the innovation costs one subtraction.
_READY = {"input": -2, "measured": -2, "state": 0, "filter": 0, "innovation": 1}


def _sum_tree(terms) -> object:
    """The order of additions that finishes a sum soonest, as nested index pairs.

    Each term is ready after its own inputs and its multiplication; the two
    earliest partial sums are added first (Huffman's rule on ready times), so
    a step's dependency chain through the states is as short as it can be.
    The order is fixed by the parentheses the templates print: IEEE
    arithmetic never reorders it. Ties go by position, so output is stable.
    """
    heap = [(_READY.get(t["kind"], 0) + (0 if t["one"] else 1), k, k)
            for k, t in enumerate(terms)]
    heapq.heapify(heap)
    order = len(terms)
    while len(heap) > 1:
        t1, _, a = heapq.heappop(heap)
        t2, _, b = heapq.heappop(heap)
        heapq.heappush(heap, (max(t1, t2) + 1, order, [a, b]))
        order += 1
    return heap[0][2] if heap else None


def add_trees(value):
    """Give every row with ``terms`` its addition order ``tree``."""
    if isinstance(value, dict):
        if "terms" in value:
            value["tree"] = _sum_tree(value["terms"])
        for v in value.values():
            add_trees(v)
    elif isinstance(value, list):
        for v in value:
            add_trees(v)
    return value


def linear_combination(terms: list, tree, spell: Callable[[dict], str], zero: str) -> str:
    """A sum of printed terms, its additions in the order of ``tree``.

    Parameters
    ----------
    terms : list of dict
        Terms as ``terms`` prints them (at least ``negative``).
    tree : int, list or None
        The addition order: a term index, or a list whose children are
        added left to right (``_sum_tree`` gives pairs). A nested list is
        parenthesised, so the text fixes the order (IEEE arithmetic never
        reassociates). None adds all terms left to right, unparenthesised.
    spell : callable
        One term's product without its sign (magnitude times variable) in
        the target language; the templates pass a macro.
    zero : str
        What an empty sum prints.

    Returns
    -------
    str
        The sum, a negative term folded into the addition before it
        (``a - b``, not ``a + -b``) or negated when it comes first (``-a``).
        C and Python spell sums, signs and parentheses alike: the target
        language only shows in ``spell`` and ``zero``.
    """
    def node(tree, top):
        if isinstance(tree, int):
            return ("-" if terms[tree]["negative"] else "") + spell(terms[tree])
        text = node(tree[0], False)
        for child in tree[1:]:
            if isinstance(child, int) and terms[child]["negative"]:
                text += " - " + spell(terms[child])
            else:
                text += " + " + node(child, False)
        return text if top else f"({text})"

    if not terms:
        return zero
    return node(list(range(len(terms))) if tree is None else tree, True)


def linear_text(row, names):
    """``c0*a + c1*b`` for the nonzero coefficients of ``row`` (for comments)."""
    terms = [{"negative": bool(v < 0), "text": f"{literal(abs(v))}*{n}"}
             for v, n in zip(row, names) if v != 0]
    return linear_combination(terms, None, lambda t: t["text"], "0")


def state_combination(v, states, tiny=1e-6) -> str:
    """A state direction as a readable combination: the largest entry scaled
    to 1, entries below ``tiny`` of it left out ("F_1 + F_2", "x_a - 0.5*x_b")."""
    v = np.asarray(v)
    k = int(np.argmax(np.abs(v)))
    v = v / v[k]
    v = v.real if np.allclose(v.imag, 0, atol=tiny) else v
    text = ""
    for c, name in zip(v, states):
        if abs(c) < tiny:
            continue
        c = complex(c) if np.iscomplexobj(v) else float(c)
        if isinstance(c, float):
            sign, mag = ("-" if c < 0 else "+"), abs(c)
            term = str(name) if np.isclose(mag, 1, rtol=1e-6) else f"{mag:.3g}*{name}"
            text += f" {sign} {term}" if text else ("-" if sign == "-" else "") + term
        else:
            term = f"({c.real:.3g}{c.imag:+.3g}j)*{name}"
            text += f" + {term}" if text else term
    return text
