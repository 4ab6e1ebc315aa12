"""The command line: shapes that scripts rely on."""

import json
import os
import re
import subprocess
import sys

from pathlib import Path

import numpy as np
import pytest
import sympy

from rfsea_gen import cli, examples
from rfsea_gen import load as load_actuator
from rfsea_gen.cli import main
from rfsea_gen.render import artefacts
from rfsea_gen.topology import load

from harness import DERIVE, SHIPPED, same


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_ss_json_is_the_papers_model(capsys):
    out = _json(capsys, ["ss", str(DERIVE / "rfsea.toml"), "--json"])
    assert {"topology", "states", "inputs", "outputs", "A", "B", "C", "D"} <= set(out)
    assert out["topology"] == "rfsea"
    assert out["states"] == ["theta_m", "x_s", "theta_m_dot", "x_s_dot", "F_ext"]
    assert out["inputs"] == ["tau_m"] and out["outputs"] == ["theta_m", "x_s"]
    A, B, C = (np.array(out[k]) for k in "ABC")
    assert A.shape == (5, 5) and B.shape == (5, 1) and C.shape == (2, 5)
    assert np.all(A[4] == 0) and np.all(A[:, 0] == 0)
    np.testing.assert_array_equal(C, [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0]])
    alpha = 22 * 10 + 0.64e-5 * 22 * 7854**2 + 0.64e-5 * 10 * 7854**2
    assert A[2, 1] == pytest.approx(141350 * 22 * 7854 / alpha, rel=1e-12)
    assert B[2, 0] == pytest.approx(7854**2 * 32 / alpha, rel=1e-12)


def test_param_override(capsys):
    base = _json(capsys, ["ss", str(DERIVE / "rfsea.toml"), "--json"])
    heavy = _json(capsys, ["ss", str(DERIVE / "rfsea.toml"), "--json", "--param", "M_l=44"])
    assert heavy["parameters"]["M_l"] == 44.0
    assert heavy["A"][2][1] != base["A"][2][1]


