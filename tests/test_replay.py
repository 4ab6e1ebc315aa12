"""Replaying logs through the generated observers: against the plant, the C header,
missing samples, the error figures and the command line."""

import json
import sys

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen.cli import main
from rfsea_gen.logs import log_for, read_log
from rfsea_gen.plant import plant_discretisation, plant_io, quantise, sensor_steps
from rfsea_gen.replay import error_figures, lag, observer_module, replay

from harness import DERIVE, Harness, compile_harness, read_rows, relative_error, run_binary, \
    write_rows
from topologies import ROTARY

SUBSTEPS = 4
#: (force amplitude, torque amplitude, unrecorded torque noise) in each topology's units
SIGNALS = {"fsea": (50.0, 0.0552, 2e-3), "rotary_joint": (2.0, 0.05, 2e-3)}


@pytest.fixture(scope="module")
def actuators(tmp_path_factory, shipped_actuator):
    path = tmp_path_factory.mktemp("topology") / "rotary_joint.toml"
    path.write_text(ROTARY)
    return {"fsea": shipped_actuator("fsea"), "rotary_joint": rfsea_gen.load(path)}


def plant_columns(act, seconds=2.0, seed=0):
    """A run of the plant (exactly discretised; the force linear between fine-grid
    points) under a torque the log records and torque noise it does not, read by
    the quantised encoders: ``(t, {column: samples})`` with the true force as ``F_true``."""
    designs, model = act.observers, act.model
    sampled = plant_io(model, model)
    ts = designs.kalman.sample_time
    step = plant_discretisation(sampled, ts, SUBSTEPS)
    Phi, Gam = step.Phi, step.Gamma
    n = int(round(seconds / ts))
    force_amp, torque_amp, noise = SIGNALS[act.name]

    def force(t):
        return force_amp * (np.sin(2 * np.pi * t) + 0.3 * np.sin(2 * np.pi * 3.7 * t + 1))

    t = np.arange(n) * ts
    drive = step.drive(force, ts, n)
    torque = torque_amp * np.sin(2 * np.pi * 8 * t)
    applied = torque + np.random.default_rng(seed).normal(0, noise, n)
    states, x = np.empty((n, len(Phi))), np.zeros(len(Phi))
    for k in range(n):
        states[k] = x
        x = Phi @ x + Gam * applied[k] + drive[k]
    y = quantise(sampled.measure(states), sensor_steps(designs))
    columns = {name: torque if j == 0 else np.zeros(n) for j, name in enumerate(model.inputs)}
    columns.update({name: y[:, j] for j, name in enumerate(model.outputs)})
    columns["F_true"] = force(t)
    return t, columns


