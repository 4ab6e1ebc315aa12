"""Force and impedance control (the paper's Section IV): the controller of any topology,
in its own units, its modes, profiles and application (the RFSEA's XY stage)."""

import json
import re
import subprocess

import numpy as np
import pytest
import scipy.linalg

from rfsea_gen import stage as stage_mod
from rfsea_gen.cli import main
from rfsea_gen.control import (IMPEDANCE_LIMIT, Controller, check_stability, control_signals,
                               design_controller, locked_stiffness, mode)
from rfsea_gen.errors import ControlError, DataError, DesignError
from rfsea_gen.estimates import Estimates
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.plant import plant_io
from rfsea_gen.profiles import PROFILES, profile, profile_names, read_csv_profile
from rfsea_gen.stage import (Excitation, SimulationOptions, realised_impedance, simulate_axis,
                             simulate_stage)
from rfsea_gen.topology import loads

from harness import DERIVE, GENERATED, SHIPPED, compile_harness, generated_module
from harness import PAPER as PAPER_TOPOLOGIES
from topologies import (ONE_MASS, ROTARY, ROTARY_UNITS, TWO_INPUTS, control_table,
                        rotary_controlled, small)

#: The paper's impedances (M_g kg, B_g N s/m, K_g N/m), which the shipped files'
#: [control] tables state (nothing in the code holds them).
PAPER = {"low": (100.0, 700.0, 2000.0), "middle": (100.0, 1000.0, 8000.0),
         "high": (100.0, 3000.0, 100000.0)}
MODES = ("open", "zero-force") + tuple(f"impedance-{k}" for k in PAPER)
#: The push profile's speed in derive/rfsea.toml's [control.stage], m/s.
PUSH_SPEED = 0.038

def zero(t):
    return np.zeros_like(np.asarray(t, float))


# --------------------------------------------------------------------------- design


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("control", MODES)
def test_every_mode_is_stable_on_every_topology(name, control, shipped_actuator):
    """With a controller, every mode is stable. Without one (its design is
    impossible: observers only) open mode still is, on the control signals
    alone, and a closed mode is refused with the file's path."""
    act = shipped_actuator(name)
    m, designs, ctl = act.model, act.observers, act.controller
    if ctl is None:
        signals = act.signals
        assert act.controller_note and signals.modes == ("open", "zero-force")
        if control != "open":
            with pytest.raises(ControlError) as err:
                check_stability(signals, m, designs, signals.mode(control))
            assert err.value.path == m.path
            return
        eig = check_stability(signals, m, designs, signals.mode(control))
        _assert_open_mode_runs(act)
    else:
        assert ctl.modes == ("open", "zero-force") + tuple(
            f"impedance-{k}" for k in ctl.impedance_gains) and control in ctl.modes
        eig = check_stability(ctl, m, designs, ctl.mode(control))
    assert np.max(np.abs(eig)) <= 1 + 1e-12


def _assert_open_mode_runs(act):
    """Open mode on the control signals alone: the profile's torque passes through,
    the plant and the observers run, every estimate finite."""
    from rfsea_gen.simulate import plant_cases
    signals = act.signals
    prof = profile("paper-2", signals, plant_cases(act.observers))
    r = simulate_axis(act.observers, signals, act.model, signals.mode("open"),
                      Excitation.of(prof, duration=0.5, settle=0.2))
    np.testing.assert_allclose(r.torque, prof.torque(r.t), atol=1e-15)
    assert np.isfinite(r.measurements).all() and np.isfinite(r.estimates.kf).all()


@pytest.mark.parametrize("name", PAPER_TOPOLOGIES)
def test_the_paper_topologies_state_the_papers_impedances(name, control_setup):
    _, _, ctl = control_setup(name)
    assert ctl.modes == MODES and ctl.impedance_gains == PAPER and not ctl.scaled


def test_nominal_model_sign_comes_from_the_model(control_setup):
    m, designs, ctl = control_setup()
    # x_s / tau_m is negative at low frequency for the RFSEA: so is P_n's gain
    sp = plant_io(m, designs.model)
    A, b, Cy = sp.A, sp.b_tau, sp.C_y
    s = 2j * np.pi * 0.05
    P = ctl.c_force @ Cy @ np.linalg.solve(s * np.eye(len(A)) - A, b)
    assert ctl.nominal.gain < 0 and P.real < 0
    assert ctl.nominal.gain == pytest.approx(P.real, rel=0.05)
    assert ctl.nominal.wn / (2 * np.pi) == pytest.approx(10.75, abs=0.05)
    assert ctl.load == "x_l"
    assert (ctl.load_mass, ctl.load_damping) == pytest.approx((22.0, 200.0), rel=1e-9)


@pytest.mark.parametrize("impedance", [(100.0, 700.0, -2000.0), (-50.0, 700.0, 2000.0),
                                       (100.0, 700.0, 1e7), (100.0, -500.0, 2000.0)])
def test_unstable_impedance_is_detected(impedance, control_setup):
    m, designs, ctl = control_setup()
    with pytest.raises(ControlError, match="unstable") as err:
        check_stability(ctl, m, designs, ctl.mode("impedance-low", impedance))
    assert (err.value.path, err.value.key) == (m.path, "control.impedance")


def test_unknown_mode_and_profile_are_located_control_errors(control_setup):
    m, designs, ctl = control_setup()
    with pytest.raises(ControlError, match="unknown control mode 'jogging'") as err:
        ctl.mode("jogging")
    assert (err.value.path, err.value.key) == (m.path, "control.mode")
    with pytest.raises(ControlError, match="unknown profile 'jogging'") as err:
        profile("jogging", ctl)
    assert (err.value.path, err.value.key) == (m.path, "control.profile")
    assert "\n" not in str(err.value)
    assert all(profile(name, ctl).name == name for name in PROFILES)


def test_unknown_integrator_is_a_located_control_error(control_setup):
    m, designs, ctl = control_setup()
    with pytest.raises(ControlError, match="unknown integrator 'euler'") as err:
        simulate_axis(designs, ctl, m, ctl.mode("open"), Excitation(zero, 0.1),
                      SimulationOptions(integrator="euler"))
    assert (err.value.path, err.value.key) == (m.path, "integrator")


def test_unstable_impedance_on_the_command_line_exits_2_before_simulating(capsys, monkeypatch):
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated an unstable loop")
    monkeypatch.setattr(stage_mod, "simulate_axis", no_simulation)
    code = main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "impedance-low",
                 "--impedance", "100,700,-2000", "--profile", "push"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "impedance-low" in err and "K_g=-2000" in err and "unstable" in err


