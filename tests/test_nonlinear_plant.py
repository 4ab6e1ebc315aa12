"""`simulate` on a nonlinear plant: the full equations, not their linearisation.

A hanging link on a series spring, held at 0.5 rad by the motor through the
deflected spring, is simulated through its nonlinear equations (CasADi, by
``solve_ivp``) and checked against the Lagrange equations written here by
hand; at a small swing the linear observers' errors are those of the linear
plant, at a large swing the linearisation error shows in them. A linear
topology's run is unchanged.
"""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rfsea_gen
from rfsea_gen.cli import main
from rfsea_gen.errors import DesignError
from rfsea_gen.plant import nonlinear_plant
from rfsea_gen.simulate import Case, simulate

J_M, B_M, K_S, J_L, M, L, G, B_L = 0.01, 0.05, 300.0, 0.02, 1.2, 0.3, 9.81, 0.02
THETA_L = 0.5
# the motor angle whose spring deflection holds the link against gravity there
THETA_M = THETA_L + M * G * L * np.sin(THETA_L) / K_S

SENSORS = """
[observer]
sample_time = 1e-3
[observer.sensors.theta_m]
range = 6.283185307179586
counts = 65536
[observer.sensors.theta_l]
range = 6.283185307179586
counts = 65536
[observer.noise.random_walk]
tau_e = 10.0
[observer.noise.input]
tau_m = 1.0e-6
"""

PENDULUM_SEA = f"""
[topology]
name = "pendulum_sea"
[parameters]
J_m = {{ value = {J_M!r}, unit = "kg*m^2" }}
B_m = {{ value = {B_M!r}, unit = "N*m*s" }}
K_s = {{ value = {K_S!r}, unit = "N*m" }}
J_l = {{ value = {J_L!r}, unit = "kg*m^2" }}
m = {{ value = {M!r}, unit = "kg" }}
l = {{ value = {L!r}, unit = "m" }}
g = {{ value = {G!r}, unit = "m/s^2" }}
B_l = {{ value = {B_L!r}, unit = "N*m*s" }}
[coordinates]
theta_m = {{ unit = "rad" }}
theta_l = {{ unit = "rad" }}
[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*(J_l + m*l^2)*diff(theta_l)^2"
potential = "1/2*K_s*(theta_m - theta_l)^2 - m*g*l*cos(theta_l)"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2"
[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m" }}
tau_e = {{ unit = "N*m", acts_on = "theta_l", estimated = true }}
[model]
independent = ["theta_m", "theta_l"]
measured = ["theta_m", "theta_l"]
operating_point = {{ theta_m = {float(THETA_M)!r}, theta_l = {THETA_L!r} }}
""" + SENSORS

# A stiffening spring to ground on the link, linearised about the origin (an
# equilibrium): resonances above 10 Hz, so the CLI's scaled cases run 3 s.
STIFFENING = """
[topology]
name = "stiffening_sea"
[parameters]
J_m = { value = 0.01, unit = "kg*m^2" }
B_m = { value = 0.05, unit = "N*m*s" }
K_s = { value = 300.0, unit = "N*m" }
J_l = { value = 0.01, unit = "kg*m^2" }
K_g = { value = 100.0, unit = "N*m" }
K_3 = { value = 1.0e4, unit = "N*m" }
[coordinates]
theta_m = { unit = "rad" }
theta_l = { unit = "rad" }
[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_l*diff(theta_l)^2"
potential = "1/2*K_s*(theta_m - theta_l)^2 + 1/2*K_g*theta_l^2 + 1/4*K_3*theta_l^4"
dissipation = "1/2*B_m*diff(theta_m)^2"
[inputs]
tau_m = { unit = "N*m", acts_on = "theta_m" }
tau_e = { unit = "N*m", acts_on = "theta_l", estimated = true }
[model]
independent = ["theta_m", "theta_l"]
measured = ["theta_m", "theta_l"]
""" + SENSORS

