"""Six actuators written fresh, as a new user would bring them (tests/data/topologies/).

Each file carries ``[references]`` derived by hand (the derivation is in its
comments); the tests check that the tool agrees with them, that the observers
generated are those the sensors allow (the EFO only where its model inverse
exists, the Kalman filter on the observable, slow part of the model), and
that the estimates track the external force when the FULL model is the
plant: closed loop under the file's controller where it has one, open loop
otherwise.
"""

from __future__ import annotations

import io
import re
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import rfsea_gen
from rfsea_gen.checks import Status
from rfsea_gen.cli import main
from rfsea_gen.simulate import Case, simulate
from rfsea_gen.stage import Excitation, SimulationOptions, simulate_axis

from harness import WARNINGS, compiler, run

DATA = Path(__file__).resolve().parent / "data" / "topologies"

FORCE_HZ = 1.0     # the external force's frequency
TORQUE_HZ = 8.0    # a motor torque added to the command, as in the paper's Case 2


@dataclass(frozen=True)
class Expected:
    """What a control engineer expects of one actuator, worked out by hand.

    ``static`` is the static estimate's row over the measured outputs (the
    spring torque or force that balances the external one at rest);
    ``left_out`` the number of full-model states the Kalman filter does not
    carry; ``dropped_hz`` the modes residualised; ``force`` and ``torque`` the
    amplitudes of the acceptance run (the estimated input's unit, N*m).
    """

    observers: tuple
    static: tuple
    force: float
    torque: float
    left_out: int = 0
    dropped_hz: tuple = ()
    closed_loop: bool = False


#: K_s*K_b/(K_s + K_b): the SEA spring and the torsion bar in series (flange_bar)
_K_SERIES = 300.0 * 15800.0 / (300.0 + 15800.0)

EXPECTED = {
    # tau_ext = K_s*(theta_l - theta_m/N) at rest, K_s = 5 N*m/deg
    "rotary_sea": Expected(("kf", "efo"), (-286.4788975654116 / 100, 286.4788975654116),
                           force=20.0, torque=0.05, closed_loop=True),
    # tau_ext = -K_1*phi_1 at rest; theta_h - theta_l unmeasured: no EFO
    "three_mass": Expected(("kf",), (0.0, -400.0), force=20.0, torque=0.05),
    # tau_ext = -tau_s at rest; the common rotation (N, 1) is unobservable
    "torque_sensor": Expected(("kf",), (-1.0,), force=50.0, torque=0.1, left_out=1),
    # the two springs in series at rest; the flange on the bar at ~2006 Hz
    "flange_bar": Expected(("kf",), (-_K_SERIES / 100, _K_SERIES), force=20.0, torque=0.05,
                           left_out=2, dropped_hz=(2006.0,)),
    # F_ext = K_s*x_s at rest, K_s = 20 N/mm
    "belt_linear": Expected(("kf", "efo"), (0.0, 20000.0), force=50.0, torque=0.05,
                            closed_loop=True),
    # tau_ext = -K_s*phi_s at rest
    "cable_sea": Expected(("kf", "efo"), (0.0, 0.0, -100.0), force=10.0, torque=0.05),
}

NAMES = sorted(EXPECTED)


@pytest.fixture(scope="module")
def actuator(fresh_actuator):
    """``get(name)``: the actuator ``name`` of tests/data/topologies/, loaded once."""
    return fresh_actuator


def equilibria(model) -> tuple[np.ndarray, np.ndarray]:
    """``(y, e)``: a basis of the equilibria of ``model`` (velocities zero, any
    constant inputs), as the measured outputs ``y`` (one column each) and the
    first estimated input ``e`` there, from the augmented ``A``, ``B`` alone."""
    n_x = model.A.shape[0]
    rest = scipy.linalg.null_space(np.hstack([model.A, model.B]))
    x, u = rest[:n_x], rest[n_x:]
    return model.C @ x + model.D @ u, x[model.states.index(model.estimated[0])]