@pytest.mark.parametrize("bad", ["1,2", "a,b,c", "1,2,nan"])
def test_bad_impedance_option(capsys, bad):
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "impedance-low",
                 "--impedance", bad]) == 2
    assert capsys.readouterr().err.count("\n") == 1


@pytest.mark.parametrize("impedance", [(1e10, 700.0, 2000.0), (100.0, -1e300, 2000.0),
                                       (100.0, 700.0, float("inf")), (float("nan"), 0, 0)])
def test_extreme_impedance_is_refused(impedance):
    with pytest.raises(ControlError, match="out of range") as err:
        mode("impedance-low", impedance, "stage.toml", {"low": PAPER["low"]})
    assert "\n" not in str(err.value)
    assert (err.value.path, err.value.key) == ("stage.toml", "control.impedance")


def test_impedance_at_the_limit_is_accepted():
    m = mode("impedance-high", (IMPEDANCE_LIMIT, -IMPEDANCE_LIMIT, IMPEDANCE_LIMIT),
             impedances=PAPER)
    assert m.M_g == IMPEDANCE_LIMIT and m.B_g == -IMPEDANCE_LIMIT


@pytest.mark.parametrize("bad", ["1e300,700,2000", "100,700,-1e12"])
def test_extreme_impedance_on_the_command_line(capsys, bad):
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "impedance-low",
                 "--impedance", bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "out of range" in err


def test_csv_profile_limits_without_a_sample_time(tmp_path):
    path = tmp_path / "long.csv"
    path.write_text("t,F_ext\n0,0\n600,1\n")
    assert read_csv_profile(str(path), "F_ext").duration == 600.0
    path.write_text("t,F_ext\n0,0\n600.5,1\n")
    with pytest.raises(DataError, match="at most 600 s") as err:
        read_csv_profile(str(path), "F_ext")
    assert (err.value.path, err.value.key) == (str(path), "row 3, column t")


# --------------------------------------------------------------------------- any topology


def _rfsea_measuring(measured):
    """derive/rfsea.toml with another measured list (a sensor on each)."""
    text = (DERIVE / "rfsea.toml").read_text()
    text = text.replace('measured    = ["theta_m", "x_s"]', f"measured    = {measured!r}".replace(
        "'", '"'))
    text = text.replace("[observer.sensors.x_s]", f"[observer.sensors.{measured[-1]}]")
    assert f'"{measured[-1]}"' in text
    return text


def test_plant_measuring_other_coordinates_reads_the_observer_model_outputs(tmp_path, capsys, control_setup):
    """The plant's own ``measured`` list plays no part: the loop measures what the
    observers' model measures (theta_m, x_s), read from the plant's coordinates."""
    text = _rfsea_measuring(["theta_m", "x_l"])
    top = loads(text)
    plant = numeric_model(derive(top))
    assert plant.outputs == ("theta_m", "x_l")
    m, designs, ctl = control_setup()
    np.testing.assert_array_equal(plant_io(plant, designs.model).C_y,
                                  plant_io(m, designs.model).C_y)
    for control in MODES:
        check_stability(ctl, plant, designs, ctl.mode(control))
    drive = Excitation.of(profile("paper-2", ctl), duration=1.0, settle=0.5)
    own, other = (simulate_axis(designs, ctl, p, ctl.mode("impedance-high"), drive)
                  for p in (m, plant))
    np.testing.assert_allclose(other.measurements, own.measurements, rtol=0, atol=1e-12)
    path = tmp_path / "plant.toml"
    path.write_text(text)
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "impedance-high",
                 "--plant", str(path), "--profile", "paper-2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["axes"]["x"]["rms"]["kf"] < 3.0


def test_plant_without_a_measured_coordinate_is_a_design_error_at_the_plant(control_setup):
    m, designs, ctl = control_setup()
    plant, _ = small(TWO_INPUTS)
    with pytest.raises(DesignError, match="no coordinate theta_m") as err:
        check_stability(ctl, plant, designs, ctl.mode("zero-force"))
    assert (err.value.path, err.value.key) == (plant.path, "coordinates")


