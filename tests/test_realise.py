"""rfsea_gen.realise: the fused Kalman rows a float build computes.

* the range analysis: innovations span their sensor limit plus the states they
  subtract; a term is left out only below the tolerance of its row's bound,
  never a known input's, never in the row of an unreached state;
* the shipped topologies' float steps are printed as before (every term
  matters);
* (slow) an 8-mass chain, whose zero-order hold couples distant masses by
  terms down to 1e-28: its float build leaves out about a fifth of the terms
  and stays as close to the double build as the float build with every term.
"""

import importlib.util
import sys

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen import realise

from harness import (DERIVE, LANGUAGES, ROOT, SHIPPED, WARNINGS, Harness, compiler, read_rows,
                     run, synthetic_columns, write_rows)

_spec = importlib.util.spec_from_file_location("bench_percall_chain", ROOT / "bench" / "percall.py")
percall = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = percall   # its dataclasses look their module up there
_spec.loader.exec_module(percall)


def _term(kind, index, coefficient):
    return {"kind": kind, "index": index, "name": "", "negative": coefficient < 0,
            "one": abs(coefficient) == 1.0, "double": repr(abs(coefficient)),
            "single": repr(abs(coefficient))}


def test_innovations_span_their_limit_and_the_states_they_subtract():
    ranges = realise.term_ranges([2.0, 3.0, 5.0], [7.0], [[1.0, 0.0, -2.0]])
    assert ranges == {("state", 0): 2.0, ("state", 1): 3.0, ("state", 2): 5.0,
                      ("innovation", 0): 7.0 + 2.0 + 10.0}


@pytest.mark.parametrize("factor,kept", [(0.5, False), (1.0, False), (2.0, True)])
@pytest.mark.parametrize("kind", ["state", "innovation"])
def test_a_term_is_left_out_only_at_or_below_the_tolerance(factor, kept, kind):
    bound, span = 4.0, 8.0
    coefficient = factor * realise.SINGLE_TOLERANCE * bound / span
    ranges = {(kind, 0): span, ("state", 1): 1.0}
    terms = [_term(kind, 0, coefficient), _term("state", 1, 1.0)]
    out = realise.single_terms(terms, ranges, bound)
    assert (terms[0] in out) is kept and terms[1] in out


def test_known_inputs_are_always_kept():
    terms = [_term("input", 0, 1e-300), _term("state", 0, 1.0)]
    assert realise.single_terms(terms, {("state", 0): 1.0}, 1.0) == terms


def _fused(rows):
    return {"fused": [{"index": i, "terms": terms} for i, terms in enumerate(rows)]}


def test_rows_are_marked_only_where_a_term_is_left_out():
    tiny = realise.SINGLE_TOLERANCE / 4
    kf = _fused([[_term("state", 0, 1.0), _term("state", 1, tiny)],
                 [_term("state", 1, 1.0), _term("state", 0, 0.5)],
                 [_term("state", 2, 1.0), _term("state", 0, tiny)]])
    realise.add_single_rows(kf, [1.0, 1.0, 1.0], [], np.zeros((0, 3)), [True, True, False])
    first, second, unreached = kf["fused"]
    assert [t["index"] for t in first["single"]["terms"]] == [0]
    assert first["single"]["tree"] == 0          # its own addition order (one term)
    assert "single" not in second
    assert "single" not in unreached             # only required to be finite: all kept


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_float_steps_keep_every_term(name):
    ctx = rfsea_gen.load(DERIVE / f"{name}.toml").context()
    assert not any("single" in row for row in ctx["kf"]["fused"])


# --------------------------------------------------------------------------- the chain

def _chain(tmp_path, tolerance, monkeypatch):
    """The 8-mass chain generated under ``tmp_path/<tolerance>``; (dir, module)."""
    source = tmp_path / "chain8.toml"
    source.write_text(percall.chain_topology(8))
    monkeypatch.setattr(realise, "SINGLE_TOLERANCE", tolerance)
    out = tmp_path / f"t{tolerance!r}"
    rfsea_gen.load(source).write(out)
    spec = importlib.util.spec_from_file_location(f"chain8_{len(str(out))}",
                                                  out / "chain8" / "chain8_observer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return out / "chain8", module


def _estimates(directory, module, columns, real, tmp_path):
    """The fused KF step's estimates over ``columns``, built in ``real``."""
    source = tmp_path / f"{directory.parent.name}_{real}.c"
    source.write_text(Harness("chain8", module).main())
    binary = source.with_suffix("")
    run([compiler("c"), *LANGUAGES["c"], "-O2", *WARNINGS, f"-DCHAIN8_REAL={real}", "-I",
         directory, source, "-o", binary])
    rows, out = write_rows(tmp_path / "rows.bin", columns), tmp_path / f"{source.stem}.out"
    run([binary, rows, out], timeout=120)
    return read_rows(out, 3)[:, 0]


def test_the_chain_leaves_out_terms_float_cannot_hold(tmp_path, monkeypatch):
    directory, _ = _chain(tmp_path, realise.SINGLE_TOLERANCE, monkeypatch)
    text = (directory / "chain8_observer.h").read_text()
    assert text.count("float leaves out the terms") >= 8


@pytest.mark.slow
def test_the_chain_in_float_is_as_accurate_without_them(tmp_path, monkeypatch):
    pruned, module = _chain(tmp_path, realise.SINGLE_TOLERANCE, monkeypatch)
    full, _ = _chain(tmp_path, 0.0, monkeypatch)
    assert "float leaves out the terms" not in (full / "chain8_observer.h").read_text()
    steps = {y: 1e-6 for y in module.MEASURED}
    columns = synthetic_columns(module, steps, n=20_000)
    double = _estimates(full, module, columns, "double", tmp_path)
    np.testing.assert_array_equal(double, _estimates(pruned, module, columns, "double", tmp_path))
    err_full = np.max(np.abs(_estimates(full, module, columns, "float", tmp_path) - double))
    err_pruned = np.max(np.abs(_estimates(pruned, module, columns, "float", tmp_path) - double))
    # the terms left out move each state by 2^-40 of its bound per step: what is
    # left is float rounding, which differs between the two sums by chance only
    # (measured: 8.3 mN without them, 8.9 mN with them, on estimates up to 61 N)
    assert err_pruned <= 1.5 * err_full + 1e-6 * np.max(np.abs(double)), (err_pruned, err_full)
