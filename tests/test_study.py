"""Design studies: draws, choices, refusals, workers, Dask, and the command line."""

import json
import math

import numpy as np
import pytest

from rfsea_gen.cli import main
from rfsea_gen.errors import StudyError
from rfsea_gen.simulate import CASES, simulate
from rfsea_gen.study import (column, csv_text, draw_errors, read_study, run_study,
                             shipped_study, summary)
from rfsea_gen.study import execute as execute_mod

from harness import DERIVE
from topologies import ROTARY, rotary_controlled

STUDY = """
[study]
description = "rotary joint: link inertia and spring stiffness off"
design = "rotary_joint.toml"
plant = "rotary_joint.toml"
draws = {draws}
seed = 7

[scenario]
{scenario}

[errors]
J_l = {{ distribution = "uniform", relative = 0.3 }}
K_t = {{ distribution = "normal", relative = {k_spread} }}

[choices]
{choices}
"""


def write_study(tmp_path, draws=12, scenario='case = "paper-2"', k_spread=0.1,
                choices='q_cutoff_hz = [10.0, 40.0]\ncounts = { theta_m = [1024, 4096] }',
                name="rotary.toml"):
    (tmp_path / "rotary_joint.toml").write_text(ROTARY)
    path = tmp_path / name
    path.write_text(STUDY.format(draws=draws, scenario=scenario, k_spread=k_spread,
                                 choices=choices))
    return path


@pytest.fixture(scope="module")
def rotary_run(tmp_path_factory):
    study = read_study(write_study(tmp_path_factory.mktemp("study")))
    return run_study(study)


# --------------------------------------------------------------------------- draws


def test_every_draw_of_every_combination_is_a_row(rotary_run):
    study = rotary_run.study
    assert study.runs == 12 * 4 and len(rotary_run.rows) == study.runs
    assert [c.key for c in study.choices] == ["q_cutoff_hz", "counts.theta_m"]
    assert study.heatmap == ("q_cutoff_hz", "counts.theta_m")
    assert set(column(rotary_run, "status")) == {"ok"}
    for key in ("rms.kf", "rms.efo", "rms.static", "peak.kf", "kf.slowest_pole_hz"):
        assert np.all(np.isfinite(column(rotary_run, key))), key


def test_a_draw_is_its_plant_with_the_draws_errors(rotary_run, tmp_path):
    """Row for draw 3 = simulate() on a plant built by hand from the draw's errors."""
    import rfsea_gen
    study = rotary_run.study
    errors = draw_errors(study, 3)
    assert set(errors) == {"J_l", "K_t"} and abs(errors["J_l"]) <= 0.3
    path = tmp_path / "rotary_joint.toml"
    path.write_text(ROTARY)
    nominal = rfsea_gen.load(path)
    plant = rfsea_gen.load(path, J_l=0.05 * (1 + errors["J_l"]),
                           K_t=300.0 * (1 + errors["K_t"])).model
    # the first combination: q cutoff 10 Hz, 1024 counts per revolution on theta_m
    designs = rfsea_gen.load(path).observers
    spec = designs.spec
    from dataclasses import replace
    from rfsea_gen.observers import design
    steps = dict(spec.sensor_steps, theta_m=2 * math.pi / 1024)
    top = replace(nominal.topology, observer=replace(spec, q_cutoff_hz=10.0, sensor_steps=steps))
    mine = simulate(design(top, nominal.model), plant, CASES["paper-2"])
    row = next(r for r in rotary_run.rows if r["draw"] == 3 and r["q_cutoff_hz"] == 10.0
               and r["counts.theta_m"] == 1024)
    for key in ("static", "efo", "kf"):
        assert row[f"rms.{key}"] == pytest.approx(getattr(mine.rms, key), rel=1e-6)


def test_choices_change_the_errors_they_should(rotary_run):
    kf = column(rotary_run, "rms.efo")
    cutoff = column(rotary_run, "q_cutoff_hz")
    # a slower Q filter lags the 1 Hz force more: a larger EFO error in every draw
    assert np.all(kf[cutoff == 10.0] > kf[cutoff == 40.0])


def test_other_chunks_change_the_table_only_by_rounding(rotary_run):
    """Draws are batched per task: a task of other size sums in another order."""
    again = run_study(rotary_run.study, chunk=5)
    assert [r["draw"] for r in again.rows] == [r["draw"] for r in rotary_run.rows]
    for key in ("rms.kf", "rms.efo", "peak.kf", "error.K_t"):
        np.testing.assert_allclose(column(again, key), column(rotary_run, key), rtol=1e-9)


def test_two_workers_give_the_table_of_one(rotary_run):
    two = run_study(rotary_run.study, workers=2)
    assert two.workers == 2
    assert csv_text(two) == csv_text(rotary_run)


