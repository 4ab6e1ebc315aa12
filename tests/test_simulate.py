"""The paper's simulation study: observers driven by an integrated plant."""

import json

import numpy as np
import pytest

from rfsea_gen import simulate as sim_mod
from rfsea_gen.errors import DesignError
from rfsea_gen.estimates import Estimates
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.plant import plant_io
from rfsea_gen.simulate import CASES, Case, run_observers, simulate, simulate_batch

from harness import SHIPPED

from topologies import ONE_MASS, TWO_INPUTS, small

def test_case_2_spring_force_is_wrong_and_observers_track(simulated):
    r = simulated("rfsea", "paper-2")
    assert r.rms.static >= 20.0, r.rms   # the effect the paper is about
    assert r.rms.kf <= 2.0, r.rms
    assert r.rms.efo <= 4.0, r.rms


def test_case_1_all_small(simulated):
    r = simulated("rfsea", "paper-1")
    assert max(v for _, v in r.rms.items()) <= 4.0, r.rms
    assert r.rms.kf <= 2.0 and r.rms.static <= 4.0, r.rms


def test_two_mass_observers_on_the_unlumped_plant_are_worse(simulated):
    lumped, unlumped = simulated("rfsea_twomass", "paper-2"), simulated("rfsea", "paper-2")
    assert lumped.rms.kf > 3 * unlumped.rms.kf, (lumped.rms, unlumped.rms)
    assert lumped.rms.efo > 2 * unlumped.rms.efo, (lumped.rms, unlumped.rms)


def test_efo_error_is_the_q_filter_lag(simulated):
    """With an exact model the EFO estimate is Q(s) F_ext: its error is (1 - Q) F_ext."""
    r = simulated("rfsea", "paper-1")
    wc, w = 2 * np.pi * 25.0, 2 * np.pi * 1.0
    lag = abs(1 - (wc / (1j * w + wc)) ** 2) * 50.0 / np.sqrt(2)
    assert r.rms.efo == pytest.approx(lag, rel=0.05)


def test_quantisation_is_applied(simulated, shipped_derivation):
    r = simulated("rfsea", "paper-2")
    d = shipped_derivation("rfsea")
    steps = [d.topology.observer.sensor_steps[y] for y in d.outputs]
    ratios = r.measurements / np.array(steps)
    np.testing.assert_allclose(ratios, np.round(ratios), atol=1e-6)


def test_plant_integration_matches_exact_discretisation(shipped_derivation):
    """Case 1 has no torque; with the force as a sinusoid the plant's sampled
    response is checked against the exact discretisation of the plant
    augmented with the force's harmonic generator."""
    from scipy.linalg import expm
    m = numeric_model(shipped_derivation("rfsea"))
    n = m.n_dof
    w = 2 * np.pi * CASES["paper-1"].force_hz
    A = np.zeros((2 * n + 2, 2 * n + 2))
    A[: 2 * n, : 2 * n] = m.A[: 2 * n, : 2 * n]
    A[: 2 * n, 2 * n] = 50.0 * m.A[: 2 * n, 2 * n]   # F = 50 * sin
    A[2 * n, 2 * n + 1], A[2 * n + 1, 2 * n] = w, -w  # [sin, cos]' = [w cos, -w sin]
    step = expm(A * 1e-3)
    x = np.zeros(2 * n + 2)
    x[2 * n + 1] = 1.0
    exact = []
    for _ in range(3001):
        exact.append(x[:n].copy())
        x = step @ x
    exact = np.array(exact) @ m.embedding.T
    d = shipped_derivation("rfsea")
    designs = design(d.topology, m)
    r = simulate(designs, m, CASES["paper-1"], quantise=False)
    columns = [m.coordinates.index(y) for y in m.outputs]
    for j, c in enumerate(columns):
        scale = np.abs(exact[:, c]).max()
        np.testing.assert_allclose(r.measurements[:, j], exact[:, c], rtol=0, atol=1e-12 * scale)


# --------------------------------------------------------------------------- any topology


def test_no_known_input_open_loop_study_estimates_the_force():
    m, designs = small(ONE_MASS)
    assert m.inputs == () and designs.kalman.Bd.shape[1] == 0
    for case in CASES.values():
        r = simulate(designs, m, case)
        assert r.rms.kf <= 2.0 and r.rms.efo <= 4.0, r.rms
        assert r.force_name == "F_e"
        assert r.case.description == "F_e: 50 N at 1 Hz (no known input)"


