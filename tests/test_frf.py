"""Frequency responses: values, resonances, antiresonances, the frf command."""

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import rfsea_gen
from rfsea_gen import frf
from rfsea_gen.cli import main
from rfsea_gen.topology import LAPLACE

from harness import DERIVE
from topologies import two_mass


@pytest.fixture(scope="module")
def rfsea_model(shipped_actuator):
    return shipped_actuator("rfsea").model


def test_responses_equal_transfer_and_resolvent(rfsea_model):
    m = rfsea_model
    f = frf.frequency_grid(0.5, 200.0, 50)
    fr = frf.frequency_response(m, f)
    s = 2j * np.pi * f
    assert fr.values.shape == (50, len(m.coordinates), len(m.all_inputs))
    np.testing.assert_allclose(fr.values, m.transfer(s), rtol=1e-12)
    A, B, C = m.plant_state_space()
    resolvent = np.stack([C @ np.linalg.solve(sk * np.eye(len(A)) - A, B) for sk in s])
    np.testing.assert_allclose(fr.values, resolvent, rtol=1e-8)
    assert fr.inputs == ("tau_m", "F_ext") and fr.outputs == ("theta_m", "x_s", "x_l")
    assert len(fr.responses) == 6


def test_default_grid():
    f = frf.frequency_grid()
    assert len(f) == frf.DEFAULT_POINTS
    assert f[0] == pytest.approx(0.5) and f[-1] == pytest.approx(200.0)
    np.testing.assert_allclose(np.diff(np.log(f)), np.log(400) / (len(f) - 1))


@pytest.mark.parametrize("bad", [(0, 10), (-1, 10), (10, 10), (20, 10), (1, np.inf)])
def test_grid_refuses_bad_band(bad):
    with pytest.raises(ValueError):
        frf.frequency_grid(*bad)


@pytest.mark.parametrize("name", ["rfsea", "rfsea_twomass"])
def test_resonances_are_the_eigenvalues(shipped_actuator, name):
    m = shipped_actuator(name).model
    n = m.n_dof
    eig = np.linalg.eigvals(m.A[:2 * n, :2 * n])  # the augmented A without F_ext
    pair = [p for p in eig if p.imag > 0]
    assert len(pair) == 1
    fr = frf.frequency_response(m)
    for r in fr.responses:
        assert len(r.resonances) == 1
        assert r.resonances[0].frequency_hz == pytest.approx(abs(pair[0]) / (2 * np.pi), rel=1e-9)
        assert r.resonances[0].damping == pytest.approx(-pair[0].real / abs(pair[0]), rel=1e-9)


def test_unlumped_load_antiresonance(rfsea_model):
    values = rfsea_model.parameters
    expected = np.sqrt(values["K_s"] / values["M_s"]) / (2 * np.pi)
    r = frf.frequency_response(rfsea_model).response("x_l", "tau_m")
    assert len(r.antiresonances) == 1
    assert r.antiresonances[0].frequency_hz == pytest.approx(expected, rel=0.005)
    zeta = values["B_s"] / (2 * np.sqrt(values["K_s"] * values["M_s"]))
    assert r.antiresonances[0].damping == pytest.approx(zeta, rel=1e-6)
    # and the magnitude really dips there
    f = frf.frequency_grid(10, 40, 2000)
    g = np.abs(frf.frequency_response(rfsea_model, f).values[:, 2, 0] * f**2)
    assert f[np.argmin(g)] == pytest.approx(expected, rel=0.01)


def test_two_mass_model_has_no_load_antiresonance(shipped_actuator):
    r = frf.frequency_response(shipped_actuator("rfsea_twomass").model).response("x_l", "tau_m")
    assert r.antiresonances == ()


def test_numerators_reproduce_the_responses(rfsea_model):
    """The cleaned numerator over det(sI - A) is the response; no spurious zeros."""
    m = rfsea_model
    A, _, _ = m.plant_state_space()
    s = 2j * np.pi * np.array([0.7, 3.0, 10.0, 19.0, 150.0])
    G = m.transfer(s)
    for i, output in enumerate(m.coordinates):
        for j, input in enumerate(m.all_inputs):
            num = frf.numerator(m, output, input)
            np.testing.assert_allclose(np.polyval(num, s) / np.polyval(np.poly(A), s),
                                       G[:, i, j], rtol=1e-7)
            z = frf.zeros(m, output, input)
            assert len(z) == len(num) - 1
            assert np.all(np.abs(z) < 1e4)  # rad/s: no zero from leading-coefficient noise


