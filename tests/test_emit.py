"""Generated artefacts: up to date, reproducible, atomic, and equal to the reference."""

import difflib
import json
import re
import os
import stat
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, strategies as st

from rfsea_gen.cli import main
from rfsea_gen.emit import check_output_directory, stale, write
from rfsea_gen.errors import OutputError
from rfsea_gen.numeric import build_functions
from rfsea_gen.printing import literal, literal_single
from rfsea_gen.render import artefacts

from harness import DERIVE, GENERATED, ROOT, SHIPPED, generated_module


@pytest.mark.parametrize("name", SHIPPED)
def test_generated_is_up_to_date(shipped_actuator, name):
    """Golden files: generated/ is what the templates make of derive/ now.

    A difference is either a regression or an intended change of the output;
    for the latter, refresh the golden files on purpose with `make generate`
    and review the diff before committing it."""
    act = shipped_actuator(name)
    stale = []
    for relative, text in act.render().items():
        path = GENERATED / relative
        committed = path.read_text() if path.is_file() else ""
        if committed != text:
            stale.append("".join(difflib.unified_diff(
                committed.splitlines(True), text.splitlines(True),
                f"committed/generated/{relative}", f"fresh/generated/{relative}")))
    if stale:
        pytest.fail(f"{len(stale)} golden file(s) of {name} differ from a fresh render. If the "
                    "change is intended, refresh them with `make generate` and review "
                    "`git diff generated/`:\n" + "".join(stale), pytrace=False)
    assert act.stale(GENERATED) == []  # and Actuator.stale agrees


def _artefacts(act):
    """The (template, output) pairs an actuator generates: the controller's only
    when it has one, the integer header's only when it can have one."""
    return artefacts(act.name, control=act.controller is not None,
                     integer=act.integer_note is None)


@pytest.mark.parametrize("name", SHIPPED)
def test_artefacts_carry_a_preamble_and_no_timestamp(shipped_actuator, name):
    pairs = _artefacts(shipped_actuator(name))
    assert {relative for _, relative in pairs} == {
        str(p.relative_to(GENERATED)) for p in (GENERATED / name).iterdir()
        if p.name != "__pycache__"}
    for template, relative in pairs:
        text = (GENERATED / relative).read_text()
        assert not re.search(r"\d{4}-\d\d-\d\d|\d\d:\d\d:\d\d", text), "timestamp"
        if template == "library.json.j2":  # the PlatformIO manifest: its description
            doc = json.loads(text)
            assert "do not edit" in doc["description"] and len(doc["description"]) < 400
            assert re.search(r"sha256 [0-9a-f]{64}", doc["description"])
            continue
        if template.endswith(".json.j2"):  # JSON has no comments: the source is a field
            doc = json.loads(text)
            assert doc["topology"]["name"] == doc["context"]["name"] == name
            assert len(doc["topology"]["source_sha256"]) == 64
            continue
        assert f"generated from templates/{template}" in text.splitlines()[0]
        assert "Do not edit" in text[:400]
        assert "sha256" in text[:2000]


@pytest.mark.slow
def test_byte_identical_across_hash_seeds(tmp_path, shipped_actuator):
    outputs = []
    for seed in ("1", "987654"):
        out = tmp_path / seed
        env = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run([sys.executable, "-m", "rfsea_gen.cli", "generate", "--out", str(out)]
                       + [str(DERIVE / f"{n}.toml") for n in SHIPPED],
                       check=True, env=env, capture_output=True, cwd=ROOT)
        outputs.append({p.relative_to(out): p.read_bytes() for p in sorted(out.rglob("*"))
                        if p.is_file()})
    assert outputs[0] == outputs[1]
    assert len(outputs[0]) == sum(len(_artefacts(shipped_actuator(n))) for n in SHIPPED)


