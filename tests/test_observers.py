"""Observer design: discretisation, Kalman gain and EFO against references."""

import dataclasses

import control
import numpy as np
import pytest
import scipy.signal as signal

from rfsea_gen.actuator import Actuator
from rfsea_gen.errors import TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import (NoInverse, design, inverse_operator, observer_model, tustin,
                                  van_loan)
from rfsea_gen.simulate import CASES, simulate
from rfsea_gen.topology import loads

from harness import DERIVE
from topologies import ROTARY, TWO_INPUTS, measured_only, screw, small, three_mass


@pytest.fixture
def designs(shipped):
    """Each shipped topology's observers, designed once per session."""
    return shipped.observers


def test_zoh_matches_scipy(designs):
    m, kf = designs.model, designs.kalman
    Ad, Bd, *_ = signal.cont2discrete((m.A, m.B, m.C, m.D), kf.sample_time, method="zoh")
    np.testing.assert_allclose(kf.Ad, Ad, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(kf.Bd, Bd, rtol=1e-10, atol=1e-15)


def test_van_loan_matches_the_integral():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3)) - 2 * np.eye(3)
    G = rng.normal(size=(3, 2))
    W = G @ G.T
    T = 0.05
    taus = np.linspace(0, T, 4001)
    from scipy.linalg import expm
    integrand = np.array([expm(A * t) @ W @ expm(A * t).T for t in taus])
    reference = np.trapezoid(integrand, taus, axis=0)
    np.testing.assert_allclose(van_loan(A, W, T), reference, rtol=1e-6)


def test_kalman_gain_matches_python_control(designs):
    kf = designs.kalman
    n = kf.Ad.shape[0]
    L, P, _ = control.dlqe(kf.Ad, np.eye(n), kf.C, kf.Qd, kf.R)
    # control.dlqe returns the predictor gain: Ad times our filtered gain
    np.testing.assert_allclose(kf.predictor_gain, L, rtol=1e-8, atol=1e-8 * np.abs(L).max())
    np.testing.assert_allclose(kf.P, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())


def test_kalman_filter_is_stable_with_margin(designs):
    assert np.max(np.abs(designs.kalman.poles)) < 0.95
    assert np.max(np.abs(designs.efo.poles)) < 1


def test_measurement_noise_is_the_quantisation_noise(designs):
    steps = [designs.spec.sensor_steps[y] for y in designs.model.outputs]
    np.testing.assert_allclose(np.diag(designs.kalman.R), np.square(steps) / 12)


def test_rfsea_sensor_steps(rfsea):
    spec = rfsea.topology.observer
    assert spec.sensor_steps["theta_m"] == pytest.approx(2 * np.pi / 20000)
    assert spec.sensor_steps["x_s"] == pytest.approx(0.01 / 2**13)


def test_efo_is_the_papers_inverse_model(shipped_actuator):
    act = shipped_actuator("rfsea")
    e = act.observers.efo
    p = {q.name: q.value for q in act.topology.parameters}
    N, Ml, Bl, Ms, Bs, Ks = (p[k] for k in ("N_m", "M_l", "B_l", "M_s", "B_s", "K_s"))
    # F = P_l^-1 x_l + P_s^-1 x_s with x_l = x_s + theta_m/N_m
    np.testing.assert_allclose(e.operator[:, 0, 0], [0, Bl / N, Ml / N], rtol=1e-12)
    np.testing.assert_allclose(e.operator[:, 0, 1], [Ks, Bl + Bs, Ml + Ms], rtol=1e-12)