def test_pole_zero_cancellation_is_dropped():
    p = np.array([-1 + 10j, -1 - 10j, -2 + 20j, -2 - 20j])
    kept_p, kept_z = frf._cancel(p, np.array([-1 + 10j, -1 - 10j, -3 + 5j, -3 - 5j]))
    assert [m.frequency_hz for m in frf.modes(kept_p)] == [pytest.approx(abs(-2 + 20j) / 2 / np.pi)]
    assert len(frf.modes(kept_z)) == 1


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_shape(capsys):
    out = _json(capsys, ["frf", str(DERIVE / "rfsea.toml"), "--json",
                         "--compare", str(DERIVE / "rfsea_twomass.toml")])
    assert out["topology"] == "rfsea"
    assert len(out["responses"]) == 6
    keys = {"input", "output", "resonances_hz", "resonance_damping", "antiresonances_hz",
            "antiresonance_damping"}
    for r in out["responses"] + out["compare"][0]["responses"]:
        assert set(r) == keys
        assert len(r["resonances_hz"]) == len(r["resonance_damping"])
    assert [c["topology"] for c in out["compare"]] == ["rfsea_twomass"]
    xl = next(r for r in out["responses"] if (r["output"], r["input"]) == ("x_l", "tau_m"))
    assert xl["antiresonances_hz"] == [pytest.approx(18.92, abs=0.01)]
    assert xl["resonances_hz"] == [pytest.approx(10.78, abs=0.01)]


def test_json_without_compare_has_no_compare_key(capsys):
    out = _json(capsys, ["frf", str(DERIVE / "rfsea.toml"), "--json", "--param", "M_s=20"])
    assert "compare" not in out
    xl = next(r for r in out["responses"] if (r["output"], r["input"]) == ("x_l", "tau_m"))
    assert xl["antiresonances_hz"][0] == pytest.approx(np.sqrt(141350 / 20) / 2 / np.pi, rel=1e-3)


def test_text_table(capsys):
    assert main(["frf", str(DERIVE / "rfsea.toml")]) == 0
    out = capsys.readouterr().out
    assert "x_l/tau_m" in out and "18.92 Hz" in out and "10.78 Hz" in out


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG\r\n\x1a\n"), (".svg", b"<?xml")])
def test_plot_written(tmp_path, capsys, suffix, magic):
    path = tmp_path / f"frf{suffix}"
    assert main(["frf", str(DERIVE / "rfsea.toml"), "--compare",
                 str(DERIVE / "rfsea_twomass.toml"), "--plot", str(path)]) == 0
    assert path.read_bytes().startswith(magic)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left behind


@pytest.mark.parametrize("band", [["--fmin", "0"], ["--fmin", "-1"], ["--fmax", "-5"],
                                  ["--fmin", "10", "--fmax", "10"],
                                  ["--fmin", "100", "--fmax", "10"], ["--fmax", "inf"],
                                  ["--fmin", "nan"]])
def test_bad_band_exits_2(capsys, tmp_path, band):
    plot = tmp_path / "x.png"
    assert main(["frf", str(DERIVE / "rfsea.toml"), "--plot", str(plot)] + band) == 2
    err = capsys.readouterr().err
    assert err.startswith("rfsea-gen: error: --fmin/--fmax:") and err.count("\n") == 1
    assert not plot.exists()