def test_two_known_inputs_the_torque_drives_the_first():
    m, designs = small(TWO_INPUTS)
    assert m.inputs == ("F_1", "F_2") and designs.kalman.Bd.shape[1] == 2
    for case in CASES.values():
        r = simulate(designs, m, case)
        assert r.rms.kf <= 2.0 and r.rms.efo <= 4.0, r.rms
    assert r.case.description == "F_e: 50 N at 1 Hz and F_1: 0.0552 N at 8 Hz"
    # a drive that moves the plant a lot: the KF is told it on F_1, as the plant got it
    # (on F_2, which acts on -x_a, the KF would be wrong by far)
    r = simulate(designs, m, Case("strong", "strong drive", torque_amplitude=2000.0))
    assert r.rms.static > 50.0 and r.rms.kf <= 2.0, r.rms


def test_run_observers_takes_one_column_per_known_input():
    m, designs = small(TWO_INPUTS)
    r = simulate(designs, m, CASES["paper-2"])
    torque = CASES["paper-2"].torque(r.t)
    one = run_observers(designs, torque, r.measurements)
    both = run_observers(designs, np.column_stack([torque, np.zeros_like(torque)]),
                         r.measurements)
    assert isinstance(one, Estimates)
    for name, estimate in one.items():
        np.testing.assert_array_equal(estimate, getattr(both, name))
        np.testing.assert_array_equal(estimate, getattr(r.estimates, name))
    moved = run_observers(designs, np.column_stack([np.zeros_like(torque), torque]),
                          r.measurements)
    assert not np.allclose(moved.kf, one.kf)
    with pytest.raises(ValueError, match="2 known inputs"):
        run_observers(designs, np.zeros((len(torque), 1)), r.measurements)


def test_missing_plant_coordinate_is_refused_before_integrating(monkeypatch, shipped_derivation):
    def no_integration(*args, **kwargs):
        raise AssertionError("integrated the plant")
    monkeypatch.setattr(sim_mod, "_plant_samples", no_integration)
    d = shipped_derivation("rfsea")
    designs = design(d.topology, numeric_model(d))
    plant, _ = small(ONE_MASS)
    with pytest.raises(DesignError, match="no coordinate theta_m") as err:
        simulate(designs, plant, CASES["paper-1"])
    assert (err.value.path, err.value.key) == (plant.path, "coordinates")


def test_descriptions_name_the_model_inputs(simulated):
    for case in CASES.values():
        assert "motor" not in case.description and " N" not in case.description
    assert simulated("rfsea", "paper-1").case.description == (
        "F_ext: 50 N at 1 Hz, nothing on tau_m")
    assert simulated("rfsea", "paper-2").case.description == (
        "F_ext: 50 N at 1 Hz and tau_m: 0.0552 N*m at 8 Hz")
    assert simulated("rfsea", "paper-2").case.torque_amplitude == CASES["paper-2"].torque_amplitude


def test_figure_labels_come_from_the_model(monkeypatch):
    import matplotlib
    import matplotlib.pyplot as plt
    m, designs = small(ONE_MASS)
    result = simulate(designs, m, CASES["paper-1"])
    switched, open_before = [], plt.get_fignums()
    monkeypatch.setattr(matplotlib, "use", lambda *args, **kwargs: switched.append(args))
    fig = sim_mod.figure({"paper-1": result})
    # a plain Figure: no backend chosen or switched, nothing left open in pyplot
    assert switched == [] and plt.get_fignums() == open_before
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert "true F_e" in labels and "static estimate" in labels
    assert not any("K_s" in text for text in labels)


def test_estimates_record_order_labels_and_json(simulated, shipped_derivation):
    r = simulated("rfsea", "paper-2")
    assert isinstance(r.estimates, Estimates) and isinstance(r.rms, Estimates)
    assert [name for name, _ in r.rms.items()] == ["static", "efo", "kf"]
    assert list(Estimates.LABELS) == ["static", "efo", "kf"]
    assert Estimates.LABELS["static"] == "static estimate"
    assert r.rms.as_dict() == {"static": r.rms.static, "efo": r.rms.efo, "kf": r.rms.kf}
    assert all(isinstance(v, float) for _, v in r.rms.items())
    d = shipped_derivation("rfsea")
    s0 = design(d.topology, numeric_model(d)).efo.operator[0][0]   # the s^0 term
    np.testing.assert_array_equal(r.estimates.static, r.measurements @ s0)