def test_failing_generation_leaves_output_untouched(tmp_path, capsys):
    out = tmp_path / "gen"
    good = str(DERIVE / "rfsea.toml")
    assert main(["generate", "--out", str(out), good]) == 0
    before = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.rglob("*") if p.is_file()}
    bad = tmp_path / "rfsea.toml"
    bad.write_text((DERIVE / "rfsea.toml").read_text().replace("order = 2", "order = 1"))
    assert main(["generate", "--out", str(out), str(DERIVE / "fsea.toml"), str(bad)]) == 2
    assert "observer.q_filter.order" in capsys.readouterr().err
    after = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in out.rglob("*") if p.is_file()}
    assert after == before  # nothing rewritten, nothing half-written, fsea not written either


def test_check_reports_stale_output(tmp_path, capsys):
    out = tmp_path / "gen"
    good = str(DERIVE / "rfsea.toml")
    assert main(["generate", "--out", str(out), good]) == 0
    assert main(["generate", "--check", "--out", str(out), good]) == 0
    header = out / "rfsea" / "rfsea_observer.h"
    header.write_text(header.read_text().replace("#define RFSEA_TS 0.001", "#define RFSEA_TS 1"))
    capsys.readouterr()
    assert main(["generate", "--check", "--out", str(out), good]) == 1
    diff = capsys.readouterr().out
    assert "-#define RFSEA_TS 1" in diff and "+#define RFSEA_TS 0.001" in diff


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_double_literals_round_trip(x):
    assert float(literal(x)) == x + 0.0
    assert any(c in literal(x) for c in ".en")  # a floating literal in C


@given(st.floats(min_value=-3e38, max_value=3e38, allow_nan=False))
def test_single_literals_round_trip(x):
    text = literal_single(x)
    assert np.float32(float(text)) == np.float32(x)
    assert "." in text


@pytest.mark.parametrize("name", SHIPPED)
def test_python_module_matches_casadi_reference(shipped_actuator, name):
    act = shipped_actuator(name)
    fn = build_functions(act.derivation, act.observers)
    mod = generated_module(name)
    rng = np.random.default_rng(7)
    kf, efo = mod.KalmanFilter(), mod.ExternalForceObserver()
    x = np.zeros(len(mod.STATES))
    xi = np.zeros(len(mod.MEASURED) * mod.EFO_AF.shape[0])
    for _ in range(300):
        u = rng.normal(size=len(mod.INPUTS)) * 0.05
        y = rng.normal(size=len(mod.MEASURED)) * np.array([0.1, 1e-4][: len(mod.MEASURED)])
        got = kf.step(*u, *y)
        x_next, ref = fn.kf_step(x, u, y)
        assert got == pytest.approx(float(ref), rel=1e-12, abs=1e-9)
        np.testing.assert_allclose(kf.x, np.array(x_next).ravel(), rtol=1e-12, atol=1e-12)
        x = np.array(x_next).ravel()
        got = efo.step(*y)
        xi_next, ref = fn.efo_step(xi, y)
        assert got == pytest.approx(float(ref), rel=1e-12, abs=1e-9)
        xi = np.array(xi_next).ravel()


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_batch_estimate_equals_the_classes(case2, name):
    """Each topology's observers on its own plant's Case 2 run, 30 times over."""
    mod = generated_module(name)
    columns = case2(name)   # [inputs..., measured...]
    n_in = len(mod.INPUTS)
    # a long log: the Case 2 run, repeated with a growing offset on the first
    # measured coordinate (the motor angle)
    reps = 30
    offset = np.zeros(columns.shape[1])
    offset[n_in] = 0.5
    rows = np.vstack([columns + k * offset for k in range(reps)])
    kf_batch, efo_batch = mod.estimate(*rows.T)
    kf, efo = mod.KalmanFilter(), mod.ExternalForceObserver()
    kf_loop = np.array([kf.step(*row) for row in rows.tolist()])
    efo_loop = np.array([efo.step(*row[n_in:]) for row in rows.tolist()])
    for batch, loop in ((kf_batch, kf_loop), (efo_batch, efo_loop)):
        assert np.max(np.abs(batch - loop)) <= 1e-9 * np.max(np.abs(loop))


