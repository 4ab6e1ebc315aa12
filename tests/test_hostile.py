"""Hostile and broken topology files: only success or a clear error, never code.

Random and mutated files go through the whole pipeline (parse, derive, design,
render); the only acceptable outcomes are success or a located one-line
error. A hang is caught by an alarm, not by timing assertions.
"""

import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import rfsea_gen
from rfsea_gen.cli import main
from rfsea_gen.errors import TopologyError, UsageError
from rfsea_gen.topology import loads

from harness import DERIVE, ROOT, SHIPPED, time_limit

SOURCES = {name: (DERIVE / f"{name}.toml").read_text() for name in SHIPPED}
RFSEA = SOURCES["rfsea"]


#: A hang guard, not a timing assertion: an input that keeps the pipeline busy far
#: beyond any real file fails with TimeoutError.
alarm = time_limit


def _pipeline(text, tmp_path):
    """Everything `generate` does, in memory; returns None or the error."""
    path = tmp_path / "fuzz.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        with alarm(60):
            rfsea_gen.load(path).render()
    except (TopologyError, UsageError) as err:
        assert "\n" not in str(err), str(err)
        return err
    return None


# --------------------------------------------------------------------------- fuzzing

@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.text(max_size=400))
def test_random_text_is_refused_cleanly(text):
    try:
        with alarm(20):
            loads(text, "fuzz.toml")
    except TopologyError as err:
        assert str(err).startswith("fuzz.toml: ")


toml_values = st.recursive(
    st.none().map(lambda _: "x") | st.booleans() | st.integers(-10**6, 10**6)
    | st.floats(allow_nan=True) | st.text(max_size=30),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.text(max_size=8), children, max_size=4), max_leaves=20)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.dictionaries(st.sampled_from(["topology", "parameters", "coordinates", "energy",
                                         "constraints", "inputs", "model", "observer",
                                         "references", "definitions", "extra"]),
                       toml_values, max_size=8))
def test_random_structures_are_refused_cleanly(tree):
    import tomllib  # noqa: F401  (the structure is passed as already-parsed TOML)
    from rfsea_gen import topology
    try:
        with alarm(20):
            topology._build("fuzz.toml", tree, "0" * 64)
    except TopologyError:
        pass


def _mutations():
    """Text edits of a valid file: characters, tokens, numbers, lines."""
    chars = st.sampled_from(list("=\"'[]{}(),.*/^+-_#\n 0123456789eE") + ["nan", "inf", "__"])
    number = st.sampled_from(["0", "-1", "1e308", "nan", "-0.0", "1e-320", "\"1\"", "[]"])
    return st.one_of(
        st.tuples(st.just("delete"), st.integers(0, 10**6), st.integers(1, 8)),
        st.tuples(st.just("insert"), st.integers(0, 10**6), chars),
        st.tuples(st.just("number"), st.integers(0, 200), number),
        st.tuples(st.just("swap"), st.integers(0, 200), st.integers(0, 200)),
        st.tuples(st.just("drop_line"), st.integers(0, 200), st.just(None)),
    )


def _mutate(text, edits):
    import re
    for kind, a, b in edits:
        if kind == "delete":
            i = a % max(len(text), 1)
            text = text[:i] + text[i + b:]
        elif kind == "insert":
            i = a % (len(text) + 1)
            text = text[:i] + b + text[i:]
        elif kind == "number":
            numbers = list(re.finditer(r"(?<![\w.])\d+(\.\d+)?(e[-+]?\d+)?", text))
            if numbers:
                m = numbers[a % len(numbers)]
                text = text[:m.start()] + b + text[m.end():]
        else:
            lines = text.split("\n")
            i, j = a % len(lines), (b if b is not None else 0) % len(lines)
            if kind == "swap":
                lines[i], lines[j] = lines[j], lines[i]
            else:
                del lines[i]
            text = "\n".join(lines)
    return text


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.sampled_from(SHIPPED), st.lists(_mutations(), min_size=1, max_size=3))
def test_mutated_files_give_success_or_a_clear_error(tmp_path, name, edits):
    _pipeline(_mutate(SOURCES[name], edits), tmp_path)


# --------------------------------------------------------------------------- injection

