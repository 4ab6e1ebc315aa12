"""The reserved names: derived from what the templates emit, and enough to keep
generated code building whatever names a topology declares.

The lists of :mod:`rfsea_gen.reserved` are committed (the module imports
nothing); these tests render every template for the shipped topologies,
collect the identifiers a declared name can meet and fail with the difference
when the lists and the templates disagree: a template that starts emitting a
new identifier fails here until the identifier is listed.
"""

import ast
import builtins
import importlib.util
import re

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen import reserved
from rfsea_gen.errors import TopologyError
from rfsea_gen.render import artefacts, template_names
from rfsea_gen.topology import identifier_problem, loads

from harness import DERIVE, SHIPPED, WARNINGS, compiler, run, tool
from topologies import HOSTILE_NAMES, NEAR_MISS_NAMES, hostile_name, rename_names

# --------------------------------------------------------------------------- identifiers
# What a declared name can meet. It becomes a parameter of generated functions
# (C and Python) and a part of macro names, so it can clash with: in C, the
# file-scope names (macros, typedefs, functions) and the names of the
# functions that take declared names, but not struct members (after -> or .,
# or declared in a struct) nor macro parameters; in Python, the module-level
# names, the builtins the module uses and the names of the functions that
# take declared names (not the locals of the others, nor attributes).

_C_TOKEN = re.compile(r"""
    (?P<comment>/\*.*?\*/|//[^\n]*)
  | (?P<string>"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*')
  | (?P<number>\.?\d(?:[eEpP][+-]|[\w.])*)
  | (?P<name>[A-Za-z_]\w*)
  | (?P<space>\s+)
  | (?P<punct>->|\#\#|.)
""", re.S | re.X)

#: Identifiers of macro bodies that are never identifiers once expanded:
#: {NAME}_LIT pastes ``f`` onto a number (0.5 -> 0.5f).
PASTED = {"f"}


def _c_tokens(text):
    return [(m.lastgroup, m.group()) for m in _C_TOKEN.finditer(text)
            if m.lastgroup not in ("comment", "space")]


def c_identifiers(text, names):
    """``(identifiers, macro_bodies)`` of a C header: the identifiers a parameter
    named in ``names`` can meet, and those the macro bodies use besides their
    parameters."""
    found, bodies, code = set(), set(), []
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)  # comments span lines
    for line in text.replace("\\\n", " ").split("\n"):
        if line.lstrip().startswith("#"):
            _directive(line, found, bodies)
        else:
            code.append(line)
    _c_code(_c_tokens("\n".join(code)), set(names), found)
    return found, bodies


def _directive(line, found, bodies):
    m = re.match(r"\s*#\s*define\s+(\w+)(\(([^)]*)\))?(.*)", line)
    if re.match(r"\s*#\s*include\b", line):  # a header's name is no identifier
        return
    if m is None:  # #if, #ifndef ...: macro names; the directive's own name is not one
        found.update(v for k, v in _c_tokens(line.lstrip()[1:])[1:]
                     if k == "name" and v != "defined")
        return
    found.add(m.group(1))
    params = {p.strip() for p in (m.group(3) or "").split(",")}
    bodies.update(v for k, v in _c_tokens(m.group(4)) if k == "name" and v not in params)


def _c_code(tokens, names, found):
    """File-scope declarations: typedef'd structs and functions."""
    item, i = [], 0
    while i < len(tokens):
        kind, value = tokens[i]
        if value == "extern" and i + 2 < len(tokens) and tokens[i + 2][1] == "{":
            end = _matching(tokens, i + 2)  # extern "C" { ... }: its contents are file scope
            tokens = tokens[:i] + tokens[i + 3:end] + tokens[end + 1:]
            continue
        if value == "{":
            end = _matching(tokens, i)
            if item and item[-1][1] == ")":  # a function definition
                start = max(j for j, t in enumerate(item) if t[1] == "(")
                found.update(v for k, v in item[:start] if k == "name")
                if {v for k, v in item[start:] if k == "name"} & names:
                    found.update(_c_names(item[start:] + tokens[i:end + 1]))
            else:  # a struct: its members are not names a parameter can meet, its types prefixed
                found.update(v for k, v in item if k == "name")
            item, i = [], end + 1
            continue
        if value == ";":
            found.update(_c_names(item))
            item = []
        else:
            item.append(tokens[i])
        i += 1
    found.update(_c_names(item))


def _matching(tokens, i):
    depth = 0
    for j in range(i, len(tokens)):
        depth += {"{": 1, "}": -1}.get(tokens[j][1], 0)
        if depth == 0:
            return j
    raise AssertionError("unbalanced braces in a generated header")