def test_another_seed_gives_other_draws(tmp_path, rotary_run):
    path = write_study(tmp_path)
    path.write_text(path.read_text().replace("seed = 7", "seed = 8"))
    other = read_study(path)
    assert draw_errors(other, 0) != draw_errors(rotary_run.study, 0)


# --------------------------------------------------------------------------- failures


def test_a_draw_that_cannot_be_built_is_recorded_with_its_reason(tmp_path):
    """K_t off by N(0, 1.5): some draws flip its sign; they are refused, not lost."""
    run = run_study(read_study(write_study(tmp_path, draws=20, k_spread=1.5, choices="")))
    status = column(run, "status")
    assert len(status) == 20 and "refused" in set(status) and "ok" in set(status)
    refused = [r for r in run.rows if r["status"] == "refused"]
    assert all("errors.K_t" in r["reason"] and "another sign" in r["reason"] for r in refused)
    assert all(math.isnan(r["rms.kf"]) for r in refused)
    assert all(draw_errors(run.study, r["draw"])["K_t"] <= -1 for r in refused)
    s = summary(run)["designs"]["rotary_joint"]
    assert s["refused"] == len(refused) and s["ok"] == 20 - len(refused)


def test_an_impossible_design_refuses_its_combination_only(tmp_path):
    # 1 kHz is above the 1 kHz Nyquist frequency of the 0.5 ms sample time
    run = run_study(read_study(write_study(tmp_path, draws=3,
                                           choices="q_cutoff_hz = [20.0, 1000.0]")))
    status, cutoff = column(run, "status"), column(run, "q_cutoff_hz")
    assert set(status[cutoff == 20.0]) == {"ok"}
    assert set(status[cutoff == 1000.0]) == {"refused"}
    reasons = {r["reason"] for r in run.rows if r["status"] == "refused"}
    assert len(reasons) == 1 and "Nyquist" in reasons.pop()


def test_a_task_that_raises_keeps_its_draws(tmp_path, monkeypatch):
    study = read_study(write_study(tmp_path, draws=6, choices=""))

    def broken(task):
        if task.start == 0:
            raise RuntimeError("worker lost")
        return real(task)
    real = execute_mod.evaluate
    monkeypatch.setattr(execute_mod, "evaluate", broken)
    run = run_study(study, chunk=3)
    assert [r["draw"] for r in run.rows] == list(range(6))
    assert [r["status"] for r in run.rows] == ["failed"] * 3 + ["ok"] * 3
    assert run.rows[0]["reason"] == "RuntimeError: worker lost"
    table = csv_text(run).splitlines()
    assert len(table) == 7 and table[1].split(",")[4] not in ("", "nan")  # errors kept


def test_the_closed_loop_needs_a_controller(tmp_path):
    """A profile scenario designs the controller per model; where none can be
    designed (this rotary joint with an unstable impedance target in its
    [control] table), every draw is refused, with the reason."""
    study = write_study(tmp_path, draws=2, choices="",
                        scenario='profile = "paper-1"\nmode = "open"')
    (tmp_path / "rotary_joint.toml").write_text(rotary_controlled({"low": (1.0, 0.0, -50.0)}))
    run = run_study(read_study(study))
    assert set(column(run, "status")) == {"refused"}
    assert "controller" in run.rows[0]["reason"] or "control" in run.rows[0]["reason"]


@pytest.mark.slow
def test_the_closed_loop_scenario_on_a_controllable_actuator(tmp_path):
    path = tmp_path / "closed.toml"
    path.write_text(f"""
[study]
design = "{DERIVE / 'rfsea.toml'}"
draws = 2
[scenario]
profile = "paper-2"
mode = "impedance-middle"
[errors]
M_l = {{ relative = 0.1 }}
""")
    run = run_study(read_study(path))
    assert set(column(run, "status")) == {"ok"}
    assert np.all(column(run, "rms.kf") < column(run, "rms.static"))


def test_a_log_drives_the_plant_with_its_inputs(tmp_path):
    t = np.arange(0, 2.0, 5e-4)
    force = 2.0 * np.sin(2 * np.pi * t)
    torque = 0.01 * np.sin(2 * np.pi * 7 * t)
    lines = ["t,tau_m,F_lc"] + [f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in zip(t, torque, force)]
    (tmp_path / "run.csv").write_text("\n".join(lines) + "\n")
    run = run_study(read_study(write_study(tmp_path, draws=3, choices="",
                                           scenario='log = "run.csv"\nforce = "F_lc"')))
    assert set(column(run, "status")) == {"ok"}
    assert np.all(column(run, "rms.kf") < 0.5)   # of a 2 N*m force