EXPRESSION_PAYLOADS = [
    "__import__('os').system('touch PWNED')",
    "(1).__class__.__bases__",
    "lambda: 0",
    "getattr(K_s, 'x')",
    "eval('1')",
    "exec('1')",
    "K_s if x_s else 0",
    "[K_s for K_s in x_s]",
    "{K_s: 1}",
    "K_s; import os",
    "K_s # comment",
    "x_s\n__import__('os')",
    "\"K_s\"",
    "K_s @ x_s",
    "K_s.real",
    "__builtins__",
]


@pytest.mark.parametrize("payload", EXPRESSION_PAYLOADS)
def test_expressions_cannot_execute_code(payload, tmp_path):
    text = RFSEA.replace('potential   = "1/2*K_s*x_s^2"',
                         f"potential   = {_toml_string(payload)}")
    assert text != RFSEA
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError) and err.key == "energy.potential", err
    assert not (ROOT / "PWNED").exists() and not (tmp_path / "PWNED").exists()


def _toml_string(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


NAME_PAYLOADS = [
    'x; system("rm -rf /")', 'a"b', "a'b", "a\nb", "a/*b", "a*/b", "a//b", "a#b",
    "int", "for", "class", "static", "None", "True", "lambda", "def", "return", "self",
    "kf", "efo", "x", "TS", "np", "init", "step", "e0_", "x0_", "theta_m_dot", "__init__",
    "_private", "1abc", "", "a" * 100, "é", "a-b", "a b",
]


@pytest.mark.parametrize("payload", NAME_PAYLOADS)
@pytest.mark.parametrize("where", ["coordinate", "parameter", "topology"])
def test_names_must_be_safe_identifiers(payload, where, tmp_path):
    if where == "coordinate":
        text = RFSEA.replace("x_l     = {", f"{_toml_string(payload)} = {{", 1)
    elif where == "parameter":
        text = RFSEA.replace("B_s = {", f"{_toml_string(payload)} = {{", 1)
    else:
        text = RFSEA.replace('name = "rfsea"', f"name = {_toml_string(payload)}", 1)
    assert text != RFSEA
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError), f"{payload!r} accepted as a {where} name"


def test_names_differing_only_in_case_collide(tmp_path):
    text = RFSEA.replace("B_s = {", 'b_s = { value = 1.0, unit = "1" }\nB_s = {', 1)
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError) and "only in case" in err.message


@pytest.mark.parametrize("payload", ["*/ int evil; /*", 'end """ import os', "a\\nb",
                                     "{{ ctx }}", "tab\there", "x" * 500])
def test_descriptions_cannot_break_out_of_comments(payload, tmp_path):
    text = RFSEA.replace(
        'description = "Reaction-force-sensing SEA, unlumped model: the motor housing floats '
        'on the spring"', f"description = {_toml_string(payload)}", 1)
    assert text != RFSEA
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError) and err.key == "topology.description", err