def _c_names(tokens):
    """The names of a token run, without members (after -> or .)."""
    return {v for j, (k, v) in enumerate(tokens)
            if k == "name" and not (j and tokens[j - 1][1] in ("->", "."))}


def python_identifiers(text, names):
    """The identifiers of a Python module that a parameter named in ``names`` can meet."""
    tree = ast.parse(text)
    found = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and hasattr(builtins, n.id)}
    _python_scope(tree, set(names), found)
    return found


def _python_scope(node, names, found):
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            if isinstance(node, ast.Module):
                found.add(child.name)
            if isinstance(child, ast.ClassDef):
                _python_scope(child, names, found)
            elif {a.arg for a in child.args.posonlyargs + child.args.args
                  + child.args.kwonlyargs} & names:
                found.update(_python_names(child))
            continue
        if isinstance(child, ast.Name):
            found.add(child.id)
        elif isinstance(child, ast.alias):
            found.add((child.asname or child.name).split(".")[0])
        _python_scope(child, names, found)


def _python_names(function):
    found = set()
    for node in ast.walk(function):
        if isinstance(node, ast.Name):
            found.add(node.id)
        elif isinstance(node, ast.arg):
            found.add(node.arg)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node is not function:
            found.add(node.name)
    return found


# --------------------------------------------------------------------------- what is emitted


def _by_pattern(name):
    """Refused by identifier_problem's patterns (underscores), so never listed."""
    return name.startswith("_") or name.endswith("_") or "__" in name


def emitted(act):
    """``(names, prefixed, bodies, families)``: what the templates emit for one topology.

    ``names``: the identifiers a declared name can meet, less the topology's own
    names, the prefixed ones and those refused by pattern; ``prefixed``: what
    follows the topology's name (``kf_step``, ``TS``) in the others, less the
    families built from declared names (``X_THETA_M``) and those ending in an
    underscore (no declared name does, in any case); ``bodies``: the names
    macro bodies use, less their parameters and the prefixed ones; ``families``:
    those of :data:`~rfsea_gen.reserved.PREFIXED_FAMILIES` found.
    """
    top = act.topology
    declared = {x.name for x in (*top.parameters, *top.coordinates, *top.inputs)}
    derived = declared | {c.name + s for c in top.coordinates for s in ("_dot", "_ddot")}
    families = {f + n.upper(): f for f in reserved.PREFIXED_FAMILIES for n in derived}
    found, bodies = set(), set()
    for output, text in act.render().items():
        if output.endswith(".h"):
            names, body = c_identifiers(text, declared)
            bodies |= body
        elif output.endswith(".py"):
            names = python_identifiers(text, declared)
        else:
            # data and build manifests: no C or Python identifier in them
            assert output.endswith((".json", "CMakeLists.txt")), \
                f"{output}: a language these tests cannot read"
            continue
        found |= names - derived
    prefixes = (f"{top.name}_", f"{top.name.upper()}_")
    prefixed = {n[len(p):] for n in found | bodies for p in prefixes
                if n.startswith(p) and not n.endswith("_")}  # no declared name ends in _
    found = {n for n in found if not n.startswith(prefixes) and not _by_pattern(n)}
    bodies = {n for n in bodies if not n.startswith(prefixes)}
    return (found, prefixed - set(families), bodies,
            {families[s] for s in prefixed if s in families})


@pytest.fixture(scope="module")
def emitted_by_shipped(shipped_actuator):
    """:func:`emitted`, united over the shipped topologies."""
    united = [set(), set(), set(), set()]
    for name in SHIPPED:
        united = [a | b for a, b in zip(united, emitted(shipped_actuator(name)))]
    return united


def _difference(found, listed, what):
    missing, stale = sorted(found - listed), sorted(listed - found)
    return (f"rfsea_gen/reserved.py {what} and the templates disagree:\n"
            f"  emitted but not listed (add them): {' '.join(missing) or '-'}\n"
            f"  listed but no longer emitted (remove them): {' '.join(stale) or '-'}")


def test_the_reserved_names_load_without_imports():
    """topology.py reads them at load time: no template machinery may come with them."""
    tree = ast.parse(open(reserved.__file__, encoding="utf-8").read())
    assert [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))] == []


def test_every_template_is_rendered():
    """A template that render.artefacts leaves out escapes the derivation below."""
    outputs = {template for template, _ in artefacts("any_name")}
    unrendered = sorted({t for t in template_names() if not t.startswith("_")} - outputs)
    assert unrendered == [], ("templates without an output in rfsea_gen/render.py artefacts(), "
                              "so no reserved name is derived from them")
    assert outputs <= set(template_names())