#: the swings: the force amplitude (N m at 0.5 Hz) and the link's peak-to-peak swing
SMALL, LARGE = 0.02, 1.0


def swing(amplitude: float) -> Case:
    """A force alone at 0.5 Hz for 2 s (two thirds of a second left out of the RMS)."""
    return Case("swing", "a force alone", amplitude, 0.5, duration=2.0, settle=0.5)


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    path = tmp_path_factory.mktemp("pendulum") / "pendulum_sea.toml"
    path.write_text(PENDULUM_SEA)
    return rfsea_gen.load(path)


@pytest.fixture(scope="module")
def runs(pendulum):
    """(nonlinear, linear) results of each swing."""
    designs, model, d = pendulum.observers, pendulum.model, pendulum.derivation
    return {amplitude: (simulate(designs, model, swing(amplitude), derivation=d),
                        simulate(designs, model, swing(amplitude)))
            for amplitude in (SMALL, LARGE)}


def lagrange_by_hand(case: Case, t):
    """The link and motor angles from the Lagrange equations written out here:
    ``J_m θm'' = τ_hold - B_m θm' - K_s (θm - θl)``,
    ``(J_l + m l²) θl'' = τ_e + K_s (θm - θl) - B_l θl' - m g l sin θl``."""
    holding = K_S * (THETA_M - THETA_L)

    def rhs(time, x):
        theta_m, theta_l, w_m, w_l = x
        spring = K_S * (theta_m - theta_l)
        return [w_m, w_l, (holding - B_M * w_m - spring) / J_M,
                (float(case.force(time)) + spring - B_L * w_l - M * G * L * np.sin(theta_l))
                / (J_L + M * L ** 2)]

    x0 = [THETA_M, THETA_L, 0.0, 0.0]
    return solve_ivp(rhs, (0.0, t[-1]), x0, method="DOP853", t_eval=t, rtol=1e-11,
                     atol=1e-13).y[:2].T


@pytest.mark.parametrize("amplitude", [SMALL, LARGE])
def test_the_nonlinear_plant_follows_the_lagrange_equations(pendulum, amplitude):
    case = swing(amplitude)
    result = simulate(pendulum.observers, pendulum.model, case, quantise=False,
                      derivation=pendulum.derivation)
    absolute = result.measurements + np.array([THETA_M, THETA_L])
    assert np.abs(absolute - lagrange_by_hand(case, result.t)).max() < 1e-8
    assert result.integration == "nonlinear plant, solve_ivp"
    # the swing the result reports is the run's largest deviation from the point
    np.testing.assert_allclose(list(result.swing.values()),
                               np.abs(result.measurements).max(axis=0), rtol=0, atol=0)
    assert set(result.swing) == {"theta_m", "theta_l"}


def test_the_plant_starts_held_at_its_operating_point(pendulum):
    plant = nonlinear_plant(pendulum.derivation, pendulum.model)
    assert plant.initial == pytest.approx([THETA_M, THETA_L, 0, 0], abs=1e-15)
    assert plant.holding == pytest.approx([K_S * (THETA_M - THETA_L)], rel=1e-12)
    at_rest = plant.advance(plant.initial, 0.0, 0.1, 0.0, lambda t: 0.0)
    assert np.abs(at_rest - plant.initial).max() < 1e-12


def test_a_small_swing_gives_the_linear_figures(runs):
    nonlinear, linear = runs[SMALL]
    assert np.ptp(nonlinear.measurements[:, 1]) < 0.05         # rad
    for key in ("kf", "static"):
        assert getattr(nonlinear.rms, key) == pytest.approx(getattr(linear.rms, key), rel=0.05)


def test_a_large_swing_shows_the_linearisation_error(runs):
    nonlinear, linear = runs[LARGE]
    assert np.ptp(nonlinear.measurements[:, 1]) > 1.0          # rad
    assert nonlinear.rms.kf > 2 * linear.rms.kf
    assert nonlinear.rms.kf > 2 * runs[SMALL][0].rms.kf
    assert linear.integration == "linear plant, exact"