@pytest.mark.slow
def test_cli_refuses_injection_without_traceback(tmp_path):
    path = tmp_path / "evil.toml"
    path.write_text(RFSEA.replace("x_l     = {", '"x; system(\\"id\\")" = {', 1))
    proc = subprocess.run([sys.executable, "-m", "rfsea_gen.cli", "generate", "--out",
                           str(tmp_path / "out"), str(path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- resource limits

RESOURCE_BOMBS = [
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^1000000"'),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^2 + (x_s + x_l + theta_m + M_l + M_s + B_l + B_s + J_m)^12"'),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^2 + ((((x_s+x_l)^9)^9)^9)"'),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*' + "(" * 5000 + "x_s" + ")" * 5000 + '^2"'),
    ('"1/2*K_s*x_s^2"', '"' + "+".join(["K_s*x_s^2"] * 3000) + '"'),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^2*2^2^2^2^2^2"'),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^2*' + "9" * 5000 + '"'),
]


@pytest.mark.parametrize("old, new", RESOURCE_BOMBS, ids=range(len(RESOURCE_BOMBS)))
def test_resource_bombs_are_refused(old, new, tmp_path):
    text = RFSEA.replace(old, new, 1)
    assert text != RFSEA
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError) and err.key in ("energy.potential", "file"), err


def test_thousands_of_parameters_are_refused(tmp_path):
    extra = "\n".join(f'p{i} = {{ value = 1.0, unit = "1" }}' for i in range(2000))
    text = RFSEA.replace("[parameters]", "[parameters]\n" + extra, 1)
    err = _pipeline(text, tmp_path)
    assert isinstance(err, TopologyError) and err.key in ("parameters", "file"), err


# --------------------------------------------------------------------------- output integrity

@pytest.mark.slow
def test_concurrent_generation_is_safe(tmp_path):
    out = tmp_path / "gen"
    files = [str(DERIVE / f"{n}.toml") for n in SHIPPED]
    procs = [subprocess.Popen([sys.executable, "-m", "rfsea_gen.cli", "generate", "--out",
                               str(out), *files], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE) for _ in range(4)]
    assert all(p.wait() == 0 for p in procs)
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    assert main(["generate", "--check", "--out", str(out), *files]) == 0
    leftovers = [p for p in out.rglob("*") if p.name.startswith(".")]
    assert leftovers == []


# --------------------------------------------------------------------------- reserved names

from topologies import HOSTILE_NAMES, NEAR_MISS_NAMES, hostile_name, rename_names  # noqa: E402

#: Where a hostile name goes in rfsea.toml, in turn: a dependent coordinate, a
#: parameter, the known and the estimated input, a measured coordinate. The
#: name patterns build on the measured coordinate theta_m.
_NAME_SLOTS = ["x_l", "B_s", "tau_m", "F_ext", "x_s"]


def _refused_name(pattern, index):
    """The error that refuses a hostile name in one slot of rfsea.toml."""
    name = hostile_name(pattern, "rfsea", "theta_m")
    text = rename_names(RFSEA, {_NAME_SLOTS[index % len(_NAME_SLOTS)]: name})
    with pytest.raises(TopologyError) as caught:
        loads(text, "rfsea.toml")
    err = caught.value
    assert "\n" not in str(err) and err.key.endswith("." + name), str(err)
    return err


def _cases(kind):
    return [pytest.param(p, i, id=p) for i, p in enumerate(HOSTILE_NAMES[kind])]


@pytest.mark.parametrize("pattern, index", _cases("C and C++ keywords"))
def test_c_and_cpp_keywords_of_every_standard_are_refused(pattern, index):
    assert "keyword" in _refused_name(pattern, index).message


@pytest.mark.parametrize("pattern, index", _cases("C library and platform macros"))
def test_c_library_and_platform_macros_are_refused(pattern, index):
    assert "reserved" in _refused_name(pattern, index).message


@pytest.mark.parametrize("pattern, index", _cases("template identifiers"))
def test_identifiers_of_the_templates_are_refused(pattern, index):
    assert "reserved" in _refused_name(pattern, index).message


@pytest.mark.parametrize("pattern, index", _cases("names built on the topology's name"))
def test_names_built_on_the_topology_name_are_refused(pattern, index):
    assert "collides with" in _refused_name(pattern, index).message


@pytest.mark.parametrize("pattern, index", _cases("case collisions after derivation"))
def test_names_colliding_after_derivation_are_refused(pattern, index):
    message = _refused_name(pattern, index).message
    assert "_dot" in message or "case" in message, message


@pytest.mark.parametrize("pattern, index", _cases("reserved underscores"))
def test_names_with_reserved_underscores_are_refused(pattern, index):
    _refused_name(pattern, index)


@pytest.mark.parametrize("pattern, index", [pytest.param(p, i, id=p)
                                            for i, p in enumerate(NEAR_MISS_NAMES)])
def test_names_near_the_reserved_ones_are_accepted(pattern, index):
    name = hostile_name(pattern, "rfsea", "theta_m")
    top = loads(rename_names(RFSEA, {_NAME_SLOTS[index % len(_NAME_SLOTS)]: name}))
    assert name in {x.name for x in (*top.parameters, *top.coordinates, *top.inputs)}


@pytest.mark.parametrize("old, new, key", [
    ("on the spring", "on the spring??/", "topology.description"),
    ('"motor viscous friction"', '"friction ??= high"', "parameters.B_m.description"),
    ('"load position"', '"load position \u00e9?/"', "coordinates.x_l.description"),
    ('"motor torque"', '"motor torque \u00b5\u00b5"', "inputs.tau_m.description"),
    ("dimensionally inconsistent", "dimensionally inconsistent??)", "references.eq11.erratum"),
])
def test_trigraphs_cannot_reach_generated_comments(old, new, key):
    text = RFSEA.replace(old, new, 1)
    assert text != RFSEA
    with pytest.raises(TopologyError) as caught:
        loads(text, "rfsea.toml")
    assert caught.value.key == key and "??" in caught.value.message


# --------------------------------------------------------------------------- outputs not to replace

def test_no_output_replaces_a_fifo_or_a_link(tmp_path, capsys):
    import os
    import stat

    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this platform")
    os.mkfifo(tmp_path / "fifo.toml")
    os.symlink("/dev/null", tmp_path / "null.png")  # replacing the link leaves /dev/null be
    (tmp_path / "gen").mkdir()
    os.mkfifo(tmp_path / "gen" / "rfsea")
    rfsea = str(DERIVE / "rfsea.toml")
    for argv, target in (
            (["identify", rfsea, "--frf", str(tmp_path / "absent.csv"), "--write",
              str(tmp_path / "fifo.toml")], "fifo.toml"),
            (["frf", rfsea, "--plot", str(tmp_path / "null.png")], "null.png"),
            (["generate", "--out", str(tmp_path / "gen"), rfsea], "gen/rfsea")):
        before = os.lstat(tmp_path / target).st_mode
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "cannot write" in err and "Traceback" not in err, err
        assert stat.S_IFMT(os.lstat(tmp_path / target).st_mode) == stat.S_IFMT(before)
    assert sorted(os.listdir(tmp_path)) == ["fifo.toml", "gen", "null.png"]


# --------------------------------------------------------------------------- interrupted generation

def test_an_interrupted_generation_is_reported_and_cleaned(tmp_path, capsys):
    """What a run killed mid-way leaves (a staged tree, the old tree set aside, a
    stray temporary in a tree) is never "up to date", and the next run removes it."""
    import os

    out = tmp_path / "gen"
    rfsea = str(DERIVE / "rfsea.toml")
    assert main(["generate", "--out", str(out), rfsea]) == 0
    assert main(["generate", "--check", "--out", str(out), rfsea]) == 0
    (out / ".rfsea.new-ab12cd34").mkdir()
    (out / "rfsea" / ".rfsea_observer.h.ab12cd34.tmp").write_text("half a header")
    os.rename(out / "rfsea", out / ".rfsea.old-0123abcd")  # killed between two renames
    capsys.readouterr()
    assert main(["generate", "--check", "--out", str(out), rfsea]) == 1
    diff = capsys.readouterr().out
    assert "committed/.rfsea.new-ab12cd34\n" in diff and "committed/.rfsea.old-0123abcd\n" in diff
    assert main(["generate", "--out", str(out), rfsea]) == 0
    assert os.listdir(out) == ["rfsea"] and not [n for n in os.listdir(out / "rfsea")
                                                 if n.startswith(".")]
    assert main(["generate", "--check", "--out", str(out), rfsea]) == 0


# --------------------------------------------------------------------------- the report

def test_report_text_from_the_file_is_text(tmp_path):
    """A multi-line or TeX-quoting erratum is refused like any free text; the rest of
    the markup a file may hold prints in report.md as itself: no link, no HTML, no
    heading, no math."""
    from rfsea_gen.report import _topology_section, to_markdown, Report

    from topologies import HOSTILE, HOSTILE_ONE_LINE

    with pytest.raises(TopologyError, match="references.hostile.erratum"):
        loads(HOSTILE, "hostile.toml")
    text = HOSTILE_ONE_LINE.replace("# not a heading", "$x$ www.evil.example a@evil.example "
                                                       "http://127.0.0.1:9/")
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    act = rfsea_gen.load(path)
    md = to_markdown(Report("r", [_topology_section(act.derivation)], {}))
    prose = md.split("$$")[0]  # the description and the assumption, before any formula
    assert "\\$x\\$ www\\.evil.example a@\u2060evil.example http\\://127.0.0.1\\:9/" in prose
    assert r"\<script\>" in prose and "<" not in prose.replace(r"\<", "")


# --------------------------------------------------------------------------- issue 11: hangs, runaway cost, one clean line
#
# Each input below once hung, ran for minutes, printed a traceback or warnings,
# or printed invalid JSON. Through the command line each must now give valid
# output, or exit 2 with one line naming the file; the alarm is a hang guard.

FSEA = SOURCES["fsea"]


def _cli_lines(argv, capsys, seconds=120):
    """``(exit status, stdout, stderr lines)`` of the command line in this process."""
    with alarm(seconds):
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err.splitlines()


def _assert_one_clean_line(code, lines, path, key=""):
    assert code == 2, lines
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"rfsea-gen: error: {path}: "), lines
    assert key in lines[0]
    assert "Traceback" not in lines[0] and "Warning" not in lines[0]