@pytest.mark.parametrize("hz", [0.3, 1.0, 5.0, 20.0, 60.0])
def test_discrete_efo_frequency_response(designs, hz):
    """Tustin EFO against Q(jw) P^-1(jw), allowing for the bilinear frequency warping."""
    e = designs.efo
    T = e.sample_time
    w = 2 * np.pi * hz
    z = np.exp(1j * w * T)
    warped = 2 / T * np.tan(w * T / 2)  # Tustin maps this analogue frequency to w
    s = 1j * warped
    wc = 2 * np.pi * e.cutoff_hz
    Q = (wc / (s + wc)) ** e.order
    continuous = Q * (e.operator[0] + e.operator[1] * s + e.operator[2] * s**2)
    resolvent = np.linalg.solve(z * np.eye(e.order) - e.Af, e.bf)
    discrete = e.G @ resolvent + e.H
    np.testing.assert_allclose(discrete, continuous, rtol=1e-9, atol=1e-9 * abs(continuous).max())


def test_discrete_efo_dc_gain(designs):
    e = designs.efo
    dc = (e.G @ np.linalg.solve(np.eye(e.order) - e.Af, e.bf)) + e.H
    np.testing.assert_allclose(dc, e.dc_gain, rtol=1e-10, atol=1e-10 * abs(e.dc_gain).max())


def test_tustin_matches_scipy_bilinear_transfer():
    A, B = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [4.0]])
    C, D = np.array([[1.0, 0.0]]), np.zeros((1, 1))
    T = 0.01
    ours = tustin(A, B, C, D, T)
    theirs = signal.cont2discrete((A, B, C, D), T, method="bilinear")
    for z in np.exp(1j * np.array([0.01, 0.3, 1.2])):
        g1 = ours[2] @ np.linalg.solve(z * np.eye(2) - ours[0], ours[1]) + ours[3]
        g2 = theirs[2] @ np.linalg.solve(z * np.eye(2) - theirs[0], theirs[1]) + theirs[3]
        np.testing.assert_allclose(g1, g2, rtol=1e-12)


# --------------------------------------------------------------------------- impossible designs

RFSEA = (DERIVE / "rfsea.toml").read_text()


def _design_error(text):
    with pytest.raises(TopologyError) as info:
        top = loads(text, "bad.toml")
        design(top, numeric_model(derive(top)))
    return info.value


def _mutated(old, new, text=RFSEA):
    assert old in text, old
    return text.replace(old, new, 1)


IMPOSSIBLE = [
    ("sample_time = 1e-3", "sample_time = 0.0", "observer.sample_time", "positive"),
    # a mode the reduction is told to keep, too fast for the sample time (without
    # reduce_above_hz it is residualised: see test_reduction.py)
    ("sample_time = 1e-3", "sample_time = 0.03\nreduce_above_hz = 1.0e4",
     "observer.reduce_above_hz", "too fast"),
    ("order = 2", "order = 1", "observer.q_filter.order", "improper"),
    ("cutoff_hz = 25.0", "cutoff_hz = 600.0", "observer.q_filter.cutoff_hz", "Nyquist"),
    ("F_ext = 1.0e3", "F_ext = -1.0", "observer.noise.random_walk.F_ext", "negative"),
    ("F_ext = 1.0e3", "F_ext = 0.0", "observer.noise", "Riccati"),
    ("[observer.noise.input]", "[observer.noise.inputs]", "observer.noise.inputs", "unknown key"),
    ("counts = 20000", "counts = 0", "observer.sensors.theta_m.counts", "positive integer"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nmeasurement = [[1.0, 0.0], [0.0, -1.0]]\n[observer.noise.input]",
     "observer.noise.measurement", "positive definite"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nmeasurement = [[1.0, 2.0], [0.0, 1.0]]\n[observer.noise.input]",
     "observer.noise.measurement", "symmetric"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nprocess = [[1.0]]\n[observer.noise.input]",
     "observer.noise.process", "5x5"),
]