def static_row(act) -> np.ndarray:
    """The static estimate's row over the measured outputs: the tool's (from the
    EFO's inverse) when it has one, else the least-squares row that holds at every
    equilibrium (unique when the sensors are not redundant at rest)."""
    if act.observers.static is not None:
        return np.asarray(act.observers.static)
    y, e = equilibria(act.model)
    return np.linalg.lstsq(y.T, e, rcond=None)[0]


@dataclass(frozen=True)
class Run:
    """One acceptance run: the estimates and the true force after the settling time."""

    closed_loop: bool
    true: np.ndarray
    kf: np.ndarray
    efo: np.ndarray | None
    static: np.ndarray

    def rms(self, estimate) -> float:
        return float(np.sqrt(np.mean((estimate - self.true) ** 2)))


def acceptance_run(act, expected: Expected, duration=3.0, settle=1.0,
                   integrator="exact", quantise=True) -> Run:
    """The full model as the plant: closed loop under the first impedance mode of
    the file's controller when it has one, else open loop; a 1 Hz external force
    and an 8 Hz torque on the motor."""
    designs, plant = act.observers, act.model
    row = static_row(act)
    if act.controller is not None:
        ctl = act.controller
        m = ctl.mode(f"impedance-{ctl.impedances[0].name}")
        excitation = Excitation(
            force=lambda t: expected.force * np.sin(2 * np.pi * FORCE_HZ * np.asarray(t)),
            duration=duration, settle=settle,
            torque=lambda t: expected.torque * np.sin(2 * np.pi * TORQUE_HZ * np.asarray(t)))
        r = simulate_axis(designs, ctl, plant, m, excitation,
                          SimulationOptions(integrator=integrator, quantise=quantise))
        keep, y = r.t >= settle, r.measurements
        est, true = r.estimates, r.true_force
    else:
        case = Case("acceptance", "", force_amplitude=expected.force, force_hz=FORCE_HZ,
                    torque_amplitude=expected.torque, torque_hz=TORQUE_HZ,
                    duration=duration, settle=settle)
        r = simulate(designs, plant, case, quantise=quantise, integrator=integrator)
        keep, y = r.t >= settle, r.measurements
        est, true = r.estimates, r.true_force
    efo = None if designs.efo is None else np.asarray(est.efo)[keep]
    return Run(act.controller is not None, true[keep], np.asarray(est.kf)[keep], efo,
               (y @ row)[keep])


# --------------------------------------------------------------------------- references


@pytest.mark.parametrize("name", NAMES)
def test_hand_derived_references_agree(actuator, name):
    act = actuator(name)
    results = act.checks()
    assert len(results) == len(act.topology.references) >= 10
    disagree = [(r.name, r.status, r.derived) for r in results if r.status is not Status.AGREES]
    assert not disagree
    assert all(r.consistent for r in results)     # the printed forms are dimensionally sound
    assert max(r.relative for r in results) < 1e-9


@pytest.mark.parametrize("name", ["torque_sensor", "flange_bar"])
def test_check_command_passes(name):
    """As a user runs it (the others are the same code, :func:`Actuator.checks`)."""
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["check", str(DATA / f"{name}.toml")]) == 0
    assert re.search(r"^\d+ agrees\s+-> OK$", out.getvalue(), re.M)