@pytest.mark.parametrize("bad", ["M_l", "M_l=abc", "M_l=nan", "M_q=1", "M_l=-2"])
def test_bad_param_override(capsys, bad):
    assert main(["ss", str(DERIVE / "rfsea.toml"), "--param", bad]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rfsea-gen: error:") and err.count("\n") == 1


@pytest.mark.parametrize("name", SHIPPED)
def test_tf_json_poles_match_state_space(capsys, shipped_actuator, name):
    tf = _json(capsys, ["tf", str(DERIVE / f"{name}.toml"), "--json"])
    ss = _json(capsys, ["ss", str(DERIVE / f"{name}.toml"), "--json"])
    poles = [complex(*p) for p in tf["poles"]]
    n = (len(ss["states"]) - 1) // 2
    eig = np.linalg.eigvals(np.array(ss["A"])[: 2 * n, : 2 * n])
    np.testing.assert_allclose(sorted(poles, key=lambda z: (z.real, z.imag)),
                               sorted(eig, key=lambda z: (z.real, z.imag)), rtol=1e-6, atol=1e-9)
    # a transfer to every coordinate, in the file's order
    coordinates = [c.name for c in shipped_actuator(name).topology.coordinates]
    assert tf["outputs"] == coordinates


@pytest.mark.parametrize("flag", [[], ["--latex"]])
@pytest.mark.parametrize("command", ["ss", "tf"])
def test_text_outputs(capsys, command, flag):
    assert main([command, str(DERIVE / "rfsea.toml")] + flag) == 0
    out = capsys.readouterr().out
    assert ("K_{s}" in out) if flag else ("K_s" in out)


def test_ss_text_prints_the_derivation(capsys, rfsea):
    """Every nonzero entry of the symbolic A and B, read back, is the derivation's."""
    assert main(["ss", str(DERIVE / "rfsea.toml")]) == 0
    entries = re.findall(r"^  ([AB])\[(\d+),(\d+)\] = (.+)$", capsys.readouterr().out, re.M)
    printed = {(m, int(i) - 1, int(j) - 1): text for m, i, j, text in entries}
    matrices = {"A": rfsea.A, "B": rfsea.B}
    assert set(printed) == {(m, i, j) for m, M in matrices.items()
                            for i in range(M.rows) for j in range(M.cols) if M[i, j] != 0}
    for (m, i, j), text in printed.items():
        assert same(matrices[m][i, j], text), f"{m}[{i + 1},{j + 1}] = {text}"


def test_ss_json_symbolic_is_the_derivation(capsys, rfsea):
    out = _json(capsys, ["ss", str(DERIVE / "rfsea.toml"), "--json"])
    for name in "ABCD":
        matrix, rows = getattr(rfsea, name), out["symbolic"][name]
        assert (len(rows), len(rows[0])) == matrix.shape, name
        for i, row in enumerate(rows):
            for j, text in enumerate(row):
                assert same(matrix[i, j], text), f"{name}[{i + 1},{j + 1}] = {text}"


def test_tf_text_prints_the_derivation(capsys, rfsea):
    """Every printed numerator over the printed Delta(s) is the derivation's transfer."""
    assert main(["tf", str(DERIVE / "rfsea.toml")]) == 0
    out = capsys.readouterr().out
    delta = re.search(r"^  Delta\(s\) = (.+)$", out, re.M)[1]
    ratios = re.findall(r"^  (\w+)/(\w+) = \((.+)\) / Delta\(s\)$", out, re.M)
    assert sorted((o, i) for o, i, _ in ratios) == sorted(
        (c.name, u) for c in rfsea.topology.coordinates for u in rfsea.all_inputs)
    for output, input, numerator in ratios:
        assert same(rfsea.transfer(output, input), f"({numerator}) / ({delta})"), (output, input)


@pytest.mark.parametrize("argv", [
    ["ss", "{f}"], ["tf", "{f}"], ["check", "{f}"], ["generate", "{f}", "--check"],
    ["frf", "{f}"], ["simulate", "{f}"],
])
def test_every_command_takes_param(capsys, argv):
    """``--param`` is validated by every command that reads a topology."""
    argv = [a.format(f=DERIVE / "fsea.toml") for a in argv]
    assert main(argv + ["--param", "M_q=1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "parameters.M_q: no such parameter" in err


def test_stale_output_exits_1_and_says_how_to_regenerate(tmp_path, capsys):
    path = str(DERIVE / "fsea.toml")
    assert main(["generate", path, "--out", str(tmp_path), "--check"]) == 1
    assert f"rfsea-gen generate {path}" in capsys.readouterr().err
    assert main(["generate", path, "--out", str(tmp_path)]) == 0
    assert main(["generate", path, "--out", str(tmp_path), "--check"]) == 0


@pytest.mark.slow
def test_python_dash_m(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rfsea_gen", "--version"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.startswith("rfsea-gen ")


def _one_line_error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("rfsea-gen: error:") and err.count("\n") == 1
    return err


def test_generate_works_from_any_directory(tmp_path, monkeypatch, capsys):
    """An absolute and a relative topology path, from a directory outside the repository."""
    monkeypatch.chdir(tmp_path)
    topology = DERIVE / "fsea.toml"
    assert main(["generate", str(topology), "--out", "out/relative"]) == 0
    assert main(["generate", os.path.relpath(topology), "--out", str(tmp_path / "abs")]) == 0
    written = [{str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file()}
               for out in (tmp_path / "out" / "relative", tmp_path / "abs")]
    assert sorted(written[0]) == sorted(output for _, output in artefacts("fsea"))
    assert written[0] == written[1]


def test_init_writes_a_topology_file_that_generates(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "my_sea"]) == 0
    assert capsys.readouterr().out == "my_sea.toml\n"
    assert load("my_sea.toml").name == "my_sea"
    assert main(["generate", "my_sea.toml", "--out", "firmware/generated"]) == 0
    header = (tmp_path / "firmware/generated/my_sea/my_sea_observer.h").read_text()
    assert "run `rfsea-gen generate my_sea.toml`" in header and "make" not in header[:400]
    assert "my_sea_kf_step" in header


@pytest.mark.parametrize("example", examples.names())
def test_init_from_each_example(tmp_path, capsys, example):
    out = tmp_path / "new" / "dir"
    assert main(["init", f"my_{example}", "--from", example, "--out", str(out)]) == 0
    written = out / f"my_{example}.toml"
    assert capsys.readouterr().out == f"{written}\n"
    assert load(written).name == f"my_{example}"
    assert [p.name for p in out.iterdir()] == [written.name]  # no temporary left behind


def test_init_help_names_the_examples_and_the_default(capsys):
    with pytest.raises(SystemExit):
        main(["init", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert all(name in out for name in examples.names())
    assert f"default: {examples.default()}" in out


def test_init_refuses_to_overwrite(tmp_path, capsys):
    existing = tmp_path / "my_sea.toml"
    existing.write_text("mine\n")
    err = _one_line_error(capsys, ["init", "my_sea", "--out", str(tmp_path)])
    assert str(existing) in err and "already exists" in err
    assert existing.read_text() == "mine\n"
    assert [p.name for p in tmp_path.iterdir()] == ["my_sea.toml"]


@pytest.mark.parametrize("name", ["x-y", "1x", "kf", "../evil"])
def test_init_refuses_a_bad_name(tmp_path, capsys, name):
    err = _one_line_error(capsys, ["init", name, "--out", str(tmp_path)])
    assert "init: NAME: name" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [
    ["report", "{f}", "--out", "{d}/report"],
    ["simulate", "{f}", "--plot", "{d}/sim.png"],
    ["frf", "{f}", "--plot", "{d}/frf.svg"],
])
def test_missing_matplotlib_is_one_line_before_any_work(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib fails
    monkeypatch.setattr(cli, "_load", lambda *a, **k: pytest.fail("work started"))
    argv = [a.format(f=DERIVE / "fsea.toml", d=tmp_path) for a in argv]
    err = _one_line_error(capsys, argv)
    assert "needs matplotlib: pip install 'rfsea-gen[plot]'" in err
    assert list(tmp_path.iterdir()) == []


TORQUE_SENSOR = Path(__file__).resolve().parent / "data" / "topologies" / "torque_sensor.toml"


def test_tf_text_covers_the_outputs(capsys):
    """tau_s = K_s*(theta_g - theta_l): its responses are printed with the
    coordinates', K_s times the difference of theirs."""
    assert main(["tf", str(TORQUE_SENSOR)]) == 0
    out = capsys.readouterr().out
    assert "and outputs [tau_s]" in out.splitlines()[0]
    ratios = {(o, i): n for o, i, n in re.findall(r"^  (\w+)/(\w+) = \((.+)\) / Delta\(s\)$",
                                                 out, re.M)}
    for input in ("tau_m", "tau_ext"):
        text = ratios["tau_s", input]
        names = {n: sympy.Symbol(n) for n in re.findall(r"[A-Za-z_]\w*", text)}
        assert same(sympy.sympify(text, locals=names),
                    f"K_s*(({ratios['theta_g', input]}) - ({ratios['theta_l', input]}))")


def test_tf_json_output_numerators_are_the_response(capsys):
    tf = _json(capsys, ["tf", str(TORQUE_SENSOR), "--json"])
    (signal,) = tf["signals"]
    assert signal["name"] == "tau_s" and signal["value"] == "K_s*(theta_g - theta_l)"
    model = load_actuator(TORQUE_SENSOR).model
    A, B, _ = model.plant_state_space()
    row = model.signal_row("tau_s")
    den = tf["denominator"]["coefficients"]
    for j, entry in enumerate(signal["numerators"]):
        assert entry["symbolic"] is not None
        for s in 1j * np.array([0.3, 5.0, 80.0]):
            direct = row @ np.linalg.solve(s * np.eye(len(A)) - A, B[:, j])
            got = np.polyval(entry["coefficients"], s) / np.polyval(den, s)
            assert got == pytest.approx(direct, rel=1e-7)