def test_template_names_are_what_the_templates_emit(emitted_by_shipped):
    found = emitted_by_shipped[0] - reserved.C_KEYWORDS - reserved.PYTHON_KEYWORDS
    assert found == reserved.TEMPLATE_NAMES, _difference(found, reserved.TEMPLATE_NAMES,
                                                         "TEMPLATE_NAMES")


def test_prefixed_names_are_what_the_templates_emit(emitted_by_shipped):
    found = emitted_by_shipped[1]
    assert found == reserved.PREFIXED, _difference(found, reserved.PREFIXED, "PREFIXED")
    families = emitted_by_shipped[3]
    assert families == set(reserved.PREFIXED_FAMILIES), _difference(
        families, set(reserved.PREFIXED_FAMILIES), "PREFIXED_FAMILIES")


def test_macro_bodies_use_their_parameters_only(emitted_by_shipped):
    # a name no declared name can take (a keyword, a C library macro, a
    # double-underscore name) cannot meet one
    unexpected = {n for n in emitted_by_shipped[2] - PASTED if identifier_problem(n) is None}
    assert not unexpected, (f"macro bodies use {sorted(unexpected)}, which a declared name "
                            "could meet: reserve them in rfsea_gen/reserved.py (or, if the "
                            "macro pastes them onto a token, add them to PASTED here)")


def test_every_emitted_name_is_refused(emitted_by_shipped):
    accepted = sorted(n for n in emitted_by_shipped[0] if identifier_problem(n) is None)
    assert accepted == []


@pytest.mark.parametrize("name", SHIPPED)
def test_every_prefixed_name_is_refused(name, shipped_actuator):
    act = shipped_actuator(name)
    text = (DERIVE / f"{name}.toml").read_text()
    parameter = act.topology.parameters[0].name
    for ident in reserved.prefixed_names(name):
        with pytest.raises(TopologyError, match=f"parameters.{ident}: "):
            loads(re.sub(rf"\b{parameter}\b", ident, text), f"{name}.toml")


@pytest.mark.parametrize("source, names, expected", [
    ("/* kf ref */ typedef struct { p_real member; } p_t;", {"a"}, {"typedef", "struct", "p_t"}),
    ('#define P_M(a, b) a##b\n#define P_S "s"', {"a"}, {"P_M", "P_S"}),
    ("#include <stdint.h>\n#if defined(P_X) && P_Y\n#endif", {"a"}, {"P_X", "P_Y"}),
    ("static inline void p_init(p_t *kf) { kf->x = loc; }", {"a"},
     {"static", "inline", "void", "p_init"}),
    ("static inline void p_step(p_t *kf, p_real a) { kf->x = loc + a; }", {"a"},
     {"static", "inline", "void", "p_step", "p_t", "kf", "p_real", "a", "loc"}),
    ('#ifdef __cplusplus\nextern "C" {\n#endif\nint g(int a) { return b; }\n'
     '#ifdef __cplusplus\n}\n#endif', {"a"}, {"__cplusplus", "int", "g", "a", "return", "b"}),
])
def test_c_identifiers(source, names, expected):
    assert c_identifiers(source, names)[0] == expected


@pytest.mark.parametrize("source, expected", [
    ('"""doc kf"""\nimport numpy as np\nX = np.zeros(2)\n', {"np", "X"}),
    ("def _h(n):\n    i = len(n)\n    return i\n", {"_h", "len"}),
    ("def g(a):\n    i = max(a)\n    return i.real\n", {"g", "a", "i", "max"}),
    ("class K:\n    def step(self, a):\n        self.x = y\n", {"K", "self", "a", "y"}),
])
def test_python_identifiers(source, expected):
    assert python_identifiers(source, {"a"}) == expected


# Headers whose every macro the committed C library list must hold; a
# compiler's own predefined macros must be in PLATFORM_MACROS.
_HEADERS = ["math.h", "errno.h", "complex.h", "stdint.h", "stdbool.h", "stddef.h",
            "float.h", "fenv.h", "assert.h", "stdalign.h", "stdnoreturn.h", "iso646.h"]