def test_scaled_units_are_si_after_loading(actuator):
    """g*cm^2, mN*m*s/rad, N*m/deg, N/mm, mm, kN*m/rad, kg*cm^2: as written by hand in SI."""
    values = {name: actuator(name).model.parameters for name in NAMES}
    assert values["rotary_sea"]["J_m"] == pytest.approx(1.2e-5, rel=1e-15)
    assert values["rotary_sea"]["B_m"] == pytest.approx(2e-5, rel=1e-15)
    assert values["rotary_sea"]["K_s"] == pytest.approx(5.0 * 180 / np.pi, rel=1e-15)
    assert values["belt_linear"]["K_s"] == pytest.approx(20000.0, rel=1e-15)
    assert values["belt_linear"]["r_p"] == pytest.approx(0.012, rel=1e-15)
    assert values["belt_linear"]["M_c"] == pytest.approx(0.4, rel=1e-15)
    assert values["flange_bar"]["J_f"] == pytest.approx(1e-4, rel=1e-15)
    assert values["three_mass"]["K_2"] == pytest.approx(2000.0, rel=1e-15)
    assert values["cable_sea"]["K_c"] == pytest.approx(1e5, rel=1e-15)


def _resonances_hz(model):
    poles = np.linalg.eigvals(model.plant_state_space()[0])
    return sorted(abs(p) / (2 * np.pi) for p in poles if p.imag > 1e-6)


@pytest.mark.parametrize("name, hand", [
    # K_b*(1/J_f + 1/J_o) and K_s*(1/(J_o + J_f) + 1/(J_m*N^2)), see the file
    ("flange_bar", (np.sqrt(300 * (1 / 0.0201 + 1 / 0.12)) / (2 * np.pi),
                    np.sqrt(15800 * (1e4 + 50)) / (2 * np.pi))),
    # two masses on one spring: K_s*(1/J_l + 1/(J_m + J_g/N^2)/N^2)
    ("rotary_sea", (np.sqrt(286.4788975654116 * (1 / 0.05 + 1 / (1.2e-5 * 1e4 + 2e-4)))
                    / (2 * np.pi),)),
])
def test_resonances_match_the_hand_estimates(actuator, name, hand):
    assert _resonances_hz(actuator(name).model) == pytest.approx(hand, rel=0.01)


# --------------------------------------------------------------------------- observers


@pytest.mark.parametrize("name", NAMES)
def test_the_observers_the_sensors_allow(actuator, name):
    designs, expected = actuator(name).observers, EXPECTED[name]
    assert set(designs.observers) == set(expected.observers)
    if designs.efo is None:
        assert "efo" in designs.omitted
        assert any(n.startswith("no EFO") for n in designs.notes)
    else:
        assert not designs.omitted


@pytest.mark.parametrize("name", NAMES)
def test_static_estimate_is_the_spring_by_hand(actuator, name):
    """The hand row balances the external force at every equilibrium, and it is
    the static estimate used (the tool's, or the unique one at rest)."""
    act = actuator(name)
    expected = np.array(EXPECTED[name].static)
    y, e = equilibria(act.model)
    assert expected @ y == pytest.approx(e, abs=1e-9 * np.abs(e).max())
    scale = np.abs(expected).max()
    assert static_row(act) == pytest.approx(expected, rel=1e-9, abs=1e-9 * scale)


@pytest.mark.parametrize("name", NAMES)
def test_kalman_filter_states(actuator, name):
    act, expected = actuator(name), EXPECTED[name]
    kf, model = act.observers.kalman, act.model
    n_full = len(model.states)
    assert len(kf.states) == n_full - expected.left_out
    assert kf.states[-len(model.estimated):] == model.estimated
    assert kf.basis.shape == (n_full, len(kf.states))
    if not expected.left_out:
        assert kf.states == model.states


def test_torque_sensor_leaves_out_the_absolute_angle(actuator):
    """Only the common rotation of motor and link, (theta_m, theta_l) = (N, 1), is
    invisible to the torque sensor; the filter's states span everything else."""
    act = actuator("torque_sensor")
    model, kf = act.model, act.observers.kalman
    common = np.zeros(len(model.states))
    common[model.states.index("theta_m")] = 160.0
    common[model.states.index("theta_l")] = 1.0
    assert np.allclose(model.C @ common, 0) and np.allclose(model.A @ common, 0)
    assert np.linalg.matrix_rank(np.column_stack([kf.basis, common])) == len(model.states)
    assert any(n.startswith("left out") for n in act.observers.notes)