# --------------------------------------------------------------------------- study files


@pytest.mark.parametrize("edit, key, message", [
    (("seed = 7", "seed = 7\nwho = 1"), "study.who", "unknown key"),
    (('distribution = "uniform"', 'distribution = "cauchy"'), "errors.J_l.distribution",
     "unknown distribution"),
    (("J_l = {", "J_x = {"), "errors.J_x", "no parameter J_x"),
    (("q_cutoff_hz = [10.0, 40.0]", "q_cutoff_hz = []"), "choices.q_cutoff_hz", "non-empty"),
    (("q_cutoff_hz = [10.0, 40.0]", "q_cutoff_hz = [10.0, 10.0]"), "choices.q_cutoff_hz",
     "twice"),
    (("counts = { theta_m", "counts = { theta_x"), "choices.counts.theta_x",
     "does not measure"),
    (("q_cutoff_hz = [10.0, 40.0]", "sample_time = [0.0]"), "choices.sample_time", "positive"),
    (('case = "paper-2"', 'case = "paper-9"'), "scenario.case", "unknown case"),
    (('case = "paper-2"', 'profile = "walk"'), "scenario.profile", "unknown profile"),
    (("draws = 12", "draws = 0"), "study.draws", "at least 1"),
    (("draws = 12", "draws = 1000000"), "study.draws", "more than"),
])
def test_bad_study_files_are_one_clear_line(tmp_path, capsys, edit, key, message):
    path = write_study(tmp_path)
    path.write_text(path.read_text().replace(*edit))
    with pytest.raises(StudyError, match=message) as err:
        read_study(path)
    assert (err.value.path, err.value.key) == (str(path), key)
    assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and str(path) in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_broken_topology_is_reported_at_its_file(tmp_path, capsys):
    path = write_study(tmp_path)
    (tmp_path / "rotary_joint.toml").write_text(ROTARY.replace('unit = "N*m/rad"', 'unit = 3'))
    assert main(["study", str(path)]) == 2
    line = capsys.readouterr().err.strip()
    assert "rotary_joint.toml" in line and "\n" not in line


def test_not_a_study_file(tmp_path, capsys):
    path = tmp_path / "x.toml"
    path.write_text("[study\n")
    assert main(["study", str(path)]) == 2
    assert "not a valid TOML file" in capsys.readouterr().err


# --------------------------------------------------------------------------- command line


def test_cli_writes_the_table_and_the_figures(tmp_path, capsys):
    path = write_study(tmp_path, draws=4)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)   # strict JSON: no NaN
    assert result["runs"] == 16
    kf = result["designs"]["rotary_joint"]["rms"]["kf"]
    assert kf["p5"] <= kf["p50"] <= kf["p95"] <= kf["max"]
    assert len(result["combinations"]) == 4
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["rotary.csv", "rotary_errors.png", "rotary_heatmap.png",
                            "rotary_sensitivity.png"])
    header = (out / "rotary.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["design", "q_cutoff_hz", "counts.theta_m", "draw", "status"]
    assert main(["study", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "observers of rotary_joint: 16 ok" in text and "N*m" in text


def test_cli_parquet_needs_pyarrow(tmp_path, capsys):
    try:
        import pyarrow  # noqa: F401
        has = True
    except ImportError:
        has = False
    path = write_study(tmp_path, draws=2, choices="")
    code = main(["study", str(path), "--out", str(tmp_path / "o"), "--format", "parquet",
                 "--no-figures"])
    if has:
        assert code == 0 and (tmp_path / "o" / "rotary.parquet").is_file()
    else:
        assert code == 2 and "pyarrow" in capsys.readouterr().err
        assert not (tmp_path / "o").exists()


def test_cli_refuses_bad_workers_and_a_missing_scheduler(tmp_path, capsys):
    path = write_study(tmp_path, draws=2, choices="")
    assert main(["study", str(path), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    pytest.importorskip("distributed")
    assert main(["study", str(path), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "no Dask scheduler" in capsys.readouterr().err


def test_the_shipped_study_is_found_by_name():
    path = shipped_study("unlumped")
    assert path is not None and path.is_file()
    study = read_study(path)
    assert [t.name for t in study.designs] == ["rfsea_twomass", "rfsea"]
    assert study.plant.name == "rfsea" and {d.parameter for d in study.errors} >= {"M_l"}
    assert shipped_study("../rfsea") is None and shipped_study("nothing") is None


@pytest.mark.slow
def test_dask_local_cluster_gives_the_table_of_one_process(rotary_run):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        on_dask = run_study(rotary_run.study, scheduler=cluster.scheduler_address)
    assert on_dask.scheduler == cluster.scheduler_address
    assert csv_text(on_dask) == csv_text(rotary_run)