@pytest.mark.slow
@pytest.mark.parametrize("cc", ["host", "arm-none-eabi-gcc"])
def test_the_c_library_list_holds_the_headers_macros(cc, tmp_path):
    cc = compiler("c") if cc == "host" else tool(cc)
    source = tmp_path / "headers.c"
    source.write_text("".join(f"#include <{h}>\n" for h in _HEADERS))
    macros = run([cc, "-std=gnu11", "-dM", "-E", source]).stdout
    names = {m.group(1) for m in re.finditer(r"#define (\w+)", macros)}
    listed = (reserved.C_LIBRARY | reserved.PLATFORM_MACROS | reserved.C_KEYWORDS)
    missing = sorted(n for n in names if not _by_pattern(n) and n not in listed)
    assert missing == [], f"add to rfsea_gen/reserved.py C_LIBRARY: {' '.join(missing)}"


# --------------------------------------------------------------------------- hostile builds

_LIBC = ("#include <math.h>\n#include <errno.h>\n#ifndef __cplusplus\n#include <complex.h>\n"
         "#endif\n#include <stdint.h>\n#include <stdbool.h>\n#include <stddef.h>\n"
         "#include <stdio.h>\n#include <stdlib.h>\n#include <string.h>\n#include <float.h>\n"
         "#include <limits.h>\n#include <fenv.h>\n#include <assert.h>\n")


def _unit_words(text):
    """The words of a topology text's unit strings: a declared name that is one
    (a gear ratio ``N`` beside torques in ``N*m``) cannot be renamed as a whole
    word without renaming the unit too."""
    return {w for unit in re.findall(r'\bunit\s*=\s*"([^"]*)"', text)
            for w in re.findall(r"[A-Za-z_]\w*", unit)}


def _slots(top, text):
    """The declared names a hostile name may replace (not the coordinate the
    patterns build on, nor a name that is also a unit word of ``text``), and
    that coordinate."""
    coordinate = top.measured[0]
    names = [x.name for x in (*top.parameters, *top.coordinates, *top.inputs)]
    units = _unit_words(text)
    return [n for n in names if n != coordinate and n not in units], coordinate


def _case_twin(top, slot, candidate):
    """The declared name (other than ``slot``) ``candidate`` differs from only
    in case, or None: the topology refuses such a pair whatever the name."""
    names = [x.name for x in (*top.parameters, *top.coordinates, *top.inputs)]
    return next((n for n in names if n != slot and n != candidate
                 and n.lower() == candidate.lower()), None)


def _classify(name, text):
    """Each hostile and near-miss name in one slot of the topology: the refused
    names checked for their one-line error, the accepted ones returned by slot,
    and the near misses that another declared name of the topology already
    takes in another case (refused for that: checked, and returned)."""
    top = loads(text, f"{name}.toml")
    slots, coordinate = _slots(top, text)
    accepted = {slot: [] for slot in slots}
    twins = []
    patterns = [p for names in HOSTILE_NAMES.values() for p in names] + NEAR_MISS_NAMES
    for i, pattern in enumerate(patterns):
        hostile, slot = hostile_name(pattern, name, coordinate), slots[i % len(slots)]
        try:
            loads(rename_names(text, {slot: hostile}), f"{name}.toml")
        except TopologyError as err:
            assert "\n" not in str(err) and str(err).startswith(f"{name}.toml: "), str(err)
            if pattern in NEAR_MISS_NAMES and _case_twin(top, slot, hostile):
                assert "only in case" in str(err), str(err)
                twins.append(hostile)
            continue
        accepted[slot].append(hostile)
    return accepted, twins