def _written(tmp_path, text, name="hostile.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("constant", ["exp(exp(exp(100)))", "exp(1000)", "exp(-800)",
                                      "1e99*1e99*1e99*1e99", "exp(700)^12"])
def test_astronomical_constants_are_refused(constant, tmp_path, capsys):
    path = _written(tmp_path, FSEA.replace('potential   = "1/2*K_s*x_s^2"',
                                           f'potential   = "1/2*K_s*x_s^2*{constant}"'))
    code, _, lines = _cli_lines(["ss", path], capsys, seconds=30)
    _assert_one_clean_line(code, lines, path, "energy.potential: ")
    assert "out of range" in lines[0]


@pytest.mark.slow
@pytest.mark.parametrize("seed", ["0", "1", "2", "3"])
def test_a_constant_tower_is_refused_whatever_the_hash_seed(seed, tmp_path):
    import os
    path = _written(tmp_path, FSEA.replace('potential   = "1/2*K_s*x_s^2"',
                                           'potential   = "1/2*K_s*x_s^2*exp(exp(exp(100)))"'))
    proc = subprocess.run([sys.executable, "-m", "rfsea_gen", "ss", str(path)], timeout=120,
                          capture_output=True, text=True, env={**os.environ,
                                                               "PYTHONHASHSEED": seed})
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "energy.potential: exp(exp(100)) is out of range" in proc.stderr