@pytest.mark.parametrize("old, new, key, words", IMPOSSIBLE, ids=[i[3] for i in IMPOSSIBLE])
def test_impossible_design_is_located(old, new, key, words):
    text = _mutated(old, new)
    if key == "model.measured":  # an unmeasured coordinate has no sensor either
        text = _mutated("[observer.sensors.theta_m]", "", text)
        text = _mutated("range = 6.283185307179586\ncounts = 20000\n", "", text)
    if words == "too fast":
        text = _mutated("cutoff_hz = 25.0", "cutoff_hz = 10.0", text)
    err = _design_error(text)
    assert err.key == key, str(err)
    assert words in err.message, str(err)


def _two_estimated(second_on):
    """TWO_INPUTS with both actuators' forces estimated, the second acting on
    ``second_on``: the Kalman filter cannot tell them apart."""
    text = TWO_INPUTS.replace('acts_on = "x_a", description', 'acts_on = "x_a", estimated = true, '
                              'description')
    text = text.replace('acts_on = "-x_a", description', f'acts_on = "{second_on}", '
                        'estimated = true, description')
    text = text.replace("[observer.noise.input]\nF_1 = 1.0e-4\nF_2 = 1.0e-4\n", "")
    return text.replace("F_e = 1.0e3\n", "F_e = 1.0e3\nF_1 = 1.0e3\nF_2 = 1.0e3\n")


@pytest.mark.parametrize("second_on, direction", [("-x_a", "F_1 + F_2"), ("x_a", "F_1 - F_2")])
def test_an_undetectable_design_names_the_invisible_combination(second_on, direction):
    """Two estimated forces on one mass: the mode at z = 1 is repeated (three
    random walks and the rigid body), and the direction named is the one the
    sensors miss, in the file's names, not an arbitrary eigenvector."""
    err = _design_error(_two_estimated(second_on))
    assert err.key == "model.measured", str(err)
    assert f"in the direction {direction}, is invisible" in err.message, str(err)
    assert "\n" not in str(err)


def test_observer_section_is_needed_for_design():
    text = RFSEA[: RFSEA.index("# ---------------------------------------------------------------------------\n# Observer")]
    top = loads(text, "bare.toml")
    with pytest.raises(TopologyError, match="observer: missing section"):
        design(top, numeric_model(derive(top)))


def test_explicit_covariances_override(shipped):
    designs = shipped.observers
    n = designs.kalman.Ad.shape[0]
    process = np.diag([1e-8, 1e-12, 1e-2, 1e-6, 1e3][:n])
    spec = dataclasses.replace(designs.spec, process=tuple(tuple(r) for r in process),
                               measurement=((1e-8, 0.0), (0.0, 1e-12)))
    top = dataclasses.replace(shipped.topology, observer=spec)
    other = design(top, designs.model)
    np.testing.assert_array_equal(other.kalman.R, [[1e-8, 0], [0, 1e-12]])
    assert not np.allclose(other.kalman.M, designs.kalman.M)


def test_q_filter_too_slow_for_the_sample_time():
    err = _design_error(_mutated("cutoff_hz = 25.0", "cutoff_hz = 0.01"))
    assert err.key == "observer.q_filter.cutoff_hz" and "raise the cut-off" in err.message


# ------------------------------------------------------------- whatever sensors exist

#: Topologies whose sensors do not determine the EFO's inverse, and what the
#: note names as missing.
KF_ONLY = {
    "chain-motor-and-spring": (three_mass(("theta_m", "d_2")), "velocities of theta_l"),
    "chain-motor-and-flange": (three_mass(("theta_m", "theta_l")),
                               "positions of theta_g - theta_l"),
    "motor-encoder-only": (measured_only(ROTARY, ["theta_m"], ["theta_l"]),
                           "positions of -0.02*theta_m + theta_l"),
}
#: A torque sensor alone: the ball-screw SEA measuring only the spring deflection.
TORQUE_ONLY = measured_only(screw(), ["x_s"], ["theta_m"])


@pytest.fixture(scope="module")
def kf_only():
    """``name -> (actuator, what the note names)`` for each :data:`KF_ONLY` topology."""
    out = {}
    for name, (text, missing) in {**KF_ONLY, "torque-only": (TORQUE_ONLY, "x_s")}.items():
        top = loads(text, f"{name}.toml")
        out[name] = (Actuator(top, derive(top)), missing)
    return out