def _import(path):
    spec = importlib.util.spec_from_file_location(f"hostile_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run_python(directory, name):
    """One step of every generated class, called with the names as keywords (the
    extended Kalman filter of a nonlinear model at its operating point)."""
    obs = _import(directory / f"{name}_observer.py")
    inputs, measured = list(obs.INPUTS), list(obs.MEASURED)
    zero = dict.fromkeys(inputs + measured, 0.0)
    assert np.isfinite(obs.KalmanFilter().step(**zero))
    assert np.isfinite(obs.ExternalForceObserver().step(**dict.fromkeys(measured, 0.0)))
    if "ekf" in obs.OBSERVERS:
        at_rest = {**dict(zip(inputs, obs.U0)), **dict(zip(measured, obs.Y0))}
        ekf = obs.ExtendedKalmanFilter()
        assert np.isfinite(ekf.step(**at_rest)) and ekf.status == 0
    kf, efo = obs.estimate(**{n: np.zeros(8) for n in inputs + measured})
    assert np.all(np.isfinite(kf)) and np.all(np.isfinite(efo))
    if (directory / f"{name}_control.py").exists():
        ctl = _import(directory / f"{name}_control.py")
        gains = next(iter(ctl.IMPEDANCES.values()))
        controller = ctl.Controller("impedance", *gains)
        assert np.isfinite(controller.step(0.0, **dict.fromkeys(measured, 0.0)))
    return inputs, measured


def _driver(name, inputs, measured, control, ekf=False):
    """A C program that includes the C library's common headers, then the
    generated headers, and runs one step of each observer (the EKF's at the
    operating point) and the controller."""
    p, P = name, name.upper()
    zeros = lambda n: "".join(f", ({p}_real)0" for _ in range(n))  # noqa: E731
    lines = [_LIBC, f'#include "{name}_observer.h"\n']
    body = [f"    {p}_kf_t kf;", f"    {p}_efo_t efo;", f"    {p}_real sum;",
            f"    {p}_kf_init(&kf);", f"    {p}_efo_init(&efo);",
            f"    sum = {p}_kf_step(&kf{zeros(len(inputs) + len(measured))});",
            f"    sum += {p}_efo_step(&efo{zeros(len(measured))});"]
    if ekf:
        at_rest = "".join([f", {P}_U0_{n.upper()}" for n in inputs]
                          + [f", {P}_Y0_{n.upper()}" for n in measured])
        body += [f"    {p}_ekf_t ekf;", f"    {p}_ekf_init(&ekf);",
                 f"    sum += {p}_ekf_step(&ekf{at_rest});"]
    if control:
        lines.append(f'#include "{name}_control.h"\n')
        body += [f"    {p}_ctl_t ctl;",
                 f"    {p}_ctl_init(&ctl, {P}_CTL_IMPEDANCE, {P}_CTL_LOW_M_G, {P}_CTL_LOW_B_G,"
                 f" {P}_CTL_LOW_K_G);",
                 f"    sum += {p}_ctl_step(&ctl, ({p}_real)0{zeros(len(measured))});"]
    # declarations first (C90 style, as the headers): the ctl block moves them
    decls = [b for b in body if b.strip().split(" ")[0].endswith("_t") or " sum;" in b]
    rest = [b for b in body if b not in decls]
    main = ("int main(void)\n{\n" + "\n".join(decls + rest)
            + '\n    printf("%g\\n", (double)sum);\n    return sum == sum ? 0 : 1;\n}\n')
    return "".join(lines) + main


def _build(directory, name, inputs, measured, ekf=False):
    """gnu11 (double and float: compiled and run) and C++20 (syntax) builds, -Werror."""
    control = (directory / f"{name}_control.h").exists()
    source = directory / "driver.c"
    source.write_text(_driver(name, inputs, measured, control, ekf))
    for real in ("double", "float"):
        binary = directory / f"driver_{real}"
        run([compiler("c"), "-std=gnu11", "-O1", *WARNINGS, f"-D{name.upper()}_REAL={real}",
             "-I", directory, source, "-o", binary, "-lm"])
        run([binary])
    run([compiler("c++"), "-x", "c++", "-std=c++20", *WARNINGS, "-fsyntax-only",
         "-I", directory, source])


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_hostile_names_are_refused_or_build(name, tmp_path):
    """Every hostile name is refused with one line, or (the near misses) the
    generated code with it builds: C with the C library's headers in front,
    -Werror in gnu11 and C++20, and the Python twins run one step."""
    text = (DERIVE / f"{name}.toml").read_text()
    accepted, twins = _classify(name, text)
    taken = sorted(n for names in accepted.values() for n in names)
    coordinate = _slots(loads(text), text)[1]
    near = sorted(n for n in (hostile_name(p, name, coordinate) for p in NEAR_MISS_NAMES)
                  if n not in twins)
    assert taken == near, (f"accepted hostile names {sorted(set(taken) - set(near))}, "
                           f"refused near misses {sorted(set(near) - set(taken))}")
    for batch in range(max(len(v) for v in accepted.values())):
        mapping = {slot: names[batch] for slot, names in accepted.items() if batch < len(names)}
        # and the topology renamed too, to names near the C library's prefixes
        topology = ("Nan", "Int8", "linux2", "Flt", "Complex")[batch % 5]
        renamed = rename_names(text, mapping).replace(f'name = "{name}"',
                                                      f'name = "{topology}"', 1)
        path = tmp_path / f"batch{batch}" / f"{topology}.toml"
        path.parent.mkdir()
        path.write_text(renamed)
        act = rfsea_gen.load(path)
        act.write(path.parent / "out")
        directory = path.parent / "out" / topology
        inputs, measured = _run_python(directory, topology)
        _build(directory, topology, inputs, measured, act.observers.ekf is not None)