@pytest.mark.slow   # each generates in about ten seconds
@pytest.mark.parametrize("coordinates, terms, budget", [(4, 2, True), (3, 5, True),
                                                        (8, 2, False)])
def test_dense_models_generate_numerically_with_a_note(coordinates, terms, budget, tmp_path,
                                                       capsys):
    """Over the symbolic budget: a note; over the size limit (8 coordinates): silently
    numeric, as always."""
    from topologies import dense

    path = _written(tmp_path, dense(coordinates, terms))
    code, out, lines = _cli_lines(["generate", "--out", tmp_path / "out", path], capsys,
                                  seconds=120)
    assert code == 0, lines
    assert all(line.startswith(f"rfsea-gen: note: {path}: ") for line in lines), lines
    assert any("computed numerically" in line for line in lines) == budget, lines
    assert (tmp_path / "out" / f"dense{coordinates}x{terms}").is_dir()


def _special_file(kind, tmp_path):
    import os
    if kind == "fifo":
        path = tmp_path / "fifo.csv"
        os.mkfifo(path)
        return path, "not a regular file"
    if kind == "sparse":   # 1 GiB that takes no disk space: must be refused unread
        path = tmp_path / "sparse.csv"
        with open(path, "wb") as f:
            f.truncate(1 << 30)
        return path, "larger than"
    if kind == "directory":
        return tmp_path, "not a regular file"
    return kind, "not a regular file"


SPECIAL_FILES = ["fifo", "sparse", "directory", "/dev/zero", "/dev/urandom"]


# --profile takes a file only by a name ending in .csv: the others name no file
@pytest.mark.parametrize("command, kind", [
    (command, kind) for command in ("ss", "identify --frf", "simulate --profile", "replay")
    for kind in SPECIAL_FILES if command != "simulate --profile" or kind in ("fifo", "sparse")])
def test_special_files_are_refused_unread(command, kind, tmp_path, capsys):
    import os
    if kind.startswith("/dev/") and not os.path.exists(kind):
        pytest.skip(f"no {kind}")
    path, problem = _special_file(kind, tmp_path)
    topology = DERIVE / "fsea.toml"
    argv = {"ss": ["ss", path], "identify --frf": ["identify", topology, "--frf", path],
            "simulate --profile": ["simulate", topology, "--profile", path],
            "replay": ["replay", topology, path]}[command]
    code, _, lines = _cli_lines(argv, capsys, seconds=30)
    _assert_one_clean_line(code, lines, path, f"file: {problem}")