def test_no_known_input_no_controller(tmp_path, capsys, control_setup):
    m, designs = small(ONE_MASS)
    with pytest.raises(ControlError) as err:
        design_controller(m, designs)
    assert (err.value.path, err.value.key) == (m.path, "inputs")
    assert err.value.message == ("the controller needs a known input (an actuator); "
                                 "topology onemass has none")
    path = tmp_path / "onemass.toml"
    path.write_text(ONE_MASS)
    assert main(["simulate", str(path), "--control", "zero-force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs a known input" in err
    # nor a plant without one under a controller designed for another model
    _, rfsea_designs, ctl = control_setup()
    with pytest.raises(ControlError, match="the plant onemass has no known input") as err:
        check_stability(ctl, m, rfsea_designs, ctl.mode("zero-force"))
    assert (err.value.path, err.value.key) == (m.path, "inputs")
    # the open-loop observer study still runs
    assert main(["simulate", str(path), "--case", "paper-1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cases"]["paper-1"]["rms"]["kf"] < 2.0


def test_two_known_inputs_the_controller_drives_the_first():
    m, designs = small(TWO_INPUTS)
    ctl = design_controller(m, designs)
    assert (ctl.command, ctl.force, ctl.load) == ("F_1", "F_e", "x_b")
    assert ctl.scaled and ctl.modes == MODES     # default targets: low, middle, high
    for control in ctl.modes:
        check_stability(ctl, m, designs, ctl.mode(control))
    # open mode: the command is F_1, which pushes x_a forward (F_2 would pull it back)
    r = simulate_axis(designs, ctl, m, ctl.mode("open"),
                      Excitation(zero, 0.5, 0.1, reference=lambda t: 100.0 * np.ones_like(t)))
    assert np.all(r.torque == 100.0)
    assert r.coordinates[-1, m.coordinates.index("x_a")] > 1e-3
    assert r.rms.kf < 2.0, r.rms
    # force control tracks the static estimate of F_e, and the observers follow F_e
    r = simulate_axis(designs, ctl, m, ctl.mode("zero-force"),
                      Excitation.of(profile("paper-1", ctl)))
    assert r.rms.kf < 2.0 and r.rms.efo < 4.0, r.rms
    assert r.force_name == "F_e"
    assert profile("paper-2", ctl).description == "F_e: 50 N at 1 Hz and F_1: 0.0552 N at 8 Hz"


# --------------------------------------------------------------------------- the paper's effects


def test_zero_force_push_spring_error_is_the_load_friction_and_observers_unbiased(control_setup):
    m, designs, ctl = control_setup()
    prof = profile("push", ctl)
    r = simulate_axis(designs, ctl, m, ctl.mode("zero-force"), Excitation.of(prof, duration=6.0))
    settled = r.t >= prof.settle
    speed = np.polyfit(r.t[settled], r.load_position[settled], 1)[0]
    assert speed == pytest.approx(PUSH_SPEED, rel=0.02)
    B_l = m.parameters["B_l"]
    # the spring force is controlled to zero while the hand pushes with B_l * v
    assert -r.mean_error.static == pytest.approx(B_l * speed, rel=0.10)
    assert abs(r.mean_error.kf) < 0.5 and abs(r.mean_error.efo) < 0.5
    assert r.rms.kf < 0.5 and r.rms.efo < 1.0


@pytest.mark.parametrize("level", list(PAPER))
def test_realised_impedance_matches_the_design(level, control_setup):
    """F_ext / x_l from slow sinusoids against
    Z_exp = K_g + D(s) (B_g s + M_g s^2) + M_l s^2 + B_l s (the load's own
    dynamics are not compensated; D is the differentiator's filter), within 2 %
    and 1 degree; and against the plain K_g + (B_g + B_l) s + (M_g + M_l) s^2
    within 2 % at 0.2 Hz."""
    m, designs, ctl = control_setup()
    M_g, B_g, K_g = ctl.impedance_gains[level]
    M_l, B_l = m.parameters["M_l"], m.parameters["B_l"]
    wd = ctl.gains.wd
    for hz in (0.2, 0.5, 1.0):
        def force(t, hz=hz):
            return 20.0 * np.sin(2 * np.pi * hz * np.asarray(t, float))
        start = 2.0 if hz > 0.3 else 5.0
        r = simulate_axis(designs, ctl, m, ctl.mode(f"impedance-{level}"),
                          Excitation(force, start + 3 / hz, 1.0))
        Z = realised_impedance(r, hz, start)
        s = 2j * np.pi * hz
        D = wd**2 / (s + wd) ** 2
        expected = K_g + D * (B_g * s + M_g * s**2) + M_l * s**2 + B_l * s
        assert abs(Z / expected) == pytest.approx(1.0, abs=0.02), (level, hz, Z, expected)
        assert abs(np.angle(Z / expected, deg=True)) < 1.0, (level, hz, Z, expected)
        if hz == 0.2:
            plain = K_g + (B_g + B_l) * s + (M_g + M_l) * s**2
            assert abs(Z / plain) == pytest.approx(1.0, abs=0.02), (level, Z, plain)


def test_observers_track_under_every_mode_and_the_spring_force_does_not(control_setup):
    m, designs, ctl = control_setup()
    drive = Excitation.of(profile("paper-1", ctl))
    for name in ("zero-force", "impedance-low"):
        r = simulate_axis(designs, ctl, m, ctl.mode(name), drive)
        assert r.rms.kf < 2.0 and r.rms.efo < 4.0, r.rms
        assert r.rms.static > 3 * r.rms.kf, r.rms


# --------------------------------------------------------------------------- integration


def test_exact_discretisation_matches_solve_ivp(control_setup):
    """Piecewise-linear force with breakpoints on the sample grid: the exact
    path (ZOH torque, FOH force) equals solve_ivp per sample to ~1e-9."""
    m, designs, ctl = control_setup()
    tk = np.array([0.0, 0.05, 0.1, 0.2, 0.25, 0.3])
    fk = np.array([0.0, 30.0, -10.0, 15.0, 15.0, 0.0])

    def force(t):
        return np.interp(t, tk, fk)

    runs = {integ: simulate_axis(designs, ctl, m, ctl.mode("impedance-middle"),
                                 Excitation(force, 0.3, 0.0),
                                 SimulationOptions(integrator=integ, quantise=False))
            for integ in ("exact", "ivp")}
    a, b = runs["exact"].coordinates, runs["ivp"].coordinates
    scale = np.abs(b).max(axis=0)
    assert np.max(np.abs(a - b) / scale) < 2e-9
    tau_a, tau_b = runs["exact"].torque, runs["ivp"].torque
    assert np.max(np.abs(tau_a - tau_b)) < 2e-9 * np.abs(tau_b).max()


def test_quantised_closed_loop_feeds_only_quantised_samples(control_setup):
    m, designs, ctl = control_setup()
    r = simulate_axis(designs, ctl, m, ctl.mode("impedance-high"),
                      Excitation.of(profile("stepping", ctl), duration=1.0, settle=0.5))
    steps = np.array([designs.spec.sensor_steps[y] for y in m.outputs])
    ratios = r.measurements / steps
    np.testing.assert_allclose(ratios, np.round(ratios), atol=1e-6)
    # the estimate the controller's spring-force uses is the quantised one
    np.testing.assert_allclose(r.estimates.static, r.measurements @ ctl.c_force)


# --------------------------------------------------------------------------- profiles and CLI


@pytest.mark.parametrize("content, message", [
    ("time,F\n0,1\n1,2\n", "missing column 't'"),
    ("t,F_ext\n0,1\n1,x\n", "not a number"),
    ("t,F_ext\n0,1\n0,2\n", "increase strictly"),
    ("t,F_ext\n", "no data rows"),
    ("t,F_ext\n0,1\n1,inf\n", "not finite"),
    ("t,F_ext\n0,1\ninf,2\n", "not finite"),
    ("t,F_ext\n0,1\nnan,2\n", "not finite"),
    ("t,F_ext\n0,1\n601,2\n", "at most 600 s"),
    ("t,F_ext\n0,1\n1e300,2\n", "at most 600 s"),
    ("t,F_ext\n0,1\n0.005,2\n", "at least 10 samples"),
    ("t,F_ext\n0,1\n1e-300,2\n", "at least 10 samples"),
])
def test_csv_profile_errors(tmp_path, capsys, content, message):
    path = tmp_path / "force.csv"
    path.write_text(content)
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "zero-force",
                 "--profile", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(path) in err


@pytest.mark.parametrize("content, key, message", [
    ("time,F\n0,1\n1,2\n", "header", "missing column 't'"),
    ("t,F_ext\n0,1\n1,x\n", "row 3, column F_ext", "not a number ('x')"),
    ("t,F_ext,F_ext_y\n0,1,2\n1,2,nan\n", "row 3, column F_ext_y", "not finite ('nan')"),
    ("t,F_ext\n0,1\n0,2\n", "column t", "increase strictly"),
    ("t,F_ext\n", "file", "no data rows"),
    ("t,F_ext\n0,1\n0.5,1\n0.005,2\n", "column t", "increase strictly"),
    ("t,F_ext\n0,1\n0.5,1\n601,2\n", "row 4, column t", "at most 600 s"),
    ("t,F_ext\n0,1\n0.005,2\n", "row 3, column t", "at least 10 samples"),
])
def test_csv_profile_errors_are_located_data_errors(tmp_path, content, key, message, control_setup):
    _, _, ctl = control_setup()
    path = tmp_path / "force.csv"
    path.write_text(content)
    with pytest.raises(DataError) as err:
        profile(str(path), ctl)
    assert (err.value.path, err.value.key) == (str(path), key)
    assert message in err.value.message and "\n" not in str(err.value)
    with pytest.raises(DataError, match="cannot read") as err:
        read_csv_profile(str(tmp_path / "absent.csv"), "F_ext")
    assert err.value.key == "file"


def test_stage_runs_both_axes_of_a_csv_profile(tmp_path, control_setup):
    m, designs, ctl = control_setup()
    path = tmp_path / "force.csv"
    path.write_text("t,F_ext,F_ext_y\n0,0,0\n0.5,20,-10\n1.5,20,-10\n2.0,0,0\n")
    results = simulate_stage(designs, ctl, m, ctl.mode("impedance-high"), profile(str(path), ctl))
    assert set(results) == {"x", "y"}
    for axis, r in results.items():
        assert r.axis == axis and isinstance(r.rms, Estimates)
        assert list(r.rms.as_dict()) == ["static", "efo", "kf"]
        assert r.rms.kf < 3.0, r.rms
    assert np.max(results["y"].true_force) == pytest.approx(0.0)
    assert np.min(results["y"].true_force) == pytest.approx(-10.0)


def test_missing_csv_and_unknown_profile(capsys, tmp_path):
    for bad in (str(tmp_path / "absent.csv"), "jogging"):
        assert main(["simulate", str(DERIVE / "rfsea.toml"), "--profile", bad]) == 2
        assert capsys.readouterr().err.count("\n") == 1


def test_csv_profile_runs_both_axes(tmp_path, capsys):
    path = tmp_path / "force.csv"
    path.write_text("t,F_ext,F_ext_y\n0,0,0\n0.5,20,-10\n1.5,20,-10\n2.0,0,0\n")
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "impedance-high",
                 "--profile", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["axes"]) == {"x", "y"}
    for axis in out["axes"].values():
        assert set(axis["rms"]) == {"static", "efo", "kf"}
        assert axis["rms"]["kf"] < 3.0


def test_simulate_json_shape_and_plot(tmp_path, capsys):
    plot = tmp_path / "stage.png"
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--control", "zero-force",
                 "--profile", "push", "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["control"] == "zero-force" and out["profile"] == "push"
    assert out["axes"]["x"]["mean_error"]["static"] == pytest.approx(-200 * PUSH_SPEED,
                                                                      rel=0.1)
    assert out["axes"]["y"]["mean_error"]["static"] == pytest.approx(-100 * PUSH_SPEED,
                                                                      rel=0.1)
    assert plot.stat().st_size > 0


def test_open_loop_case_path_unchanged(capsys):
    assert main(["simulate", str(DERIVE / "rfsea.toml"), "--case", "paper-1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "cases" in out and "paper-1" in out["cases"]


# --------------------------------------------------------------------------- generated code

_HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "rfsea_observer.h"
#include "rfsea_control.h"
int main(int argc, char **argv)
{
    rfsea_ctl_t ctl;
    double ref, a, b;
    unsigned int mode;
    if (argc != 5) return 2;
    mode = (unsigned int)atoi(argv[1]);
    rfsea_ctl_init(&ctl, mode, (rfsea_real)atof(argv[2]), (rfsea_real)atof(argv[3]),
                   (rfsea_real)atof(argv[4]));
    while (scanf("%lf %lf %lf", &ref, &a, &b) == 3) {
        rfsea_real tau = rfsea_ctl_step(&ctl, (rfsea_real)ref, (rfsea_real)a, (rfsea_real)b);
        printf("%.17g\n", (double)tau);
    }
    return 0;
}
"""

@pytest.fixture(scope="module")
def closed_loop_run(control_setup):
    """The impedance-middle loop on the stepping profile, 2 s of the x axis."""
    m, designs, ctl = control_setup()
    return simulate_axis(designs, ctl, m, ctl.mode("impedance-middle"),
                         Excitation.of(profile("stepping", ctl), duration=2.0, settle=0.5))


def _compile(tmp_path, real, cxx):
    language = "c++" if cxx else "c"
    binary, _ = compile_harness(_HARNESS, tmp_path, "h", "rfsea", language, real)
    return binary


# The simulation folds the impedance gains into one controller matrix, the
# generated code applies them at run time: the rounding differs, by 3.5e-12 of
# the peak torque on this run (the derivative terms cancel heavily). Against
# each other the generated C and the Python twin agree to 1.2e-12 (tested at 3e-12).
SIM_TOL = 1e-11


@pytest.mark.slow
@pytest.mark.parametrize("real, cxx, tol", [("double", False, SIM_TOL), ("double", True, SIM_TOL),
                                            ("float", False, 2e-3)])
def test_generated_c_controller_matches_the_simulation(tmp_path, closed_loop_run, real, cxx, tol):
    r = closed_loop_run
    exe = _compile(tmp_path, real, cxx)
    M_g, B_g, K_g = PAPER["middle"]
    lines = "".join(f"{float(ref)!r} {float(y[0])!r} {float(y[1])!r}\n" for ref, y in zip(r.reference,
                                                                      r.measurements))
    out = subprocess.run([str(exe), "2", repr(M_g), repr(B_g), repr(K_g)], input=lines,
                         capture_output=True, text=True, check=True).stdout
    tau = np.array([float(v) for v in out.split()])
    scale = np.abs(r.torque_ctl).max()
    assert len(tau) == len(r.torque_ctl)
    assert np.max(np.abs(tau - r.torque_ctl)) <= tol * scale
    if real == "double":
        c = generated_module("rfsea", "control").Controller("impedance", *PAPER["middle"])
        twin = np.array([c.step(ref, *y) for ref, y in zip(r.reference, r.measurements)])
        assert np.max(np.abs(tau - twin)) <= 3e-12 * scale


def test_generated_python_controller_matches_the_simulation(control_setup, closed_loop_run):
    module = generated_module("rfsea", "control")
    r = closed_loop_run
    c = module.Controller("impedance", *module.IMPEDANCES["middle"])
    tau = np.array([c.step(ref, *y) for ref, y in zip(r.reference, r.measurements)])
    assert np.max(np.abs(tau - r.torque_ctl)) <= SIM_TOL * np.abs(r.torque_ctl).max()
    ref_impl = Controller(control_setup()[2], control_setup()[2].mode("impedance-middle"))
    tau2 = np.array([ref_impl.step(ref, *y) for ref, y in zip(r.reference, r.measurements)])
    assert np.max(np.abs(tau2 - r.torque_ctl)) <= SIM_TOL * np.abs(r.torque_ctl).max()
    # open mode passes the torque through; a non-finite sample holds the command
    o = module.Controller("open")
    assert o.step(0.25, 0.0, 0.0) == 0.25
    assert c.step(float("nan"), 0.0, 0.0) == c.tau and c.status == module.STATUS_INVALID


#: the shipped topologies with a controller, hence a control header (test_emit
#: checks that the others have none)
WITH_CONTROL = [n for n in SHIPPED if (GENERATED / n / f"{n}_control.h").exists()]


@pytest.mark.slow
@pytest.mark.parametrize("name", WITH_CONTROL)
def test_generated_headers_compile_together(tmp_path, name):
    """The control header works alone and beside the observer header, included twice,
    in double and in float."""
    for real in ("double", "float"):
        together = (f'#include "{name}_observer.h"\n#include "{name}_control.h"\n'
                    f'#include "{name}_control.h"\n'
                    f"int main(void) {{ {name}_ctl_t c; {name}_ctl_init(&c, "
                    f"{name.upper()}_CTL_ZERO_FORCE, 0, 0, 0); "
                    f"return (int)({name}_ctl_step(&c, 0, 0, 0) != 0); }}\n")
        alone = together.replace(f'#include "{name}_observer.h"\n', "")
        for stem, source in (("together", together), ("alone", alone)):
            compile_harness(source, tmp_path, f"{stem}_{real}", name, real=real)


# --------------------------------------------------------------------------- any topology, its own units

#: Impedance targets of the rotary joint in its own units (kg*m^2, N*m*s/rad, N*m/rad).
ROTARY_TARGETS = {"soft": (0.1, 1.0, 5.0), "stiff": (0.05, 4.0, 100.0)}


def _actuator(tmp_path, text, name="rotary_joint.toml"):
    import rfsea_gen

    path = tmp_path / name
    path.write_text(text)
    return rfsea_gen.load(path), path


@pytest.fixture(scope="module")
def rotary_controllers(tmp_path_factory):
    """``get(kind)``: ``(model, observers, controller, path)`` of the rotary joint with
    scaled default targets (``"scaled"``) or with ROTARY_TARGETS in a [control] table."""
    import rfsea_gen

    made = {}

    def get(kind):
        if kind not in made:
            path = tmp_path_factory.mktemp(kind) / "rotary_joint.toml"
            path.write_text(ROTARY if kind == "scaled" else rotary_controlled(ROTARY_TARGETS))
            act = rfsea_gen.load(path)
            made[kind] = (act.model, act.observers, act.controller, path)
        return made[kind]
    return get


def test_rotary_joint_gets_default_targets_scaled_from_the_plant(rotary_controllers):
    """No [control] table: low/middle/high from the link inertia J_l, the torsion
    spring K_t (the motor locked) and the resonance, in N*m per rad; stable."""
    m, designs, ctl, _ = rotary_controllers("scaled")
    assert ctl.scaled and ctl.modes == ("open", "zero-force", "impedance-low",
                                        "impedance-middle", "impedance-high")
    J_l, B_l, K_t = (m.parameters[k] for k in ("J_l", "B_l", "K_t"))
    assert (ctl.load, ctl.load_mass, ctl.load_damping) == ("theta_l", pytest.approx(J_l),
                                                           pytest.approx(B_l))
    assert locked_stiffness(m, ctl.command, ctl.force) == pytest.approx(K_t, rel=1e-9)
    for name, fraction in (("low", 1 / 64), ("middle", 1 / 16), ("high", 1 / 2)):
        M_g, B_g, K_g = ctl.impedance_gains[name]
        assert (M_g, K_g) == pytest.approx((4 * J_l, fraction * K_t), rel=1e-9)
        assert B_g == pytest.approx(1.4 * np.sqrt(K_g * (M_g + J_l)), rel=1e-9)
    units = ctl.units
    assert (units.force, units.load, units.command) == ("N*m", "rad", "N*m")
    assert (units.mass, units.damping, units.stiffness) == ROTARY_UNITS
    for name in ctl.modes:
        assert np.max(np.abs(check_stability(ctl, m, designs, ctl.mode(name)))) <= 1 + 1e-12


@pytest.mark.parametrize("name, shipped", [("rfsea", True), ("fsea", True), ("rfsea", False)])
def test_scaled_defaults_never_are_the_papers_numbers(name, shipped, control_setup):
    """The shipped files state the paper's targets; the same plant without a
    [control] table gets targets scaled from it, which are not the paper's."""
    m, designs, ctl = control_setup(name)
    if shipped:
        assert ctl.impedance_gains == PAPER and ctl.source == "the paper's"
        return
    scaled = design_controller(m, designs)
    assert scaled.scaled and scaled.stage is None and scaled.axes == ("x",)
    assert set(scaled.impedance_gains) == set(PAPER)
    assert all(scaled.impedance_gains[k] != PAPER[k] for k in PAPER)
    assert scaled.impedance_gains["low"][0] == pytest.approx(4 * 22.0)


def test_rotary_joint_takes_its_control_table_in_its_own_units(rotary_controllers):
    m, designs, ctl, _ = rotary_controllers("table")
    assert not ctl.scaled and ctl.impedance_gains == ROTARY_TARGETS
    assert ctl.modes == ("open", "zero-force", "impedance-soft", "impedance-stiff")
    assert (ctl.units.mass, ctl.units.damping, ctl.units.stiffness) == ROTARY_UNITS
    with pytest.raises(ControlError, match="unknown control mode 'impedance-low'"):
        ctl.mode("impedance-low")


@pytest.mark.parametrize("kind", ["scaled", "table"])
def test_rotary_generated_controller_speaks_newton_metres(kind, rotary_controllers):
    """The header and the Python twin carry the joint's units and its targets."""
    import rfsea_gen

    *_, path = rotary_controllers(kind)
    files = rfsea_gen.load(path).render()
    header = files["rotary_joint/rotary_joint_control.h"]
    twin = files["rotary_joint/rotary_joint_control.py"]
    assert "controlled (static spring) force [N m]" in header
    assert "load coordinate [rad]" in header
    assert "(M_g kg m^2, B_g N m s/rad, K_g N m/rad)" in header
    assert "(a torque, N m)" in header and "normally 0, N m" in header
    assert "K_n = " in header and " N m/(N m)," in header
    assert "[N]" not in header and " N/m" not in header and "kg," not in header
    heading = ("The default impedances, scaled from the plant" if kind == "scaled"
               else "The topology file's impedances")
    assert f"{heading} (M_g kg m^2, B_g N m s/rad, K_g N m/rad)" in header
    assert f"#: {heading} (M_g kg m^2, B_g N m s/rad, K_g N m/rad)." in twin
    first = "LOW" if kind == "scaled" else "SOFT"
    assert f"ROTARY_JOINT_CTL_{first}_M_G" in header
    document = json.loads(files["rotary_joint/rotary_joint_context.json"])
    targets = rotary_controllers(kind)[2].impedance_gains
    assert document["control"]["impedances"] == {
        k: dict(zip(("M_g", "B_g", "K_g"), v)) for k, v in targets.items()}


@pytest.mark.parametrize("kind", ["scaled", "table"])
def test_rotary_closed_loop_matches_solve_ivp(kind, rotary_controllers):
    """As for the RFSEA: the exact path equals solve_ivp per sample to ~1e-9."""
    m, designs, ctl, _ = rotary_controllers(kind)
    tk = np.array([0.0, 0.05, 0.1, 0.2, 0.25, 0.3])
    fk = np.array([0.0, 3.0, -1.0, 1.5, 1.5, 0.0])
    name = ctl.modes[-1]
    runs = {integ: simulate_axis(designs, ctl, m, ctl.mode(name),
                                 Excitation(lambda t: np.interp(t, tk, fk), 0.3, 0.0),
                                 SimulationOptions(integrator=integ, quantise=False))
            for integ in ("exact", "ivp")}
    a, b = runs["exact"].coordinates, runs["ivp"].coordinates
    assert np.max(np.abs(a - b) / np.abs(b).max(axis=0)) < 2e-9
    tau_a, tau_b = runs["exact"].torque, runs["ivp"].torque
    assert np.max(np.abs(tau_a - tau_b)) < 2e-9 * np.abs(tau_b).max()


@pytest.mark.slow
@pytest.mark.parametrize("level", list(ROTARY_TARGETS))
def test_rotary_realised_impedance_is_the_table_in_newton_metres(level, rotary_controllers):
    """The joint presents K_g + D(s)(B_g s + M_g s^2) + J_l s^2 + B_l s, in N*m/rad,
    to a torque on the link: the targets are read in the joint's own units."""
    m, designs, ctl, _ = rotary_controllers("table")
    M_g, B_g, K_g = ROTARY_TARGETS[level]
    wd = ctl.gains.wd
    torque = 0.05 * K_g     # about 0.05 rad at the link: many encoder steps
    for hz in (0.2, 0.5):
        start = 2.0 if hz > 0.3 else 5.0
        r = simulate_axis(designs, ctl, m, ctl.mode(f"impedance-{level}"),
                          Excitation(lambda t, hz=hz: torque * np.sin(2 * np.pi * hz * t),
                                     start + 3 / hz, 1.0))
        s = 2j * np.pi * hz
        expected = (K_g + wd**2 / (s + wd) ** 2 * (B_g * s + M_g * s**2)
                    + ctl.load_mass * s**2 + ctl.load_damping * s)
        Z = realised_impedance(r, hz, start)
        assert abs(Z / expected) == pytest.approx(1.0, abs=0.02), (level, hz, Z, expected)
        assert abs(np.angle(Z / expected, deg=True)) < 1.0, (level, hz, Z, expected)


def test_open_mode_needs_no_controller_design(control_setup):
    """Open mode runs on the Signals alone, and equals the designed controller's."""
    m, designs, ctl = control_setup()
    signals = control_signals(m, designs)
    assert not hasattr(signals, "loop") and signals.modes == ("open", "zero-force")
    drive = Excitation.of(profile("paper-2", ctl), duration=0.5, settle=0.1)
    bare = simulate_axis(designs, signals, m, signals.mode("open"), drive)
    full = simulate_axis(designs, ctl, m, ctl.mode("open"), drive)
    np.testing.assert_array_equal(bare.measurements, full.measurements)
    np.testing.assert_array_equal(bare.estimates.kf, full.estimates.kf)
    with pytest.raises(ControlError, match="needs a controller design"):
        check_stability(signals, m, designs, mode("zero-force"))


def test_open_mode_runs_where_no_controller_can_be_designed(tmp_path, capsys, monkeypatch):
    import rfsea_gen.control as control_pkg

    def refuse(model, designs, spec=None):
        raise ControlError(model.path, "control", "no controller for this test")
    monkeypatch.setattr(control_pkg, "design_controller", refuse)
    act, path = _actuator(tmp_path, ROTARY)
    assert act.controller is None and "no controller for this test" in act.controller_note
    assert main(["simulate", str(path), "--control", "open", "--profile", "paper-1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["control"] == "open" and set(out["axes"]) == {"x"}
    for bad in (["--control", "zero-force"], ["--impedance", "1,2,3"]):
        assert main(["simulate", str(path), "--profile", "paper-1", *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "no controller for this test" in err


_SI = ("kg", "N*s/m", "N/m")


@pytest.mark.parametrize("table, key, message", [
    (control_table({"low": (1.0, 1.0, 1.0)}, _SI), "control.impedance.low.mass.unit",
     "'kg' is not a mass or inertia for tau_ext in N*m"),
    (control_table({"low": (1.0, 1.0, 1.0)}, ("kg*m^2", "N*s/m", "N*m/rad")),
     "control.impedance.low.damping.unit", "not a damping"),
    (control_table({"low": (1.0, 1.0, 1.0)}, ("kg*m^2", "N*m*s/rad", "N/rad")),
     "control.impedance.low.stiffness.unit", "not a stiffness"),
    (control_table({"low": (1.0, 1.0, 1.0)}, ("kg*m^2", "N*m*s/rad", "furlong")),
     "control.impedance.low.stiffness.unit", "furlong"),
    (control_table({"low": (1e10, 1.0, 1.0)}), "control.impedance.low.mass.value",
     "out of range"),
    (control_table({"Low": (1.0, 1.0, 1.0)}), "control.impedance.Low", "lower case"),
    ("\n[control]\nbandwidth = 100.0\n", "control.bandwidth", "between 0.5 and 20"),
    ("\n[control]\ngain = 1.0\n", "control.gain", "unknown key"),
    ("\n[control.impedance.low]\nmass = 1.0\n", "control.impedance.low.mass", "missing"),
    ("\n[control.impedance.low]\nmass = { value = 1.0, unit = \"kg*m^2\" }\n",
     "control.impedance.low.damping", "missing"),
    ("\n[control.stage]\nname = \"arm\"\naxes = [\"a\", \"b\", \"c\"]\n", "control.stage.axes",
     "one or two"),
    ("\n[control.stage]\nname = \"arm\"\n[control.stage.stepping]\nbody_mass = 70.0\n",
     "control.stage.stepping", "need an estimated input that is a force (N); here: tau_ext"),
])
def test_bad_control_tables_are_one_line_errors(tmp_path, capsys, table, key, message):
    path = tmp_path / "rotary_joint.toml"
    path.write_text(ROTARY + table)
    for argv in (["simulate", str(path), "--control", "open"],
                 ["generate", str(path), "--out", str(tmp_path / "out")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert f"{path}: {key}: " in err and message in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("targets", [{"low": (0.1, 0.0, -50.0)}, {"ok": (0.1, 1.0, 5.0),
                                                                  "bad": (-1.0, -5.0, 5.0)}])
def test_impossible_targets_are_an_error_not_a_missing_controller(tmp_path, capsys, targets):
    """A [control] table asked for these targets: an unstable one refuses the file
    (exit 2, its key), where scaled defaults that fail would only leave a note."""
    path = tmp_path / "rotary_joint.toml"
    path.write_text(rotary_controlled(targets))
    bad = list(targets)[-1]
    for argv in (["generate", str(path), "--out", str(tmp_path / "out")],
                 ["simulate", str(path), "--control", "zero-force"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert f"control.impedance.{bad}: impedance-{bad}: no differentiator cutoff" in err
    assert not (tmp_path / "out").exists()


def test_csv_profile_column_is_named_after_the_estimated_input(tmp_path, capsys,
                                                                rotary_controllers):
    *_, path = rotary_controllers("table")
    good, old = tmp_path / "torque.csv", tmp_path / "old.csv"
    good.write_text("t,tau_ext\n0,0\n0.5,2\n1.5,2\n2.0,0\n")
    old.write_text("t,F_ext\n0,0\n0.5,2\n1.5,2\n2.0,0\n")
    assert main(["simulate", str(path), "--control", "impedance-stiff", "--profile", str(good),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["axes"]) == {"x"} and out["axes"]["x"]["rms"]["kf"] < 0.5
    assert main(["simulate", str(path), "--control", "zero-force", "--profile", str(old)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing column 'tau_ext'" in err
    # the RFSEA's estimated input is called F_ext, so its CSV keeps that name
    prof = read_csv_profile(str(old), "F_ext", axes=("x", "y"))
    assert set(prof.forces) == {"x", "y"} and prof.forces["y"](1.0) == 0.0


@pytest.mark.parametrize("kind", ["scaled", "table"])
def test_simulate_json_and_text_carry_the_estimated_inputs_unit(kind, capsys,
                                                                 rotary_controllers):
    *_, path = rotary_controllers(kind)
    ctl = rotary_controllers(kind)[2]
    args = ["simulate", str(path), "--control", ctl.modes[2], "--profile", "paper-2"]
    assert main(args + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["estimated"], out["unit"], out["application"]) == ("tau_ext", "N*m", None)
    assert out["units"] == {"force": "N*m", "load": "rad", "command": "N*m"}
    assert main(args) == 0
    text = capsys.readouterr().out
    # no [control.stage]: the case is scaled from the plant, in the joint's units
    assert re.search(r"tau_ext: [0-9.]+ N\*m at [0-9.]+ Hz and tau_m: [0-9.e-]+ N\*m at", text)
    assert " N*m  (" in text and " N " not in text and "[N]" not in text
    assert main(["simulate", str(path), "--case", "paper-1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["estimated"], out["unit"]) == ("tau_ext", "N*m")


@pytest.mark.parametrize("name", ["push", "stepping"])
def test_application_profiles_need_the_files_stage(name, tmp_path, capsys, rotary_controllers):
    """push and stepping belong to an application ([control.stage]): the rotary joint
    has none, so they are refused with one line; the RFSEA's XY stage has both."""
    m, designs, ctl, path = rotary_controllers("table")
    assert profile_names(ctl) == ("paper-1", "paper-2")
    assert main(["simulate", str(path), "--control", "zero-force", "--profile", name]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--profile" in err and name in err
    with pytest.raises(ControlError, match=r"\[control.stage\]") as err:
        profile(name, ctl)
    assert err.value.key == "control.profile"


def test_the_xy_stage_is_the_rfsea_files_application(control_setup):
    _, _, ctl = control_setup("rfsea")
    stage = ctl.stage
    assert (stage.name, stage.axes, stage.second_share, stage.push_speed) == (
        "xy", ("x", "y"), 0.5, PUSH_SPEED)
    assert profile_names(ctl) == PROFILES
    assert profile("stepping", ctl).description == (
        "70 kg person stepping at 1.8 steps/s: lateral 41 N bursts (x), "
        "anterior-posterior 103 N (y)")
    _, _, fsea = control_setup("fsea")
    assert fsea.stage is None and fsea.axes == ("x",)
    assert profile_names(fsea) == ("paper-1", "paper-2")


def test_targets_in_scaled_units_are_read_in_si(tmp_path):
    """g*m^2 and mN*m*s/rad are converted to SI at load, like any parameter, and
    the conversion is recorded; the controller is the one of the SI table."""
    si = _actuator(tmp_path, rotary_controlled({"soft": (0.1, 1.0, 5.0)}), "si.toml")[0]
    scaled = _actuator(tmp_path, rotary_controlled(
        {"soft": (100.0, 1000.0, 0.005)}, ("g*m^2", "mN*m*s/rad", "kN*m/rad")), "scaled.toml")[0]
    assert scaled.controller.impedance_gains["soft"] == pytest.approx((0.1, 1.0, 5.0))
    np.testing.assert_allclose(scaled.controller.loop.A, si.controller.loop.A)
    assert (scaled.controller.units.mass, scaled.controller.units.stiffness) == (
        "kg*m^2", "N*m/rad")
    converted = {c.name for c in scaled.topology.conversions}
    assert "control.impedance.soft.mass.value" in converted


@pytest.mark.parametrize("kind, bad, known", [("table", "impedance-low", "impedance-soft"),
                                              ("scaled", "impedance-soft", "impedance-high")])
def test_a_mode_the_file_does_not_have_is_a_usage_error(kind, bad, known, capsys,
                                                        rotary_controllers):
    *_, path = rotary_controllers(kind)
    assert main(["simulate", str(path), "--control", bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--control: {bad}: not a control mode" in err
    assert known in err


@pytest.mark.parametrize("bandwidth", [1.5, 3.0])
def test_the_files_bandwidth_sets_the_inner_loop(tmp_path, bandwidth, rotary_controllers):
    act, _ = _actuator(tmp_path, rotary_controlled(ROTARY_TARGETS,
                                                   extra=f"bandwidth = {bandwidth}"))
    ctl = act.controller
    assert ctl.gains.wc == pytest.approx(bandwidth * ctl.nominal.wn)
    assert ctl.gains.kp == pytest.approx(bandwidth**2 - 1)
    default = rotary_controllers("table")[2]
    assert default.gains.wc == pytest.approx(2 * default.nominal.wn)


# --------------------------------------------------------------------------- any topology

FRESH_DIR = DERIVE.parent / "tests" / "data" / "topologies"
FRESH = sorted(p.stem for p in FRESH_DIR.glob("*.toml"))
#: the fresh topologies whose sensors give no EFO (Kalman filter only)
KF_ONLY = ("flange_bar", "three_mass", "torque_sensor")


@pytest.fixture(scope="module")
def fresh():
    """``get(name)``: a topology of tests/data/topologies, loaded once."""
    import rfsea_gen
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = rfsea_gen.load(FRESH_DIR / f"{name}.toml")
        return cache[name]
    return get


def test_the_kf_only_topologies_are_the_ones_without_an_efo(fresh):
    assert tuple(n for n in FRESH if fresh(n).observers.efo is None) == KF_ONLY


@pytest.mark.parametrize("name", FRESH)
def test_open_mode_runs_on_every_topology_without_a_controller(name, fresh, capsys):
    """``--control open``: the profile's torque straight to the plant, the observers
    estimating, whether or not a controller (or an EFO) exists."""
    act = fresh(name)
    assert main(["simulate", str(FRESH_DIR / f"{name}.toml"), "--control", "open",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rms = out["axes"]["x"]["rms"]
    assert out["control"] == "open" and rms["kf"] < 0.1 * _force_scale(act)
    assert (rms["efo"] is None) == (act.observers.efo is None)
    assert (rms["static"] is None) == (act.observers.static_row is None)


def _force_scale(act):
    from rfsea_gen.simulate import plant_cases
    return plant_cases(act.observers)["paper-2"].force_amplitude


@pytest.mark.parametrize("name", KF_ONLY)
def test_open_mode_without_an_efo_is_the_plant_and_the_kalman_filter(name, fresh):
    """The run equals the plant driven by the profile's torque, and the KF's estimate
    equals its recursion on the recorded samples."""
    from rfsea_gen.simulate import plant_cases, run_observers
    act = fresh(name)
    signals = act.signals
    assert act.controller is None and "no EFO" in act.controller_note
    prof = profile("paper-2", signals, plant_cases(act.observers))
    r = stage_mod.simulate_axis(act.observers, signals, act.model, signals.mode("open"),
                                Excitation.of(prof, duration=0.5, settle=0.2))
    np.testing.assert_allclose(r.torque, prof.torque(r.t), atol=1e-15)
    replayed = run_observers(act.observers, r.torque, r.measurements)
    np.testing.assert_allclose(r.estimates.kf, replayed.kf, rtol=1e-9,
                               atol=1e-9 * np.abs(replayed.kf).max())
    assert r.estimates.efo is None and not np.isfinite(signals.load_mass)
    assert "push" not in profile_names(signals)


@pytest.mark.parametrize("name", KF_ONLY)
def test_closed_modes_without_an_efo_are_refused_in_one_line(name, capsys):
    assert main(["simulate", str(FRESH_DIR / f"{name}.toml"), "--control", "zero-force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no EFO" in err and "--control open" in err


def test_the_nominal_resonance_is_the_mode_that_carries_the_gain(fresh):
    """cable_sea: the spring's 30 Hz pair carries the command -> spring torque gain,
    not the faster capstan-cable mode at 122 Hz."""
    from rfsea_gen.control import nominal_model
    act = fresh("cable_sea")
    Pn = nominal_model(act.model, act.observers)
    n = act.model.n_plant_states
    fastest = max(np.linalg.eigvals(act.model.A[:n, :n]), key=lambda p: p.imag)
    assert Pn.wn / (2 * np.pi) == pytest.approx(30.03, abs=0.05)
    assert abs(fastest) / (2 * np.pi) > 120 and Pn.zeta < 0.05


def test_dominant_pair_weighs_each_mode_by_its_low_frequency_gain():
    """Two decoupled modes: the slow one carries 0.9 of the DC gain, the fast one
    0.1; the pair is the slow one whichever comes first in A."""
    from rfsea_gen.control import dominant_pair

    def mode(hz, zeta):
        w = 2 * np.pi * hz
        return np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]), w
    (A1, w1), (A2, w2) = mode(30.0, 0.02), mode(120.0, 0.1)
    A = scipy.linalg.block_diag(A2, A1)
    b = np.array([0.0, 1.0, 0.0, 1.0])
    c = np.array([0.1 * w2 * w2, 0.0, 0.9 * w1 * w1, 0.0])
    assert abs(dominant_pair(A, b, c)) == pytest.approx(w1)
    c_fast = np.array([0.9 * w2 * w2, 0.0, 0.1 * w1 * w1, 0.0])
    assert abs(dominant_pair(A, b, c_fast)) == pytest.approx(w2)
    assert dominant_pair(np.diag([-1.0, -2.0]), np.ones(2), np.ones(2)) is None


@pytest.mark.parametrize("name", SHIPPED)
def test_the_shipped_nominal_models_keep_their_only_complex_pair(name, shipped_actuator):
    """One complex pair: the old rule (the largest imaginary part) and the new agree,
    so the shipped controllers (and their golden headers) do not move."""
    from rfsea_gen.control import nominal_model
    act = shipped_actuator(name)
    Pn = nominal_model(act.model, act.observers)
    n = act.model.n_plant_states
    poles = np.linalg.eigvals(act.model.A[:n, :n])
    assert np.sum(poles.imag > 1e-9 * np.abs(poles).max()) == 1
    assert Pn.wn == pytest.approx(abs(max(poles, key=lambda p: p.imag)), rel=1e-12)


def test_an_inner_loop_unstable_by_itself_is_named(fresh):
    """cable_sea: tuned on the right (30 Hz) resonance, the inner loop still goes
    unstable through the capstan-cable mode the nominal model leaves out; the
    note says so instead of blaming the impedances."""
    act = fresh("cable_sea")
    assert act.controller is None
    note = act.controller_note
    assert "inner force loop (60.1 Hz, tuned on the 30 Hz resonance)" in note
    assert "unstable on cable_sea by itself" in note and "impedance" not in note