def test_a_linear_topology_runs_unchanged(shipped_actuator):
    act = shipped_actuator("rfsea")
    case = Case("short", "", 50.0, 1.0, 0.0552, 8.0, duration=0.5, settle=0.1)
    given = simulate(act.observers, act.model, case, derivation=act.derivation)
    plain = simulate(act.observers, act.model, case)
    assert given.integration == plain.integration == "linear plant, exact"
    assert np.array_equal(given.measurements, plain.measurements)
    for key in ("kf", "efo", "static"):
        assert np.array_equal(getattr(given.estimates, key), getattr(plain.estimates, key))


def test_a_nonlinear_plant_with_a_massless_coordinate_is_refused(tmp_path, capsys):
    # a massless node between two springs: the full equations give it no acceleration
    text = (STIFFENING.replace('theta_m = { unit = "rad" }',
                               'theta_m = { unit = "rad" }\nq_h = { unit = "rad" }')
            .replace("1/2*K_s*(theta_m - theta_l)^2",
                     "1/2*K_s*(theta_m - q_h)^2 + 1/2*K_s*(q_h - theta_l)^2")
            .replace('independent = ["theta_m", "theta_l"]',
                     'independent = ["theta_m", "q_h", "theta_l"]'))
    path = tmp_path / "massless.toml"
    path.write_text(text)
    act = rfsea_gen.load(path)
    with pytest.raises(DesignError, match=r": coordinates: .*\(q_h\) has no inertia"):
        simulate(act.observers, act.model, swing(SMALL), derivation=act.derivation)
    assert main(["simulate", str(path), "--case", "paper-1"]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "(q_h) has no inertia" in captured.err


def test_the_reference_integrator_of_a_linear_plant_says_so(shipped_actuator):
    act = shipped_actuator("rfsea")
    case = Case("short", "", 50.0, 1.0, duration=0.02, settle=0.0)
    result = simulate(act.observers, act.model, case, integrator="ivp",
                      derivation=act.derivation)
    assert result.integration == "linear plant, solve_ivp"


@pytest.mark.parametrize("argv, said", [
    ([], "plant stiffening_sea (nonlinear plant, solve_ivp)"),
    (["--json"], '"integration": "nonlinear plant, solve_ivp"'),
])
def test_the_cli_says_the_nonlinear_plant_was_integrated(tmp_path, capsys, argv, said):
    path = tmp_path / "stiffening_sea.toml"
    path.write_text(STIFFENING)
    assert main(["simulate", str(path), "--case", "paper-1", *argv]) == 0
    out = capsys.readouterr().out
    assert said in out
    if argv:
        document = json.loads(out)
        assert document["integration"] == "nonlinear plant, solve_ivp"
        assert set(document["cases"]["paper-1"]["swing"]) == {"theta_m", "theta_l"}
    else:
        assert "largest swing from the operating point: theta_m " in out


def test_the_cli_says_the_linear_plant_was_integrated(capsys):
    from harness import DERIVE

    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--case", "paper-1", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["integration"] == "linear plant, exact"
    assert "swing" not in document["cases"]["paper-1"]


def test_the_scaled_torque_of_a_gravity_held_link_is_the_locked_reaction(pendulum):
    """Gravity holds the link, so the motor torque's steady share of the static
    estimate vanishes; the scaled case's torque is then sized by the locked
    load's reaction (the spring passes the torque straight to the link: 1 N m
    per N m), half the force amplitude, not an amplitude blown up by rounding."""
    from rfsea_gen.simulate import plant_cases

    case = plant_cases(pendulum.observers)["paper-2"]
    assert case.torque_amplitude == pytest.approx(0.5 * case.force_amplitude, rel=0.01)