@pytest.mark.parametrize("nesting", ["x = " + "[" * 500 + "]" * 500,
                                     "x = " + "{a = " * 500 + "1" + "}" * 500,
                                     "[" + ".".join(["a"] * 500) + "]"])
def test_deeply_nested_toml_is_refused(nesting, tmp_path, capsys):
    path = _written(tmp_path, nesting + "\n" + FSEA)
    code, _, lines = _cli_lines(["ss", path], capsys)
    _assert_one_clean_line(code, lines, path, "toml: arrays or tables nested more than")


def test_a_generated_file_that_is_not_utf8_is_stale(tmp_path, capsys):
    topology = DERIVE / "fsea.toml"
    out = tmp_path / "out"
    assert _cli_lines(["generate", "--out", out, topology], capsys)[0] == 0
    header = out / "fsea" / "fsea_observer.h"
    header.write_bytes(header.read_bytes() + b"\xff\xfe")
    code, diff, lines = _cli_lines(["generate", "--check", "--out", out, topology], capsys)
    assert code == 1 and len(lines) == 1 and "stale" in lines[0], lines
    assert "fsea/fsea_observer.h" in diff


def test_a_huge_generated_file_is_stale_unread(tmp_path, capsys):
    topology = DERIVE / "fsea.toml"
    out = tmp_path / "out"
    assert _cli_lines(["generate", "--out", out, topology], capsys)[0] == 0
    with open(out / "fsea" / "fsea_observer.py", "r+b") as f:
        f.truncate(1 << 30)   # sparse: reading it whole would take a gigabyte
    code, diff, lines = _cli_lines(["generate", "--check", "--out", out, topology], capsys)
    assert code == 1 and len(lines) == 1 and "stale" in lines[0], lines
    assert len(diff) < 1 << 20


def test_a_zero_spring_gives_observers_and_a_note(tmp_path, capsys):
    path = _written(tmp_path, FSEA.replace(
        'K_s = { value = 141350.0, unit = "N/m",      description = "spring stiffness", '
        'fixed = true }', 'K_s = { value = 0.0, unit = "N/m", positive = false }'))
    assert "positive = false" in path.read_text()
    code, _, lines = _cli_lines(["generate", "--out", tmp_path / "out", path], capsys)
    assert code == 0, lines
    assert len(lines) == 1 and lines[0].startswith(f"rfsea-gen: note: {path}: "), lines
    assert "[" not in lines[0].split(": note: ")[0]   # the file, not a Python list


@pytest.mark.parametrize("old, new, key", [
    ("F_ext = 1.0e3", "F_ext = 1.0e300", "observer.noise.random_walk.F_ext"),
    ("tau_m = 1.0e-8", "tau_m = 1.0e300", "observer.noise.input.tau_m"),
])
def test_huge_noise_intensities_are_refused(old, new, key, tmp_path, capsys):
    path = _written(tmp_path, FSEA.replace(old, new, 1))
    code, _, lines = _cli_lines(["generate", "--out", tmp_path / "out", path], capsys)
    _assert_one_clean_line(code, lines, path, f"{key}: the noise covariance it makes is "
                                              "too large")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow   # a closed-loop simulation
def test_simulate_json_stays_strict_when_the_errors_overflow(tmp_path, capsys):
    import json
    profile = tmp_path / "huge.csv"
    profile.write_text("t,F_ext\n0,0\n0.1,1e300\n0.2,1e300\n")
    code, out, lines = _cli_lines(["simulate", DERIVE / "fsea.toml", "--profile", profile,
                                   "--json"], capsys, seconds=300)
    assert code == 0 and lines == [], lines

    def refuse(constant):
        raise AssertionError(f"{constant} is not JSON")
    document = json.loads(out, parse_constant=refuse)
    assert document["non_finite"] and all(isinstance(p, str) for p in document["non_finite"])