def test_flange_mode_is_residualised(actuator):
    act = actuator("flange_bar")
    notes = [n for n in act.observers.notes if n.startswith("dropped the mode")]
    assert len(notes) == 1
    hz = float(re.search(r"at ([0-9.]+) Hz", notes[0]).group(1))
    assert hz == pytest.approx(EXPECTED["flange_bar"].dropped_hz[0], rel=0.01)
    assert "theta_f" in notes[0]


@pytest.mark.parametrize("name", [n for n in NAMES if not EXPECTED[n].dropped_hz])
def test_no_mode_dropped_where_the_rate_suffices(actuator, name):
    assert not any(n.startswith("dropped the mode") for n in actuator(name).observers.notes)


def test_controllers_where_expected(actuator):
    assert {n for n in NAMES if actuator(n).controller is not None} == {
        n for n in NAMES if EXPECTED[n].closed_loop}


# --------------------------------------------------------------------------- acceptance


@pytest.fixture(scope="module")
def runs(actuator):
    """``get(name)``: the acceptance run of ``name`` (:func:`acceptance_run`), once."""
    done = {}

    def get(name):
        if name not in done:
            done[name] = acceptance_run(actuator(name), EXPECTED[name])
        return done[name]
    return get


@pytest.mark.parametrize("name", NAMES)
def test_estimates_track_the_force_on_the_full_model(runs, name):
    run_, amplitude = runs(name), EXPECTED[name].force
    assert run_.closed_loop == EXPECTED[name].closed_loop
    assert np.ptp(run_.true) > amplitude                  # the force was applied
    assert run_.rms(run_.kf) < 0.05 * amplitude
    if run_.efo is not None:
        # the EFO's Q filter (20 Hz, second order) lags 1 Hz by |1 - Q| ~ 0.1: 7 %
        assert run_.rms(run_.efo) < 0.1 * amplitude


@pytest.mark.parametrize("name", NAMES)
def test_kalman_filter_beats_the_static_estimate(runs, name):
    """The static estimate ignores the inertia and friction between the sensor and
    the load (and, open loop, the motor's own torque): the KF does not."""
    run_ = runs(name)
    assert run_.rms(run_.kf) < run_.rms(run_.static)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_exact_plant_agrees_with_solve_ivp(actuator, name):
    """The acceptance figures come from the exact discretisation of the full model;
    solve_ivp on the same model gives the same estimates (no quantisation, so a
    count flip cannot hide a difference)."""
    act, expected = actuator(name), EXPECTED[name]
    exact = acceptance_run(act, expected, 0.6, 0.1, "exact", quantise=False)
    ivp = acceptance_run(act, expected, 0.6, 0.1, "ivp", quantise=False)
    assert np.abs(exact.kf - ivp.kf).max() < 1e-6 * expected.force
    assert np.abs(exact.true - ivp.true).max() == 0


# --------------------------------------------------------------------------- generated code


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_generate_writes_the_observers_that_exist(tmp_path, name):
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        assert main(["generate", str(DATA / f"{name}.toml"), "--out", str(tmp_path)]) == 0
    header = (tmp_path / name / f"{name}_observer.h").read_text()
    assert f"{name}_kf_step(" in header
    assert (f"{name}_efo_step(" in header) == ("efo" in EXPECTED[name].observers)
    if "efo" not in EXPECTED[name].observers:
        assert "no EFO" in err.getvalue()
    cc = compiler()
    source = tmp_path / "use.c"
    source.write_text(f'#include "{name}_observer.h"\n#include "{name}_control.h"\n'
                      "int main(void) { return 0; }\n"
                      if (tmp_path / name / f"{name}_control.h").exists() else
                      f'#include "{name}_observer.h"\nint main(void) {{ return 0; }}\n')
    run([cc, "-std=c99", *WARNINGS, "-I", tmp_path / name, "-c", source, "-o",
         tmp_path / "use.o"])
