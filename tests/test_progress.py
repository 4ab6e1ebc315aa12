"""Progress: callbacks with sensible values, a bar on a terminal only, and no change
to any result."""

import sys
from dataclasses import replace

import numpy as np
import pytest

from rfsea_gen.profiles import profile
from rfsea_gen.progress import CHUNK, chunked, part, progress_bar
from rfsea_gen.simulate import CASES, simulate
from rfsea_gen.stage import SimulationOptions, simulate_stage


class Recorder:
    """A progress callable that keeps its calls."""

    def __init__(self):
        self.calls = []

    def __call__(self, done, total, text):
        self.calls.append((done, total, text))


def _fake_terminal(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)


# --------------------------------------------------------------------------- helpers


def test_chunked_covers_the_samples_in_order_and_reports_each_chunk():
    rec = Recorder()
    seen = [k for chunk in chunked(1234, rec, "run", size=500) for k in chunk]
    assert seen == list(range(1234))
    assert rec.calls == [(500, 1234, "run"), (1000, 1234, "run"), (1234, 1234, "run")]
    assert [k for chunk in chunked(3) for k in chunk] == [0, 1, 2]  # no progress: fine
    rec.calls.clear()
    assert list(chunked(0, rec)) == [] and rec.calls == []


def test_part_reports_progress_through_the_whole():
    rec = Recorder()
    second = part(rec, 1, 2)
    second(10, 100, "axis y")
    second(100, 100, "axis y")
    part(rec, 0, 3)(5, None, "unknown total")
    assert rec.calls == [(110, 200, "axis y"), (200, 200, "axis y"), (5, None, "unknown total")]
    assert part(None, 0, 2) is None


# --------------------------------------------------------------------------- the bar


def _use(bar):
    for k in range(1, 11):
        bar(k, 10, f"step {k}")


def test_silent_when_stderr_is_not_a_terminal(capfd):
    with progress_bar("work", 10) as bar:
        assert not bar.enabled
        _use(bar)
        bar.step("[1/2] topology")
    out, err = capfd.readouterr()
    assert out == err == ""


def test_bar_on_a_terminal(monkeypatch, capsys):
    _fake_terminal(monkeypatch)
    with progress_bar("work", 10, unit="sample") as bar:
        assert bar.enabled
        _use(bar)
        bar._bar.refresh()  # tqdm redraws at most every 0.2 s: draw the last state
        assert bar._bar.n == 10
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "work" in captured.err and "10/10" in captured.err and "sample" in captured.err
    assert captured.err.endswith("\r")  # the bar clears its line when done


def test_disabled_and_missing_tqdm_are_silent(monkeypatch, capsys):
    _fake_terminal(monkeypatch)
    with progress_bar("json output", 10, enabled=False) as bar:  # --json
        assert not bar.enabled
        _use(bar)
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm raises ImportError
    with progress_bar("no tqdm", 10) as bar:
        assert not bar.enabled
        _use(bar)
    assert capsys.readouterr().err == ""


def test_step_form_serves_the_report(monkeypatch, capsys):
    """``build_report(act, progress=bar.step)``: ``[k/n] label`` messages drive the bar."""
    _fake_terminal(monkeypatch)
    with progress_bar("report", unit="step") as bar:
        bar.step("[1/8] topology")
        assert (bar._bar.n, bar._bar.total) == (0, 8)
        bar.step("[6/8] simulation")
        assert bar._bar.n == 5
        bar._bar.refresh()
        bar.step("free text counts one more step")
    err = capsys.readouterr().err
    assert "report" in err and "simulation" in err and "5/8" in err


# --------------------------------------------------------------------------- library calls


@pytest.mark.parametrize("integrator", ["exact", "ivp"])
def test_simulate_reports_chunks_and_gives_the_same_result(shipped_actuator, integrator):
    act = shipped_actuator("rfsea")
    case = replace(CASES["paper-2"], duration=0.6, settle=0.1)
    rec = Recorder()
    with_progress = simulate(act.observers, act.model, case, progress=rec,
                             integrator=integrator)
    n = len(with_progress.t)
    # the exact integrator samples the whole run at once: one report, at the end
    chunks = list(range(CHUNK, n, CHUNK)) if integrator == "ivp" else []
    assert [done for done, _, _ in rec.calls] == chunks + [n]
    assert all(total == n and text == "paper-2: plant" for _, total, text in rec.calls)
    plain = simulate(act.observers, act.model, case, integrator=integrator)
    np.testing.assert_array_equal(with_progress.measurements, plain.measurements)
    for key in ("static", "efo", "kf"):
        np.testing.assert_array_equal(getattr(with_progress.estimates, key),
                                      getattr(plain.estimates, key))


@pytest.mark.parametrize("integrator", ["exact", "ivp"])
def test_stage_reports_both_axes_and_gives_the_same_result(shipped_actuator, integrator):
    act = shipped_actuator("rfsea")
    designs, ctl = act.observers, act.controller
    prof = replace(profile("paper-1", ctl), duration=0.3 if integrator == "ivp" else 1.2,
                   settle=0.1)
    options = SimulationOptions(integrator=integrator)
    m = ctl.mode("impedance-middle")
    rec = Recorder()
    runs = simulate_stage(designs, ctl, act.model, m, prof, options, progress=rec)
    n = len(runs["x"].t)
    done = [d for d, _, _ in rec.calls]
    assert done == sorted(done) and done[-1] == 2 * n
    assert all(total == 2 * n for _, total, _ in rec.calls)
    assert {text for _, _, text in rec.calls} == {"axis x", "axis y"}
    assert (n, 2 * n, "axis x") in rec.calls
    plain = simulate_stage(designs, ctl, act.model, m, prof, options)
    for axis in ("x", "y"):
        np.testing.assert_array_equal(runs[axis].torque, plain[axis].torque)
        np.testing.assert_array_equal(runs[axis].estimates.kf, plain[axis].estimates.kf)
        np.testing.assert_array_equal(runs[axis].measurements, plain[axis].measurements)


def test_library_prints_nothing_with_a_progress_callable(shipped_actuator, capfd):
    act = shipped_actuator("rfsea")
    case = replace(CASES["paper-1"], duration=0.2, settle=0.1)
    with progress_bar("simulate") as bar:  # stderr is not a terminal under pytest
        simulate(act.observers, act.model, case, progress=bar)
    assert capfd.readouterr() == ("", "")