def test_units_come_from_the_topology(tmp_path):
    """A rotary joint's study speaks N*m, never the paper's N."""
    import rfsea_gen
    from topologies import ROTARY

    path = tmp_path / "rotary_joint.toml"
    path.write_text(ROTARY)
    act = rfsea_gen.load(path)
    r = simulate(act.observers, act.model, CASES["paper-2"])
    assert r.force_unit == "N*m"
    assert r.case.description.startswith("tau_ext: 50 N*m at 1 Hz")
    fig = sim_mod.figure({"paper-2": r})
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "tau_ext [N*m]" in labels and "estimation error [N*m]" in labels


# --------------------------------------------------------------------------- exact sampling


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("case", list(CASES))
def test_exact_sampling_matches_solve_ivp_on_the_shipped_topologies(shipped_actuator, name,
                                                                     case):
    act = shipped_actuator(name)
    designs, plant = act.observers, act.model
    sampled = plant_io(plant, designs.model)
    T, n = designs.kalman.sample_time, 1501
    runs = {integ: sim_mod._plant_samples(sampled, CASES[case], T, n, integ)[0]
            for integ in ("exact", "ivp")}
    scale = np.abs(runs["ivp"]).max(axis=0)
    assert np.max(np.abs(runs["exact"] - runs["ivp"]) / scale) < 1e-12


def reference_observers(designs, torque, measured):
    """The observers one sample at a time, as the generated code runs them."""
    kf, efo = designs.kalman, designs.efo
    n_x, n_e = kf.Ad.shape[0], len(designs.model.estimated)
    x = np.zeros(n_x)
    xi = np.zeros((measured.shape[1], efo.order))
    u = np.zeros((len(measured), kf.Bd.shape[1]))
    if u.shape[1]:
        u[:, 0] = torque
    out_kf, out_efo = np.empty(len(measured)), np.empty(len(measured))
    for k, y in enumerate(measured):
        x = x + kf.M @ (y - kf.C @ x)
        out_kf[k] = x[n_x - n_e]
        x = kf.Ad @ x + kf.Bd @ u[k]
        out_efo[k] = np.einsum("jk,jk->", efo.G[0], xi) + efo.H[0] @ y
        xi = xi @ efo.Af.T + np.outer(y, efo.bf)
    return out_kf, out_efo


@pytest.mark.parametrize("name", SHIPPED)
def test_observer_recursions_equal_the_sample_by_sample_filters(simulated, shipped_actuator,
                                                                name):
    r = simulated(name, "paper-2", plant=name)   # on its own plant: any topology has one
    designs = shipped_actuator(name).observers
    kf, efo = reference_observers(designs, CASES["paper-2"].torque(r.t), r.measurements)
    for mine, ref in ((r.estimates.kf, kf), (r.estimates.efo, efo)):
        np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_a_batch_of_plants_equals_one_run_each(shipped_actuator):
    act = shipped_actuator("rfsea")
    designs = act.observers
    plants = [act.model] + [at_values(act, M_l=22.0 * f).model for f in (0.8, 1.2)]
    case = CASES["paper-2"]
    batch = simulate_batch(designs, plants, case)
    assert simulate_batch(designs, [], case) == []
    for plant, b in zip(plants, batch):
        one = simulate(designs, plant, case)
        np.testing.assert_array_equal(b.measurements, one.measurements)
        for key in ("static", "efo", "kf"):
            np.testing.assert_allclose(getattr(b.estimates, key), getattr(one.estimates, key),
                                       rtol=0, atol=1e-9)
        assert b.rms.kf == pytest.approx(one.rms.kf, rel=1e-9)
    assert batch[1].rms.kf != pytest.approx(batch[2].rms.kf, rel=1e-3)   # the plants differ


def at_values(act, **values):
    import rfsea_gen
    return rfsea_gen.load(act.topology.path, **values)


def test_unknown_open_loop_integrator_is_located(shipped_actuator):
    act = shipped_actuator("rfsea")
    with pytest.raises(DesignError, match="unknown integrator 'euler'") as err:
        simulate(act.observers, act.model, CASES["paper-1"], integrator="euler")
    assert err.value.key == "integrator"


# --------------------------------------------------------------------------- cases of any plant