def test_batch_estimate_rejects_bad_logs():
    mod = generated_module("rfsea")
    with pytest.raises(ValueError, match="equal length"):
        mod.estimate(np.zeros(10), np.zeros(10), np.zeros(9))
    with pytest.raises(ValueError, match="finite"):
        mod.estimate(np.zeros(3), np.array([0.0, np.nan, 0.0]), np.zeros(3))


def test_unwritable_output_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    good = str(DERIVE / "rfsea.toml")
    for argv in (["generate", "--out", str(blocker), good],
                 ["report", good, "--out", str(blocker)],
                 ["simulate", good, "--plot", str(tmp_path / "plot.txt")],
                 ["simulate", good, "--plot", str(blocker / "x.png")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.splitlines()[-1]  # after any progress lines
        assert err.startswith("rfsea-gen: error: ") and ("cannot write" in err or ".png" in err), err
        assert ".tmp" not in err


def test_generation_of_several_topologies_is_all_or_nothing(tmp_path, capsys):
    out = tmp_path / "gen"
    out.mkdir()
    (out / "rfsea_twomass").write_text("not a directory")
    files = [str(DERIVE / "rfsea.toml"), str(DERIVE / "rfsea_twomass.toml")]
    assert main(["generate", "--out", str(out), *files]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["rfsea_twomass"]  # rfsea/ not left behind


def test_report_is_all_or_nothing(tmp_path, capsys):
    out = tmp_path / "rep"
    (out / "report.md").mkdir(parents=True)
    assert main(["report", str(DERIVE / "rfsea.toml"), "--out", str(out)]) == 2
    capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]


PASSIVE = """
[topology]
name = "passive"
description = "a mass on a spring, pushed by an unknown force: nothing to actuate"
[parameters]
m = { value = 2.0, unit = "kg" }
c = { value = 800.0, unit = "N/m" }
b = { value = 4.0, unit = "N*s/m" }
[coordinates]
z = { unit = "m" }
[energy]
kinetic = "1/2*m*diff(z)^2"
potential = "1/2*c*z^2"
dissipation = "1/2*b*diff(z)^2"
[inputs]
F_e = { unit = "N", acts_on = "z", estimated = true }
[model]
independent = ["z"]
measured = ["z"]
[observer.sensors.z]
step = 1e-6
[observer.noise.random_walk]
F_e = 1.0e3
"""


def test_topology_without_a_controller_gets_its_observers(tmp_path, capsys):
    path = tmp_path / "passive.toml"
    path.write_text(PASSIVE)
    assert main(["generate", "--out", str(tmp_path / "gen"), str(path)]) == 0
    assert "no controller" in capsys.readouterr().err
    names = sorted(p.name for p in (tmp_path / "gen" / "passive").iterdir())
    assert names == ["CMakeLists.txt", "library.json", "passive_context.json",
                     "passive_observer.h", "passive_observer.py", "passive_observer_q.h"]


# --------------------------------------------------------------------------- targets not to replace

RFSEA = str(DERIVE / "rfsea.toml")

#: Every command that writes a file: (the file's name, argv writing it in ``directory``).
#: Data files are absent: a refused target must be refused before any input is read.
FILE_WRITERS = {
    "identify --write": ("out.toml", lambda d: ["identify", RFSEA, "--frf", str(d / "absent.csv"),
                                                "--write", str(d / "out.toml")]),
    "identify --plot": ("out.png", lambda d: ["identify", RFSEA, "--frf", str(d / "absent.csv"),
                                              "--plot", str(d / "out.png")]),
    "simulate --plot": ("out.png", lambda d: ["simulate", RFSEA, "--plot", str(d / "out.png")]),
    "frf --plot": ("out.svg", lambda d: ["frf", RFSEA, "--plot", str(d / "out.svg")]),
    "replay --out": ("est.csv", lambda d: ["replay", RFSEA, str(d / "absent.csv"),
                                           "--out", str(d / "est.csv")]),
    "replay --plot": ("out.png", lambda d: ["replay", RFSEA, str(d / "absent.csv"),
                                            "--plot", str(d / "out.png")]),
    "report": ("report.md", lambda d: ["report", RFSEA, "--out", str(d)]),
    "init": ("my_sea.toml", lambda d: ["init", "my_sea", "--out", str(d)]),
}


def _make_target(kind, path):
    """Put something that is not a regular file at ``path``; returns what it points to."""
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "directory":
        path.mkdir()
    elif kind == "character device":  # a private /dev/null: harmless if it were replaced
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        except (PermissionError, AttributeError):
            pytest.skip("making a device needs root")
    elif kind == "link to /dev/null":
        os.symlink("/dev/null", path)
    elif kind == "link to a regular file":
        real = path.parent / "real.txt"
        real.write_text("the user's file\n")
        os.symlink(real, path)
    else:
        raise ValueError(kind)


def _kind(path):
    mode = os.lstat(path).st_mode
    link = os.readlink(path) if stat.S_ISLNK(mode) else None
    return stat.S_IFMT(mode), link


TARGET_KINDS = ["fifo", "directory", "character device", "link to /dev/null",
                "link to a regular file"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
@pytest.mark.parametrize("kind", TARGET_KINDS)
@pytest.mark.parametrize("writer", FILE_WRITERS)
def test_writers_replace_only_regular_files(tmp_path, capsys, writer, kind):
    """A symbolic link is refused too, even to a regular file: the file it points to
    lies outside the directory asked for, and replacing the link would cut it."""
    name, argv = FILE_WRITERS[writer]
    target = tmp_path / name
    _make_target(kind, target)
    before, entries = _kind(target), sorted(os.listdir(tmp_path))
    assert main(argv(tmp_path)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rfsea-gen: error: "), err
    assert str(target) in err and ("cannot write" in err or "already exists" in err), err
    assert _kind(target) == before and sorted(os.listdir(tmp_path)) == entries
    if kind == "link to a regular file":
        assert (tmp_path / "real.txt").read_text() == "the user's file\n"


@pytest.mark.parametrize("kind", ["fifo", "regular file", "character device",
                                  "link to a directory", "link to /dev/null"])
def test_generate_replaces_only_directories(tmp_path, capsys, kind):
    out = tmp_path / "gen"
    out.mkdir()
    target = out / "rfsea"
    if kind == "regular file":
        target.write_text("x")
    elif kind == "link to a directory":
        (tmp_path / "elsewhere").mkdir()
        os.symlink(tmp_path / "elsewhere", target)
    else:
        _make_target(kind, target)
    before = _kind(target)
    assert main(["generate", "--out", str(out), RFSEA]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{target}: cannot write: not a directory" in err, err
    assert _kind(target) == before and os.listdir(out) == ["rfsea"]
    if kind == "link to a directory":
        assert os.listdir(tmp_path / "elsewhere") == []


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_generate_refuses_an_output_that_is_not_a_directory(tmp_path, capsys):
    os.mkfifo(tmp_path / "fifo")
    assert main(["generate", "--out", str(tmp_path / "fifo"), RFSEA]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.lstat(tmp_path / "fifo").st_mode)


def test_the_real_dev_null_is_refused_before_anything_is_written():
    """Only the check, which writes nothing: were it broken, no test may replace /dev/null."""
    if not os.path.exists("/dev/null"):
        pytest.skip("no /dev/null")
    with pytest.raises(OutputError, match="/dev/null: cannot write: not a regular file"):
        check_output_directory("/dev", ["null"])


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_refusal_removes_the_temporaries_an_interrupted_run_left(tmp_path, capsys):
    os.mkfifo(tmp_path / "out.toml")
    stale_temp = tmp_path / ".out.toml.ab12cd34.tmp"  # as mkstemp names them
    stale_temp.write_text("half")
    kept = [tmp_path / ".out.toml.notours.tmp", tmp_path / ".other.toml.ab12cd34.tmp",
            tmp_path / "out.toml.ab12cd34.tmp"]
    for path in kept:
        path.write_text("not a temporary of ours")
    argv = FILE_WRITERS["identify --write"][1](tmp_path)
    assert main(argv) == 2
    assert "not a regular file" in capsys.readouterr().err
    assert not stale_temp.exists() and all(p.exists() for p in kept)


# --------------------------------------------------------------------------- output trees

def _tree(root, name):
    """``{relative: bytes}`` of the files under ``root/name``; None when it is missing."""
    top = root / name
    if not top.is_dir():
        return None
    return {str(p.relative_to(top)): p.read_bytes() for p in top.rglob("*") if p.is_file()}


def _dot_entries(root):
    return sorted(p.name for p in root.iterdir() if p.name.startswith("."))


def test_write_replaces_a_tree_whole(tmp_path):
    root = tmp_path / "gen"
    assert write({"t/a.h": "1\n", "t/b.py": "2\n"}, root) == [root / "t/a.h", root / "t/b.py"]
    (root / "t" / "foreign.txt").write_text("mine")
    (root / "t" / ".a.h.ab12cd34.tmp").write_text("a stray temporary")
    (root / "t" / "sub").mkdir()
    (root / "t" / "__pycache__").mkdir()  # Python's, not reported
    diffs = stale({"t/a.h": "1\n", "t/b.py": "2\n"}, root)
    assert [d.splitlines()[0] for d in diffs] == [
        "--- committed/t/.a.h.ab12cd34.tmp", "--- committed/t/foreign.txt",
        "--- committed/t/sub"]
    assert all("not written by rfsea-gen" in d for d in diffs)
    assert write({"t/a.h": "1\n", "t/b.py": "3\n"}, root) == [root / "t/b.py"]
    assert _tree(root, "t") == {"a.h": b"1\n", "b.py": b"3\n"}
    assert sorted(os.listdir(root / "t")) == ["a.h", "b.py"] and _dot_entries(root) == []
    assert stale({"t/a.h": "1\n", "t/b.py": "3\n"}, root) == []


def test_an_up_to_date_tree_is_left_alone(tmp_path):
    root = tmp_path / "gen"
    write({"t/a.h": "1\n"}, root)
    inode = (root / "t").stat().st_ino, (root / "t" / "a.h").stat().st_ino
    assert write({"t/a.h": "1\n"}, root) == []
    assert ((root / "t").stat().st_ino, (root / "t" / "a.h").stat().st_ino) == inode


def test_stale_reports_missing_changed_and_left_over(tmp_path):
    root = tmp_path / "gen"
    write({"t/a.h": "1\n", "t/b.h": "2\n"}, root)
    (root / "t" / "b.h").unlink()
    (root / "t" / "a.h").write_text("changed\n")
    (root / ".t.new-ab12cd34").mkdir()
    diffs = stale({"t/a.h": "1\n", "t/b.h": "2\n"}, root)
    assert len(diffs) == 3
    assert "-changed" in diffs[0] and "+1" in diffs[0]
    assert "+++ generated/t/b.h" in diffs[1] and "+2" in diffs[1]
    assert "committed/.t.new-ab12cd34" in diffs[2] and "interrupted run" in diffs[2]


def test_write_removes_only_its_own_temporaries(tmp_path):
    root = tmp_path / "gen"
    root.mkdir()
    ours = [root / ".t.new-ab12cd34", root / ".t.old-0123abcd"]
    theirs = [root / ".u.new-ab12cd34", root / ".t.new-short", root / "t.new-ab12cd34",
              root / ".t.new-ab12cd34x"]
    for path in ours + theirs:
        path.mkdir()
        (path / "inside").write_text("x")
    (root / ".t.new-99999999").write_text("a file, not a tree of ours")
    write({"t/a.h": "1\n"}, root)
    assert not any(p.exists() for p in ours)
    assert all((p / "inside").exists() for p in theirs) and (root / ".t.new-99999999").is_file()
    assert (root / "t" / "a.h").read_text() == "1\n"  # an old tree set aside is not a tree here


def test_a_half_swap_is_undone(tmp_path):
    """Killed between the fallback's two renames: the old tree is aside, none in place."""
    root = tmp_path / "gen"
    write({"t/a.h": "old\n"}, root)
    aside = root / ".t.old-ab12cd34"
    os.rename(root / "t", aside)
    inode = aside.stat().st_ino
    assert write({"t/a.h": "old\n"}, root) == []  # put back, and then up to date
    assert (root / "t").stat().st_ino == inode and _dot_entries(root) == []


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_swap_with_and_without_an_atomic_exchange(tmp_path, monkeypatch, exchange):
    import rfsea_gen.emit as emit

    if exchange and not emit._exchange(tmp_path, tmp_path):
        pytest.skip("no renameat2(RENAME_EXCHANGE) here")
    if not exchange:
        monkeypatch.setattr(emit, "_exchange", lambda a, b: False)
    root = tmp_path / "gen"
    write({"t/a.h": "old\n", "t/gone.h": "x\n"}, root)
    assert write({"t/a.h": "new\n", "t/b.h": "b\n"}, root) == [root / "t/a.h", root / "t/b.h"]
    assert _tree(root, "t") == {"a.h": b"new\n", "b.h": b"b\n"} and _dot_entries(root) == []
    assert oct((root / "t").stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_failure_while_staging_leaves_every_tree_as_it_was(tmp_path, monkeypatch):
    import rfsea_gen.emit as emit

    root = tmp_path / "gen"
    write({"t/a.h": "old\n", "u/a.h": "old\n"}, root)
    real, calls = emit._stage_tree, []

    def second_fails(*args):
        calls.append(args)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(root))
        return real(*args)
    monkeypatch.setattr(emit, "_stage_tree", second_fails)
    with pytest.raises(OSError):
        write({"t/a.h": "new\n", "u/a.h": "new\n"}, root)
    assert _tree(root, "t") == _tree(root, "u") == {"a.h": b"old\n"}
    assert _dot_entries(root) == []


# --------------------------------------------------------------------------- killed runs

#: Runs the command line, SIGKILLing itself at the first temporary (file or tree) it
#: makes, or just before or just after its first rename; ``exchange=no`` takes away
#: renameat2, so the two-rename fallback runs.
KILLER = '''
import os, signal, sys, tempfile
import rfsea_gen.emit as emit
from rfsea_gen.cli import main

point, exchange, argv = sys.argv[1], sys.argv[2], sys.argv[3:]

def die():
    os.kill(os.getpid(), signal.SIGKILL)

def killing(function, after):
    def wrapped(*args, **kwargs):
        if not after:
            die()
        function(*args, **kwargs)
        die()
    return wrapped

if exchange == "no":
    emit._exchange = lambda a, b: False
if point == "temporary":
    tempfile.mkdtemp = killing(tempfile.mkdtemp, after=True)
    tempfile.mkstemp = killing(tempfile.mkstemp, after=True)
else:
    after = point == "after rename"
    os.rename = killing(os.rename, after)
    os.replace = killing(os.replace, after)
    if exchange == "yes":
        emit._exchange = killing(emit._exchange, after)
sys.exit(main(argv))
'''

KILL_TOPOLOGIES = [str(DERIVE / "rfsea.toml"), str(DERIVE / "fsea.toml")]
OLD = ["--param", "M_l=30"]


def _killed(tmp_path, point, exchange, argv):
    script = tmp_path / "killer.py"
    script.write_text(KILLER)
    proc = subprocess.run([sys.executable, str(script), point, exchange, *argv],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == -9, proc.stderr  # killed where asked, not finished
    return proc


def _generated_by_a_subprocess(out, argv):
    """The trees a normal run makes (a subprocess: the templates as they are on disk,
    as the killed run read them, not as this process compiled them)."""
    subprocess.run([sys.executable, "-m", "rfsea_gen", "generate", "--out", str(out), *argv],
                   check=True, capture_output=True, cwd=ROOT)
    return {n: _tree(out, n) for n in ("rfsea", "fsea")}


@pytest.mark.slow
@pytest.mark.parametrize("point, exchange, expect", [
    ("temporary", "yes", {"rfsea": "old", "fsea": "old"}),
    ("before rename", "yes", {"rfsea": "old", "fsea": "old"}),
    ("after rename", "yes", {"rfsea": "new", "fsea": "old"}),
    ("before rename", "no", {"rfsea": "old", "fsea": "old"}),
    ("after rename", "no", {"rfsea": "aside", "fsea": "old"}),
])
def test_killed_generation_leaves_each_tree_old_or_new(tmp_path, capsys, point, exchange,
                                                       expect):
    if exchange == "yes":
        import rfsea_gen.emit as emit

        if not emit._exchange(tmp_path, tmp_path):
            pytest.skip("no renameat2(RENAME_EXCHANGE) here")
    out = tmp_path / "gen"
    assert main(["generate", "--out", str(out), *OLD, *KILL_TOPOLOGIES]) == 0
    old_and_new = {"old": {n: _tree(out, n) for n in ("rfsea", "fsea")}}
    _killed(tmp_path, point, exchange, ["generate", "--out", str(out), *KILL_TOPOLOGIES])
    old_and_new["new"] = _generated_by_a_subprocess(tmp_path / "new", KILL_TOPOLOGIES)
    assert old_and_new["old"]["rfsea"] != old_and_new["new"]["rfsea"]
    left = _dot_entries(out)
    assert left, "killed before it wrote anything: the test proves nothing"
    for name, state in expect.items():
        if state == "aside":  # between the fallback's renames: the old tree set aside
            assert _tree(out, name) is None
            aside = [e for e in left if e.startswith(f".{name}.old-")]
            assert len(aside) == 1 and _tree(out, aside[0]) == old_and_new["old"][name]
        else:
            assert _tree(out, name) == old_and_new[state][name], (name, state)
    capsys.readouterr()
    # --check tells the truth: never "up to date" with a temporary or a tree aside
    for params in (OLD, []):
        assert main(["generate", "--check", "--out", str(out), *params, *KILL_TOPOLOGIES]) == 1
        diff = capsys.readouterr().out
        assert all(f"committed/{entry}\n" in diff for entry in left), diff[-2000:]
    # the next run finishes the job and cleans every temporary
    assert main(["generate", "--out", str(out), *KILL_TOPOLOGIES]) == 0
    assert _dot_entries(out) == [] and sorted(os.listdir(out)) == ["fsea", "rfsea"]
    assert main(["generate", "--check", "--out", str(out), *KILL_TOPOLOGIES]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("point", ["temporary", "before rename"])
def test_killed_single_file_write_is_cleaned_by_the_next_run(tmp_path, capsys, point):
    _killed(tmp_path, point, "yes", ["init", "my_sea", "--out", str(tmp_path)])
    assert not (tmp_path / "my_sea.toml").exists()
    temps = [p for p in _dot_entries(tmp_path) if p.startswith(".my_sea.toml.")]
    assert len(temps) == 1 and temps[0].endswith(".tmp")
    assert main(["init", "my_sea", "--out", str(tmp_path)]) == 0
    assert _dot_entries(tmp_path) == [] and (tmp_path / "my_sea.toml").is_file()