def test_bad_plot_suffix_exits_2(capsys, tmp_path):
    assert main(["frf", str(DERIVE / "rfsea.toml"), "--plot", str(tmp_path / "x.jpeg")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- zeros

DATA = Path(__file__).resolve().parent / "data" / "topologies"
FRESH = sorted(p.stem for p in DATA.glob("*.toml"))


def _exact_roots(polynomial, values):
    """Roots of a symbolic numerator at ``values``, in exact rational arithmetic."""
    exact = {s: sp.Rational(values[s.name]) for s in polynomial.free_symbols
             if s.name in values}
    poly = sp.Poly(sp.expand(polynomial.xreplace(exact)), LAPLACE)
    return np.array([complex(r) for r in poly.nroots(n=30)], dtype=complex)


def _same_roots(a, b, scale):
    """Every root of ``a`` matches one of ``b`` (relative 1e-6, absolute on ``scale``)."""
    b = list(b)
    for r in a:
        k = int(np.argmin([abs(r - q) for q in b])) if b else -1
        if k < 0 or abs(r - b[k]) > 1e-6 * max(abs(r), 1e-6 * scale):
            return False
        b.pop(k)
    return not b


def test_flange_bar_hand_derived_zero(fresh_actuator):
    """theta_g/tau_ext = K_s*(B_b*s + K_b)/Delta(s), Delta's leading coefficient
    J_f*J_m*J_o*N^2 (the file's hand derivation): one real zero at -K_b/B_b and
    no antiresonance (ss2tf's noise gave 16.9 kHz and 19.2 kHz ones)."""
    m = fresh_actuator("flange_bar").model
    v = m.parameters
    np.testing.assert_allclose(frf.zeros(m, "theta_g", "tau_ext"), [-v["K_b"] / v["B_b"]],
                               rtol=1e-9)
    monic = v["J_f"] * v["J_m"] * v["J_o"] * v["N"] ** 2
    np.testing.assert_allclose(frf.numerator(m, "theta_g", "tau_ext"),
                               np.array([v["B_b"], v["K_b"]]) * v["K_s"] / monic, rtol=1e-9)
    fr = frf.frequency_response(m)
    for out, inp in [("theta_g", "tau_ext"), ("theta_m", "tau_ext"), ("theta_f", "tau_m")]:
        assert fr.response(out, inp).antiresonances == ()


@pytest.mark.parametrize("c", [0.5, 2.0, 40.0])
def test_two_mass_chain_hand_derived_zero(tmp_path, c):
    """Force on x_1, spring k and damper c to x_2: x_2/F = (c*s + k)/Delta(s),
    one zero at exactly -k/c however far above the modes it lies."""
    path = tmp_path / "two_mass.toml"
    path.write_text(two_mass(c=c))
    m = rfsea_gen.load(path).model
    k = m.parameters["k_s"]
    inp = m.all_inputs[0]
    assert list(frf.zeros(m, "x_2", inp)) == [pytest.approx(-k / c, rel=1e-9)]
    assert frf.frequency_response(m).response("x_2", inp).antiresonances == ()


@pytest.mark.parametrize("name", FRESH)
def test_zeros_are_the_symbolic_numerators_roots(fresh_actuator, name):
    """On every fresh topology, each response's zeros are the exact roots of its
    symbolic numerator, and the numerator over det(sI - A) is the response."""
    act = fresh_actuator(name)
    m, d = act.model, act.derivation
    A, _, _ = m.plant_state_space()
    scale = np.abs(np.linalg.eigvals(A)).max()
    s = 1j * scale * np.array([0.013, 0.17, 0.6, 1.9])
    G = m.transfer(s)
    for i, out in enumerate(m.coordinates):
        for j, inp in enumerate(m.all_inputs):
            z = frf.zeros(m, out, inp)
            assert _same_roots(z, _exact_roots(d.numerators[i, j], m.parameters), scale), \
                f"{out}/{inp}: {z}"
            num = frf.numerator(m, out, inp)
            assert len(num) == len(z) + 1
            np.testing.assert_allclose(np.polyval(num, s) / np.polyval(np.poly(A), s),
                                       G[:, i, j], rtol=1e-7)


def test_unreached_coordinate_has_a_zero_numerator(tmp_path):
    """An input that does not reach a coordinate: numerator 0, no zeros."""
    path = tmp_path / "two_mass.toml"
    path.write_text(two_mass(c=1.0))
    m = rfsea_gen.load(path).model
    A, B, C = m.plant_state_space()
    assert frf._pencil_zeros(A, np.zeros((len(A), 1)), C[[0]]) is None


@pytest.mark.parametrize("name", ["flange_bar", "three_mass"])
def test_text_table_columns_line_up(fresh_actuator, name):
    """Two resonances (or a long response name) widen their column instead of
    pushing the antiresonances out of line."""
    lines = frf.report_lines(frf.frequency_response(fresh_actuator(name).model))
    header, rows = lines[2], lines[3:]
    column = header.index("antiresonances")
    for row in rows:
        assert row[column - 1] == " " and row[column] != " ", row
        assert row[column:].startswith("-") or row[column].isdigit(), row