@pytest.mark.parametrize("name", list(KF_ONLY))
def test_the_kf_is_generated_when_the_efo_inverse_does_not_exist(kf_only, name):
    act, missing = kf_only[name]
    d = act.observers
    assert d.efo is None and d.observers == ("kf",)
    note = next(n for n in d.notes if n.startswith("no EFO: "))
    assert missing in note and "do not determine" in note and "\n" not in note
    assert d.omitted["efo"] in note
    assert d.kalman.states == act.model.states   # nothing to leave out: all observable
    assert np.max(np.abs(d.kalman.poles)) < 1


@pytest.mark.parametrize("name", list(KF_ONLY) + ["torque-only"])
def test_the_kf_alone_tracks_the_force_on_the_full_model(kf_only, name):
    """The full model as the plant, integrated exactly; the estimate's RMS error
    is small against the 50-unit force (the fully measured rotary joint's KF:
    1.4)."""
    act, _ = kf_only[name]
    r = simulate(act.observers, act.model, CASES["paper-2"])
    assert r.rms.efo is None and r.estimates.efo is None
    assert r.rms.kf < 0.06 * CASES["paper-2"].force_amplitude, r.rms


def test_a_torque_sensor_alone_leaves_out_the_absolute_position(kf_only):
    """Only the spring deflection measured: the motor angle (a rigid-body mode
    with the load) is left out, its velocity kept; the kept position, counted
    relative to it, is the deflection itself and takes its name."""
    act, _ = kf_only["torque-only"]
    kf = act.observers.kalman
    assert kf.states == ("x_s", "theta_m_dot", "x_l_dot", "F_ext")
    assert act.model.states == ("theta_m", "x_l", "theta_m_dot", "x_l_dot", "F_ext")
    assert kf.state_units == ("m", "rad/s", "m/s", "N")
    assert "left out theta_m: not observable from (x_s) and it does not reach F_ext" in kf.notes
    # basis: x_s counts the load position relative to the motor's; velocities are themselves
    N = act.model.parameters["N_m"]
    assert kf.basis.shape == (5, 4)
    np.testing.assert_allclose(kf.basis[:, 1:], np.eye(5)[:, 2:], atol=0)
    np.testing.assert_allclose(kf.basis[:, 0], [0, 1, 0, 0, 0], atol=0)
    # the reduced model is the full one seen through the basis: same transfer
    # from the known input to the output
    m = act.model
    s = 2j * np.pi * 3.0
    full = m.C @ np.linalg.solve(s * np.eye(5) - m.A, m.B)
    red = observer_model(m, act.topology.observer)
    assert red.states == kf.states
    reduced = red.C @ np.linalg.solve(s * np.eye(4) - red.A, red.B)
    np.testing.assert_allclose(reduced, full, rtol=1e-10)
    assert abs(m.C[0, 0] + 1 / N) < 1e-12   # the deflection does see theta_m in the full model


def test_a_torque_sensor_alone_against_ode_integration(kf_only):
    """The full plant integrated by solve_ivp (not the exact discretisation)."""
    act, _ = kf_only["torque-only"]
    case = dataclasses.replace(CASES["paper-2"], duration=1.5, settle=0.5)
    r = simulate(act.observers, act.model, case, integrator="ivp")
    assert r.rms.kf < 0.04 * case.force_amplitude, r.rms
    # the static estimate (the spring force) exists without the EFO
    assert r.rms.static is not None
    np.testing.assert_allclose(act.observers.static_row, [act.model.parameters["K_s"]])