def log_text(act, t, columns):
    """CSV with a unit row, every number written to round-trip."""
    units = ["s"] + [act.topology.unit_text(c) if c != "F_true" else
                     act.topology.unit_text(act.model.estimated[0]) for c in columns]
    rows = np.column_stack([t, *columns.values()])
    lines = [",".join(["t", *columns]), ",".join(units)]
    lines += [",".join("" if np.isnan(v) else repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def write_log(act, tmp_path, t, columns, name="log.csv"):
    path = tmp_path / name
    path.write_text(log_text(act, t, columns))
    return path


@pytest.fixture(scope="module")
def runs(actuators, tmp_path_factory):
    """Per topology: the log with missing samples and its replay against F_true, and
    the replay of the log without them."""
    out = {}
    for name, act in actuators.items():
        t, columns = plant_columns(act)
        directory = tmp_path_factory.mktemp(name)
        clean = replay(act, log_for(act, write_log(act, directory, t, columns, "clean.csv")),
                       reference="F_true")
        measured = act.model.outputs
        columns[measured[0]][[700, 701]] = np.nan       # a dropped encoder read
        columns[measured[-1]][1200] = np.nan
        columns[act.model.inputs[0]][900] = np.nan      # a lost torque command
        log = log_for(act, write_log(act, directory, t, columns))
        out[name] = (log, replay(act, log, reference="F_true"), clean)
    return out


NAMES = list(SIGNALS)


@pytest.mark.parametrize("name", NAMES)
def test_the_replayed_observers_track_the_plants_force(name, runs, actuators):
    _, _, result = runs[name]
    act = actuators[name]
    assert result.estimated == act.model.estimated[0]
    assert result.unit == act.topology.unit_text(result.estimated)
    assert result.sample_time == pytest.approx(act.observers.kalman.sample_time)
    amplitude = SIGNALS[name][0]
    for obs in ("kf", "efo"):
        e = result.observers[obs].errors
        assert e.rms < 0.15 * amplitude and e.max_abs < 0.5 * amplitude, (obs, e)
        assert 0 <= e.lag_s <= 0.03, (obs, e)   # the EFO's 25 Hz Q filter lags ~13 ms


@pytest.mark.parametrize("name", NAMES)
def test_missing_samples_raise_the_status_flags_and_skip_the_correction(name, runs, actuators):
    log, result, _ = runs[name]
    bits = result.status_bits
    for obs in ("kf", "efo"):
        status = result.observers[obs].status
        assert set(np.flatnonzero(status & bits["STATUS_MEASUREMENT"])) == {700, 701, 1200}
    assert list(np.flatnonzero(result.observers["kf"].status & bits["STATUS_INPUT"])) == [900]
    assert not np.any(result.observers["efo"].status & bits["STATUS_INPUT"])
    efo = result.estimate("efo")
    assert efo[700] == efo[701] == efo[699] and efo[1200] == efo[1199]   # held
    # the KF's estimate at a skipped sample is the prediction x[k|k-1]
    module = observer_module(actuators[name])
    kf = module.KalmanFilter()
    u = np.column_stack([log.column(c) for c in module.INPUTS])
    y = np.column_stack([log.column(c) for c in module.MEASURED])
    for k in range(700):
        kf.step(*u[k], *y[k])
    predicted = kf.x[list(module.STATES).index(result.estimated)]
    assert result.estimate("kf")[700] == predicted != kf.update(*np.nan_to_num(y[700]))
    # a lost torque is taken as zero
    zeroed = dict(log.columns)
    zeroed[module.INPUTS[0]] = np.where(np.isnan(u[:, 0]), 0.0, u[:, 0])
    again = replay(actuators[name], type(log)(log.path, log.t, zeroed, log.units,
                                              log.sample_time, log.jitter))
    np.testing.assert_array_equal(again.estimate("kf"), result.estimate("kf"))
    assert again.observers["kf"].flagged(bits["STATUS_INPUT"]) == 0


def test_error_figures_on_a_constructed_case():
    rng = np.random.default_rng(1)
    ts = 5e-4
    reference = np.convolve(rng.normal(size=4000), np.ones(40) / 40, mode="same")
    for k in (0, 3, 17, -5):
        late = np.roll(reference, k)       # late[n] = reference[n - k]: late by k samples
        assert lag(late, reference) == k
        assert error_figures(late, reference, ts).lag_s == pytest.approx(k * ts)
    estimate = reference + 0.5
    estimate[10] += 2.0
    reference_gaps = reference.copy()
    reference_gaps[[20, 30]] = np.nan      # reference samples missing: left out
    e = error_figures(estimate, reference_gaps, ts)
    assert e.max_abs == pytest.approx(2.5)
    assert e.rms == pytest.approx(np.sqrt((3998 * 0.25 + 2.5 ** 2 - 0.25) / 3998))
    assert e.lag_s == 0
    nothing = error_figures(estimate, np.full(4000, np.nan), ts)
    assert np.isnan(nothing.rms) and nothing.as_dict() == dict.fromkeys(
        ["rms", "max_abs", "lag_s"])                       # valid JSON: null, not NaN


def test_a_reference_shifted_from_the_estimate_gives_its_lag(runs, actuators):
    log, result, _ = runs["fsea"]
    k = 7
    columns = dict(log.columns)
    columns["F_late"] = np.roll(result.estimate("kf"), -k)   # estimate late by k samples
    shifted = type(log)(log.path, log.t, columns, log.units, log.sample_time, log.jitter)
    e = replay(actuators["fsea"], shifted, reference="F_late").observers["kf"].errors
    assert e.lag_s == pytest.approx(k * log.sample_time)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_replay_equals_the_generated_c_header(name, runs, actuators, tmp_path):
    log, result, _ = runs[name]
    act = actuators[name]
    module = observer_module(act)
    # the rendered header beside the harness source, which includes it first
    (tmp_path / f"{name}_observer.h").write_text(act.render()[f"{name}/{name}_observer.h"])
    binary, _ = compile_harness(Harness(name, module).main(), tmp_path, "replay", name)
    rows = np.column_stack([log.column(c) for c in (*module.INPUTS, *module.MEASURED)])
    run_binary(binary, write_rows(tmp_path / "in.bin", rows), tmp_path / "out.bin")
    c = read_rows(tmp_path / "out.bin", 3)
    assert c.shape[0] == rows.shape[0]
    assert relative_error(result.estimate("kf"), c[:, 0]) < 1e-9
    assert relative_error(result.estimate("efo"), c[:, 1]) < 1e-9
    assert relative_error(result.estimate("kf"), c[:, 2]) < 1e-9   # split update/predict


# --------------------------------------------------------------------------- command line


@pytest.fixture(scope="module")
def fsea_log(actuators, tmp_path_factory):
    act = actuators["fsea"]
    t, columns = plant_columns(act, seconds=1.0)
    return write_log(act, tmp_path_factory.mktemp("cli"), t, columns)


def test_cli_json_has_the_figures_only_with_a_reference(fsea_log, capsys):
    topology = str(DERIVE / "fsea.toml")
    assert main(["replay", topology, str(fsea_log), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 1000 and out["sample_time"] == pytest.approx(1e-3)
    assert out["jitter"] < 1e-6 and out["reference"] is None
    assert out["estimated"] == "F_ext" and out["unit"] == "N"
    assert set(out["observers"]) == {"kf", "efo"}
    for figures in out["observers"].values():
        assert figures["rms"] is figures["max_abs"] is figures["lag_s"] is None
        assert figures["flagged"] == {"STATUS_MEASUREMENT": 0, "STATUS_INPUT": 0,
                                      "STATUS_RANGE": 0, "STATUS_STATE": 0}
    assert main(["replay", topology, str(fsea_log), "--json", "--reference", "F_true"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reference"] == "F_true"
    for figures in out["observers"].values():
        assert {"rms", "max_abs", "lag_s"} <= set(figures)
        assert 0 < figures["rms"] < 5 and figures["max_abs"] > figures["rms"]


def test_cli_writes_the_estimates_and_a_plot(fsea_log, actuators, tmp_path, capsys):
    out, plot = tmp_path / "est.csv", tmp_path / "replay.png"
    assert main(["replay", str(DERIVE / "fsea.toml"), str(fsea_log), "--reference", "F_true",
                 "--out", str(out), "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    assert "1000 samples" in text and "F_ext [N]" in text and "against F_true: RMS" in text
    assert out.read_text().splitlines()[:2] == ["t,kf_F_ext,efo_F_ext", "s,N,N"]
    est = read_log(out, needed=("kf_F_ext", "efo_F_ext"), units={"kf_F_ext": "N"})
    expected = replay(actuators["fsea"], log_for(actuators["fsea"], fsea_log))
    np.testing.assert_array_equal(est.column("kf_F_ext"), expected.estimate("kf"))
    np.testing.assert_array_equal(est.column("efo_F_ext"), expected.estimate("efo"))
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_plot_labels_use_the_topologys_unit(runs):
    _, result, _ = runs["rotary_joint"]
    from rfsea_gen.replay import figure

    fig = figure(result)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["tau_ext [N*m]", "error [N*m]"]


@pytest.mark.parametrize("edit, words", [
    (lambda lines: lines[:5] + ["0.004,0.1,abc,0,1"] + lines[6:], "row 6, column theta_m: "
                                                                  "not a number: 'abc'"),
    (lambda lines: [lines[0].replace("x_s", "x_q")] + lines[1:], "missing column x_s"),
    (lambda lines: [lines[0], lines[1].replace(",m,", ",mN,")] + lines[2:],
     "row 2, column x_s: unit 'mN' has dimension N"),
    (lambda lines: lines[:2] + lines[2::2], "sample time is 0.002 s but the topology's is "
                                            "0.001 s"),
])
def test_cli_bad_logs_exit_2_with_one_line(fsea_log, tmp_path, capsys, edit, words):
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(edit(fsea_log.read_text().splitlines())) + "\n")
    out = tmp_path / "est.csv"
    assert main(["replay", str(DERIVE / "fsea.toml"), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"rfsea-gen: error: {bad}: ")
    assert words in err
    assert not out.exists()


def test_cli_unknown_reference_is_a_usage_error(fsea_log, capsys):
    assert main(["replay", str(DERIVE / "fsea.toml"), str(fsea_log), "--reference",
                 "F_load"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("rfsea-gen: error: --reference: F_load: not a column of ")
    assert "(it has tau_m, theta_m, x_s, F_true)" in err


def test_cli_plot_without_matplotlib_is_one_line_before_any_work(fsea_log, tmp_path,
                                                                 monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib fails
    plot = tmp_path / "replay.png"
    assert main(["replay", str(DERIVE / "fsea.toml"), str(fsea_log), "--plot", str(plot)]) == 2
    assert "needs matplotlib" in capsys.readouterr().err and not plot.exists()


def _with_cells(log_path, tmp_path, column, rows, value):
    """The log with ``column`` set to ``value`` on the data ``rows`` (0-based)."""
    lines = log_path.read_text().splitlines()
    header = lines[0].split(",")
    j = header.index(column)
    first = 2 if not lines[1].split(",")[0].replace(".", "").isdigit() else 1
    for k in rows:
        cells = lines[first + k].split(",")
        cells[j] = value
        lines[first + k] = ",".join(cells)
    out = tmp_path / "edited.csv"
    out.write_text("\n".join(lines) + "\n")
    return out


def test_an_absurd_sample_restarts_the_filters_and_is_flagged(fsea_log, tmp_path, capsys):
    """A finite but absurd torque would send the observers to infinity: the
    generated filters restart at rest instead, and the replay counts the flag."""
    bad = _with_cells(fsea_log, tmp_path, "tau_m", [6], "1e308")
    assert main(["replay", str(DERIVE / "fsea.toml"), str(bad), "--reference", "F_true",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    flagged = result["observers"]["kf"]["flagged"]
    assert flagged["STATUS_STATE"] >= 1 and flagged["STATUS_RANGE"] == 0
    assert result["observers"]["kf"]["rms"] is not None   # finite figures


def test_a_sample_beyond_its_sensor_limit_is_flagged(fsea_log, tmp_path, capsys):
    bad = _with_cells(fsea_log, tmp_path, "x_s", [10], "1e30")
    assert main(["replay", str(DERIVE / "fsea.toml"), str(bad), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    for observer in ("kf", "efo"):
        assert result["observers"][observer]["flagged"]["STATUS_RANGE"] == 1


def test_a_reference_without_a_finite_sample_is_refused(fsea_log, tmp_path, capsys):
    bad = _with_cells(fsea_log, tmp_path, "F_true", range(1000), "nan")
    assert main(["replay", str(DERIVE / "fsea.toml"), str(bad), "--reference", "F_true"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "column F_true: has no finite sample" in err


def test_outputs_never_replace_what_is_not_a_regular_file(fsea_log, tmp_path, capsys):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    assert main(["replay", str(DERIVE / "fsea.toml"), str(fsea_log), "--out", str(fifo)]) == 2
    assert "cannot write: not a regular file" in capsys.readouterr().err
    assert not fifo.is_file() and fifo.exists()


@pytest.mark.slow
def test_a_model_held_at_an_operating_point_replays_its_deviations(tmp_path):
    """A pendulum SEA held at 0.5 rad: its log holds the absolute angles and the
    holding torque; the KF and the EFO read the deviations from the point (Y0,
    U0), the EKF the log as it is, and all three follow the nonlinear plant's
    force as in the simulation of the same run."""
    from rfsea_gen.simulate import Case, simulate
    from topologies import pendulum_sea

    path = tmp_path / "pendulum_sea.toml"
    path.write_text(pendulum_sea())
    act = rfsea_gen.load(path)
    case = Case("swing", "a swing", force_amplitude=0.5, force_hz=0.6,
                torque_amplitude=0.02, torque_hz=3.0, duration=3.0, settle=0.0)
    sim = simulate(act.observers, act.model, case, derivation=act.derivation)
    module = observer_module(act)
    assert abs(module.U0[0]) > 1.0 and abs(module.Y0[1] - 0.5) < 1e-12   # held at 0.5 rad
    absolute = sim.measurements + module.Y0
    torque = case.torque(sim.t) + module.U0[0]
    columns = {"tau_m": torque, "theta_m": absolute[:, 0], "theta_l": absolute[:, 1],
               "F_true": sim.true_force}
    log = log_for(act, write_log(act, tmp_path, sim.t, columns))
    result = replay(act, log, "F_true")
    for name, simulated in (("kf", sim.rms.kf), ("efo", sim.rms.efo), ("ekf", sim.ekf_rms)):
        assert result.observers[name].errors.rms == pytest.approx(simulated, rel=1e-6), name
