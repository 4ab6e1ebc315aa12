"""Checking the derivation against the paper's printed equations."""

import json

import pytest

from rfsea_gen.checks import Status, all_ok, check
from rfsea_gen.cli import main
from rfsea_gen.lagrange import derive
from rfsea_gen.topology import loads

from harness import DERIVE, same

AGREE = ["eq10", "eq12", "eq13", "alpha", "a1", "a3", "a5", "a6", "a7", "b1", "b2"]
ERRATA = ["eq11", "a2", "a4", "a8"]


@pytest.fixture(scope="module")
def results(shipped_actuator):
    return {r.name: r for r in shipped_actuator("rfsea").checks()}


def test_every_printed_equation_is_checked(results):
    assert sorted(results) == sorted(AGREE + ERRATA)


@pytest.mark.parametrize("name", AGREE)
def test_printed_equation_agrees(results, name):
    r = results[name]
    assert r.status is Status.AGREES, r.evidence
    assert r.consistent, r.evidence
    assert r.relative < 1e-9, r.evidence


@pytest.mark.parametrize("name", ERRATA)
def test_erratum_is_a_real_disagreement(results, name):
    r = results[name]
    assert r.status is Status.ERRATUM
    assert r.relative > 1e-3


def test_dimension_evidence(results):
    assert not results["eq11"].consistent
    assert not results["a2"].consistent
    assert results["a4"].consistent
    assert results["a1"].consistent


@pytest.mark.parametrize("name, correction", [
    ("a2", "-(B_l*M_s + B_m*M_l*N_m**2 + B_m*M_s*N_m**2)"),
    ("a4", "M_s*N_m"),
    ("a8", "J_m*N_m**2"),
])
def test_derived_forms_are_the_corrections(results, name, correction):
    assert same(results[name].derived_expr, correction)


def test_derived_equation_is_the_corrected_print(results, rfsea):
    """(11) printed ``K_s`` where the derivation has ``K_s x_s``: the derived right-hand
    side is the printed one with ``-K_s/N_m`` replaced by ``-K_s x_s/N_m``."""
    derived = results["eq11"].derived_expr
    _, printed_rhs = next(r.printed for r in rfsea.topology.references if r.name == "eq11")
    assert same(derived.rhs - printed_rhs, "K_s/N_m - K_s*x_s/N_m")


def _rfsea_without(name):
    text = (DERIVE / "rfsea.toml").read_text()
    start = text.index(f"[references.{name}]")
    block_end = text.index("[references.", start + 5)
    block = text[start:block_end]
    lines = [ln for ln in block.splitlines() if not ln.startswith("erratum")]
    return text[:start] + "\n".join(lines) + "\n\n" + text[block_end:]


def test_unrecorded_disagreement_fails(tmp_path, capsys):
    path = tmp_path / "rfsea.toml"
    path.write_text(_rfsea_without("a4"))
    assert main(["check", str(path)]) == 1
    assert "a4       DISAGREES" in capsys.readouterr().out


def test_erratum_on_a_correct_equation_is_stale():
    text = (DERIVE / "rfsea.toml").read_text().replace(
        'printed = "K_s*M_l*N_m"', 'printed = "K_s*M_l*N_m"\nerratum = "wrongly suspected"')
    results = {r.name: r for r in check(derive(loads(text)))}
    assert results["a1"].status is Status.STALE_ERRATUM
    assert not all_ok(results.values())


def test_check_json(capsys):
    assert main(["check", str(DERIVE / "rfsea.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is True
    assert {"name", "status", "printed", "derived", "evidence"} <= set(out["checks"][0])
    assert {c["name"]: c["status"] for c in out["checks"]}["a8"] == "erratum"


def _with_reference(block):
    return (DERIVE / "rfsea.toml").read_text() + "\n" + block


def test_coordinate_free_equation_reference():
    text = _with_reference('[references.trivial]\nkind = "equation"\nprinted = "0 = 0"\n')
    results = {r.name: r for r in check(derive(loads(text)))}
    assert results["trivial"].status is Status.AGREES


@pytest.mark.parametrize("block, key", [
    ('[references.far]\nkind = "denominator"\nmatrix = "A"\nrows = [99]\nprinted = "1"\n',
     "references.far"),
    ('[references.far]\nkind = "entry"\nmatrix = "B"\nrow = 9\ncol = 9\nprinted = "1"\n',
     "references.far"),
])
def test_reference_outside_the_model_is_a_located_error(tmp_path, capsys, block, key):
    path = tmp_path / "rfsea.toml"
    path.write_text(_with_reference(block))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f": {key}: " in err and err.count("\n") == 1


@pytest.mark.parametrize("name", ["reflected", "a_much_longer_reference_name", "r"])
def test_status_column_aligns_on_the_longest_name(tmp_path, capsys, name):
    path = tmp_path / "rfsea.toml"
    path.write_text(_with_reference(f'[references.{name}]\nkind = "equation"\nprinted = "0 = 0"\n'))
    main(["check", str(path)])
    lines = [ln for ln in capsys.readouterr().out.splitlines()
             if ln and not ln.startswith(" ") and ln.split()[0] in AGREE + ERRATA + [name]]
    assert len(lines) == len(AGREE + ERRATA) + 1
    width = max(8, len(name))
    for ln in lines:
        assert ln[width] == " " and ln[width + 1] != " ", ln
        assert ln[width + 1:].split()[0] in {s.value.upper() for s in Status}, ln


_SPRING_MASS = """
[topology]
name = "sensed"
[parameters]
m = { value = 2.0, unit = "kg" }
b = { value = 3.0, unit = "N*s/m" }
c = { value = 50.0, unit = "N/m" }
[coordinates]
z = { unit = "m" }
[energy]
kinetic = "1/2*m*diff(z)^2"
potential = "1/2*c*z^2"
dissipation = "1/2*b*diff(z)^2"
[inputs]
f = { unit = "N", acts_on = "z" }
w = { unit = "N", acts_on = "z", estimated = true }
[outputs]
spring = { value = "c*z", unit = "N" }
force = { value = "c*z + b*diff(z)", unit = "N" }
[model]
independent = ["z"]
measured = ["z"]
"""


@pytest.mark.parametrize("pair, printed, status", [
    ("spring/f", "c/(m*s^2 + b*s + c)", Status.AGREES),
    ("force/w", "(b*s + c)/(m*s^2 + b*s + c)", Status.AGREES),
    ("force/f", "c/(m*s^2 + b*s + c)", Status.DISAGREES),     # the velocity term left out
])
def test_transfer_reference_to_an_output(pair, printed, status):
    text = _SPRING_MASS + f'[references.sensor]\nkind = "transfer"\nprinted = {{ "{pair}" = "{printed}" }}\n'
    (result,) = check(derive(loads(text)))
    assert result.status is status, result.evidence
    assert result.evidence[0].consistent   # N per N, as the output's unit says


def test_transfer_reference_to_no_signal_is_a_located_error(tmp_path, capsys):
    path = tmp_path / "sensed.toml"
    path.write_text(_SPRING_MASS + '[references.sensor]\nkind = "transfer"\n'
                    'printed = { "tau_s/f" = "1/s" }\n')
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert ": references.sensor: " in err and "tau_s/f" in err and err.count("\n") == 1