@pytest.mark.parametrize("name", list(KF_ONLY) + ["torque-only"])
def test_context_and_modules_say_which_observers_exist(kf_only, name):
    act, _ = kf_only[name]
    ctx = act.context()
    assert ctx["observers"] == ["kf"] and ctx["efo"] is None
    assert set(ctx["omitted"]) == {"efo"}
    assert [s["name"] for s in ctx["states"]] == list(act.observers.kalman.states)
    assert ctx["interop"]["efo"] is None
    assert ctx["interop"]["omitted"] == [{"name": "efo",
                                          "description": act.observers.omitted["efo"]}]
    assert act.controller is None and "EFO" in act.controller_note
    files = act.render()
    header = files[f"{act.name}/{act.name}_observer.h"]
    assert "_efo_t" not in header and "_efo_step" not in header
    assert "no model-inverse external force observer (EFO), for these sensors" in header
    assert "_efoq_" not in files.get(f"{act.name}/{act.name}_observer_q.h", "")
    python = files[f"{act.name}/{act.name}_observer.py"]
    assert "class ExternalForceObserver" not in python
    namespace = {}
    exec(compile(python, "observer.py", "exec"), namespace)   # the module runs as it is
    assert namespace["OBSERVERS"] == ("kf",) and "efo" in namespace["OMITTED"]
    n = 400
    y = [np.full(n, 1e-3) for _ in namespace["MEASURED"]]
    u = [np.zeros(n) for _ in namespace["INPUTS"]]
    kf, efo = namespace["estimate"](*u, *y)
    assert efo is None and kf.shape == (n,)
    f = namespace["KalmanFilter"]()
    for k in range(n):
        f.update(*(v[k] for v in y))
        f.predict(*(v[k] for v in u))
    np.testing.assert_allclose(f.x[-1], kf[-1], rtol=1e-9,
                               atol=1e-12 * max(1.0, abs(kf[-1])))


def test_a_wrong_q_filter_is_still_refused():
    """Settings the user got wrong are refused even though the EFO is optional."""
    err = _design_error(_mutated("order = 2", "order = 1"))
    assert err.key == "observer.q_filter.order" and "improper" in err.message


def test_an_output_that_reads_a_velocity_omits_the_efo():
    """The EFO's inverse reads positions: plain coordinates, or ``[outputs]``
    that combine positions only (a torque sensor). An output with a velocity
    term (``measured_coordinates_matrix`` None and a velocity column in ``C``)
    leaves it out with a note."""
    full = small(three_mass(("theta_m", "theta_g", "theta_l")))[0]
    assert inverse_operator(full).shape == (3, 1, 3)

    class Expressions(type(full)):
        measured_coordinates_matrix = None
    fields = {f.name: getattr(full, f.name) for f in dataclasses.fields(full)}
    assert inverse_operator(Expressions(**fields)).shape == (3, 1, 3)   # positions only
    fields["C"] = full.C.copy()
    fields["C"][0, full.n_dof] = 1e-3          # a tachometer term on the first sensor
    with pytest.raises(NoInverse, match="read velocities"):
        inverse_operator(Expressions(**fields))


@pytest.mark.slow
def test_generate_without_efo_exits_0_with_the_note(tmp_path, capsys):
    from rfsea_gen.cli import main

    path = tmp_path / "chain.toml"
    path.write_text(three_mass(("theta_m", "d_2")))
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    prefix = f"rfsea-gen: note: {path}: no EFO"
    lines = [line for line in err.splitlines() if line.startswith(prefix)]
    assert lines == [f"rfsea-gen: note: {path}: no EFO: the EFO needs the velocities of "
                     "theta_l, which the measured outputs (theta_m, d_2) do not determine"]
    assert "Traceback" not in err
    header = (tmp_path / "out" / "three_mass" / "three_mass_observer.h").read_text()
    assert "three_mass_kf_step" in header and "three_mass_efo_step" not in header