def test_a_slow_kalman_mode_is_named(tmp_path, capsys):
    # a second, lightly damped mass that no input (and so no noise) reaches: the
    # filter leaves its mode where it is, thousands of samples slow (as for the
    # inner modes of a long chain pushed at its ends)
    path = _written(tmp_path, """
[topology]
name = "aside"
[parameters]
m_1 = { value = 1.0, unit = "kg" }
k_1 = { value = 1.0e4, unit = "N/m" }
c_1 = { value = 20.0, unit = "N*s/m" }
c_2 = { value = 0.5, unit = "N*s/m" }
[coordinates]
x_1 = { unit = "m" }
x_2 = { unit = "m" }
[energy]
kinetic = "1/2*m_1*diff(x_1)^2 + 1/2*m_1*diff(x_2)^2"
potential = "1/2*k_1*x_1^2 + 1/2*k_1*x_2^2"
dissipation = "1/2*c_1*diff(x_1)^2 + 1/2*c_2*diff(x_2)^2"
[inputs]
F_u = { unit = "N", acts_on = "x_1" }
F_e = { unit = "N", acts_on = "x_1", estimated = true }
[model]
independent = ["x_1", "x_2"]
measured = ["x_1", "x_2"]
[observer]
sample_time = 1e-3
[observer.sensors.x_1]
step = 1e-6
[observer.sensors.x_2]
step = 1e-6
[observer.noise.random_walk]
F_e = 1.0e3
[observer.noise.input]
F_u = 1.0e-4
""")
    code, _, lines = _cli_lines(["generate", "--out", tmp_path / "out", path], capsys)
    _assert_one_clean_line(code, lines, path, "observer.noise: the Kalman filter's slowest "
                                              "pole")
    assert " Hz, mostly " in lines[0] and "samples" in lines[0]


# --------------------------------------------------------------------------- sensor limits

LIMIT_KEY = "observer.sensors.theta_m.limit"


@pytest.mark.parametrize("value, problem", [
    ("-1.0", "must be positive"), ("0.0", "must be positive"),
    ("1e-9", "at least one quantisation step"), ("inf", "must be finite"),
    ("nan", "must be finite"), ('"big"', "must be a number"), ("1e31", "at most 1e+30")])
def test_bad_sensor_limits_are_refused(value, problem):
    text = RFSEA.replace("counts = 20000\n", f"counts = 20000\nlimit = {value}\n", 1)
    assert text != RFSEA
    with pytest.raises(TopologyError) as err:
        loads(text, "limit.toml")
    assert err.value.key == LIMIT_KEY and problem in err.value.message, str(err.value)


def test_bad_sensor_limit_is_one_line_from_the_cli(tmp_path, capsys):
    path = _written(tmp_path, RFSEA.replace("counts = 20000\n", "counts = 20000\nlimit = -3\n", 1))
    code, _, lines = _cli_lines(["generate", "--out", tmp_path / "out", path], capsys)
    _assert_one_clean_line(code, lines, path, LIMIT_KEY)
    assert not (tmp_path / "out").exists()


def test_sensor_limit_reaches_the_generated_code(tmp_path):
    path = _written(tmp_path, RFSEA.replace("counts = 20000\n", "counts = 20000\nlimit = 1000.0\n",
                                            1))
    files = rfsea_gen.load(path).render()
    header = next(text for name, text in files.items() if name.endswith("_observer.h"))
    module = next(text for name, text in files.items() if name.endswith("_observer.py"))
    assert "_LIMIT_THETA_M RFSEA_LIT(1000.0, 1.0e+03)" in header
    assert "LIMITS = np.array([1000.0, " in module


def test_comment_text_breaks_up_trigraphs():
    """A second line of defence behind text_problem: no ``??`` reaches a C comment,
    whatever the text (non-ASCII characters print as ``?``)."""
    from rfsea_gen.printing import comment_text
    for text in ("a??/", "??=", "\u00e9\u20ac x", "???", "?\u00e9?"):
        assert "??" not in comment_text(text), text


def test_an_impossible_integer_design_leaves_out_its_header_only(tmp_path, capsys):
    path = tmp_path / "rfsea.toml"
    path.write_text(RFSEA + "\n[observer.fixed]\ninputs = { tau_m = 1e12 }\n")
    out = tmp_path / "gen"
    assert main(["generate", "--out", str(out), str(path)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no integer-only header" in err and "full scale" in err
    names = sorted(p.name for p in (out / "rfsea").iterdir())
    assert "rfsea_observer_q.h" not in names and "rfsea_observer.h" in names