def _fresh_dir():
    from harness import ROOT
    return ROOT / "tests" / "data" / "topologies"


FRESH = sorted(p.stem for p in _fresh_dir().glob("*.toml"))


@pytest.fixture(scope="module")
def fresh():
    """``get(name)``: a topology of tests/data/topologies, loaded once."""
    import rfsea_gen
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = rfsea_gen.load(_fresh_dir() / f"{name}.toml")
        return cache[name]
    return get


@pytest.mark.parametrize("name", FRESH)
def test_the_default_cases_are_scaled_from_the_plant(name, fresh):
    """Amplitude: the random walk's spread in a second; the torque below the lowest
    resonance, its steady effect a share of the force; never the paper's 50."""
    act = fresh(name)
    designs = act.observers
    cases = sim_mod.default_cases(designs, named_application=False)
    one, two = cases["paper-1"], cases["paper-2"]
    q = designs.spec.random_walk[designs.model.estimated[0]]
    assert one.force_amplitude == two.force_amplitude == pytest.approx(np.sqrt(q), rel=5e-3)
    assert one.torque_amplitude == 0 and two.torque_amplitude > 0
    n = act.model.n_plant_states
    poles = np.linalg.eigvals(act.model.A[:n, :n])
    lowest = min(abs(p) for p in poles if p.imag > 1e-9) / (2 * np.pi)
    assert two.torque_hz == pytest.approx(sim_mod.TORQUE_RESONANCE_SHARE * lowest, rel=5e-3)
    assert two.force_hz <= min(1.0, 0.1 * lowest) * 1.005
    assert one.duration * two.force_hz >= 3 - 1e-9
    assert two.force_amplitude != CASES["paper-2"].force_amplitude


def test_the_scaled_torque_is_a_share_of_the_force_at_the_spring(shipped_actuator):
    """fsea (no named application) is scaled: its torque moves the static estimate by
    TORQUE_FORCE_SHARE of the force amplitude at low frequency, as the paper's
    0.0552 N m moved the RFSEA's by 0.44 of 50 N."""
    from rfsea_gen.control import nominal_model
    act = shipped_actuator("fsea")
    case = sim_mod.default_cases(act.observers, named_application=False)["paper-2"]
    gain = abs(nominal_model(act.model, act.observers).gain)
    assert case.torque_amplitude * gain == pytest.approx(
        sim_mod.TORQUE_FORCE_SHARE * case.force_amplitude, rel=5e-3)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_named_application_keeps_the_papers_cases(name, shipped_actuator):
    act = shipped_actuator(name)
    control = act.topology.control
    named = control is not None and control.stage is not None
    cases = sim_mod.default_cases(act.observers, named)
    assert (cases == CASES) == named
    assert named == (name in ("rfsea", "rfsea_twomass"))


@pytest.mark.parametrize("name", FRESH)
def test_the_cli_case_names_the_estimated_input_in_its_units(name, fresh, capsys):
    from rfsea_gen.cli import main
    act = fresh(name)
    force = act.model.estimated[0]
    unit = act.topology.unit_text(force)
    description = next(u.description for u in act.topology.inputs if u.name == force)
    assert main(["simulate", str(_fresh_dir() / f"{name}.toml"), "--case", "paper-1",
                 "--force-amplitude", "2.5", "--force-hz", "0.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    text = out["cases"]["paper-1"]["description"]
    assert text.startswith(f"{force} ({description}): 2.5 {unit} at 0.5 Hz"), text
    assert "external force" not in text or description.startswith("external force")


@pytest.mark.parametrize("option, value, message", [
    ("--force-amplitude", "nan", "expected a finite number at least 0"),
    ("--force-amplitude", "-3", "expected a finite number at least 0"),
    ("--force-amplitude", "lots", "expected a finite number at least 0"),
    ("--force-hz", "0", "expected a finite number above 0"),
    ("--force-hz", "inf", "expected a finite number above 0"),
    ("--force-hz", "500", "must be below half the sample rate (500 Hz)"),
    ("--force-hz", "0.001", "must be at least 0.005 Hz"),
])
def test_bad_force_options_are_one_line_errors(option, value, message, capsys):
    from rfsea_gen.cli import main
    path = str(_fresh_dir() / "three_mass.toml")
    assert main(["simulate", path, option, value]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert f"{option}: {value}: {message}" in captured.err