_NO_EFO_MAIN = r"""
#include <stdio.h>
#include "{name}_observer.h"
#include "{name}_observer_q.h"
int main(void)
{{
    {name}_kf_t kf;
    {name}_real estimate = 0;
    int k;
    {name}_kf_init_from(&kf{zeros});
    for (k = 0; k < 100; ++k) {{
        estimate = {name}_kf_step(&kf{inputs}{zeros});
    }}
    printf("%g %u\n", (double)estimate, (unsigned)kf.status);
    return 0;
}}
"""


@pytest.mark.slow
@pytest.mark.parametrize("language,real", [("c", "double"), ("c", "float"), ("c++", "double")])
def test_header_without_efo_compiles_under_strict_flags(kf_only, tmp_path, language, real):
    from harness import LANGUAGES, WARNINGS, compiler, run

    act, _ = kf_only["torque-only"]
    for relative, text in act.render().items():
        if relative.endswith(".h"):
            (tmp_path / relative.split("/")[-1]).write_text(text)
    name = act.name
    m = act.model
    cast = f"({name}_real)0"
    source = _NO_EFO_MAIN.format(name=name, zeros=f", {cast}" * len(m.outputs),
                                 inputs=f", {cast}" * len(m.inputs))
    (tmp_path / "main.c").write_text(source)
    defines = [] if real == "double" else [f"-D{name.upper()}_REAL={real}"]
    binary = tmp_path / "main"
    proc = run([compiler(language), *LANGUAGES[language], "-O2", *WARNINGS, *defines,
                "-I", tmp_path, tmp_path / "main.c", "-o", binary])
    assert proc.stderr.strip() == ""
    out = run([binary]).stdout.split()
    assert out == ["0", "0"]


def test_replay_runs_the_kalman_filter_alone(kf_only, tmp_path):
    """A log of the torque-sensor-only SEA replayed through its generated
    module: only the KF runs, and it matches the design's own run."""
    from rfsea_gen.logs import log_for
    from rfsea_gen.replay import estimates_csv, replay
    from rfsea_gen.simulate import run_observers

    act, _ = kf_only["torque-only"]
    case = dataclasses.replace(CASES["paper-2"], duration=1.5, settle=0.5)
    r = simulate(act.observers, act.model, case)
    torque = case.torque(r.t)
    top = act.topology
    names = [*act.model.inputs, *act.model.outputs, "F_true"]
    units = ["s"] + [top.unit_text(n) for n in names[:-1]] + [top.unit_text("F_ext")]
    rows = np.column_stack([r.t, torque, r.measurements, r.true_force])
    text = "\n".join([",".join(["t", *names]), ",".join(units)]
                     + [",".join(repr(float(v)) for v in row) for row in rows]) + "\n"
    (tmp_path / "log.csv").write_text(text)
    result = replay(act, log_for(act, tmp_path / "log.csv"), reference="F_true")
    assert list(result.observers) == ["kf"]
    reference = run_observers(act.observers, torque, r.measurements).kf
    np.testing.assert_allclose(result.estimate("kf"), reference, rtol=0,
                               atol=1e-9 * np.abs(reference).max())
    assert result.observers["kf"].errors.rms < 0.04 * case.force_amplitude
    assert estimates_csv(result).splitlines()[0] == "t,kf_F_ext"


def test_a_torque_output_gives_the_efo_and_the_static_estimate():
    """A motor encoder and an ``[outputs]`` torque sensor (not a plain
    coordinate, but positions only): the EFO exists, its static estimate is
    the sensed spring torque itself (``tau_ext = -tau_s`` at rest), and both
    observers track the force on the full model."""
    from topologies import rotary_sensed

    m, d = small(rotary_sensed())
    assert d.observers == ("kf", "efo")
    np.testing.assert_allclose(d.static_row, [0.0, -1.0], atol=1e-12)
    r = simulate(d, m, CASES["paper-2"])
    assert r.rms.kf < 0.02 * CASES["paper-2"].force_amplitude, r.rms
    assert r.rms.efo < 0.1 * CASES["paper-2"].force_amplitude, r.rms
