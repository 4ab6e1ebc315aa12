"""Portability of the generated C headers: C90 compilers and MISRA C:2012.

* Every function is declared through ``<NAME>_INLINE`` (``<NAME>_Q_INLINE`` in
  the integer header), and the headers carry no ``//`` comment (quick, on the
  rendered text).
* The headers, rendered from the templates for the shipped topologies and for
  topologies written for the tests, build and run as C90 (``gcc -std=c90
  -pedantic-errors -Wdeclaration-after-statement``, the ``static __inline``
  fallback, checked in the preprocessor's macros), as C99 and C++ under the
  strict flags of :data:`harness.WARNINGS`, and as C90 for a Cortex-M0 (the
  integer header given ``long long``, as C90 compilers offer it). A macro
  defined before the include wins.
* cppcheck's misra addon (``bench/misra.py``) finds no mandatory finding and
  no required one that the header does not document as a deviation.

The headers are rendered into a temporary directory, so these tests check the
templates, not the committed ``generated/``.
"""

import importlib.util
import re

import pytest

import rfsea_gen

from harness import LANGUAGES, ROOT, SHIPPED, WARNINGS, compiler, run, tool
from topologies import ROTARY, TWO_INPUTS

_spec = importlib.util.spec_from_file_location("bench_misra", ROOT / "bench" / "misra.py")
misra = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(misra)

#: topologies written for the tests, beside the shipped ones
WRITTEN = {"rotary_joint": ROTARY, "twoinputs": TWO_INPUTS}
TOPOLOGIES = SHIPPED + sorted(WRITTEN)
#: cppcheck's MISRA addon takes seconds per header: one shipped topology (the
#: others differ from it only in their numbers) and the ones written for the test
MISRA_TOPOLOGIES = ["rfsea", *sorted(WRITTEN)]

C90 = ["-std=c90", "-pedantic-errors", "-Wdeclaration-after-statement", *WARNINGS]
CORTEX_M0 = ["-mcpu=cortex-m0", "-mthumb", "-Os"]


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, shipped_actuator):
    """``get(name)``: ``(directory, actuator)`` of a topology's files, rendered once."""
    done = {}

    def get(name):
        if name not in done:
            out = tmp_path_factory.mktemp(name)
            if name in WRITTEN:
                (out / f"{name}.toml").write_text(WRITTEN[name])
                act = rfsea_gen.load(out / f"{name}.toml")
            else:
                act = shipped_actuator(name)
            act.write(out / "out")
            done[name] = (out / "out" / act.name, act)
        return done[name]
    return get


def _api(directory, name):
    """The generated module's input and measured names, in declaration order."""
    spec = importlib.util.spec_from_file_location(f"portability_{name}",
                                                  directory / f"{name}_observer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return list(module.INPUTS), list(module.MEASURED)


def driver(directory, name):
    """A C90 program that includes every header of ``name`` and steps each
    filter and the controller 100 times on a slow ramp; exit 0 when every
    output is finite and no status flag is set."""
    inputs, measured = _api(directory, name)
    p, P = name, name.upper()
    control = (directory / f"{name}_control.h").exists()
    ramp = lambda n: "".join(f", ({p}_real)(1e-4 * (double)(k + {i}))"  # noqa: E731
                             for i in range(n))
    counts = lambda n: "".join(f", (int32_t)(k + {i})" for i in range(n))  # noqa: E731
    y0 = "".join(f", ({p}_real)0" for _ in measured)
    lines = ["#include <stdio.h>", f'#include "{name}_observer.h"',
             f'#include "{name}_control.h"' if control else "", f'#include "{name}_observer_q.h"',
             "int main(void)", "{",
             f"    {p}_kf_t kf;", f"    {p}_efo_t efo;", f"    {p}_kfq_t kfq;",
             f"    {p}_ctl_t ctl;" if control else "",
             f"    {p}_real sum = ({p}_real)0;", "    int32_t q = 0;", "    int k = 0;",
             f"    {p}_kf_init_from(&kf{y0});", f"    {p}_efo_init_from(&efo{y0});",
             f"    {p}_kfq_init_from(&kfq{counts(len(measured))});"]
    if control:
        lines += [f"    {p}_ctl_init(&ctl, {P}_CTL_ZERO_FORCE, ({p}_real)0, ({p}_real)0,"
                  f" ({p}_real)0);", f"    {p}_ctl_rest_from(&ctl{y0});"]
    lines += ["    for (k = 0; k < 100; ++k) {",
              f"        sum += {p}_kf_step(&kf{ramp(len(inputs))}{ramp(len(measured))});",
              f"        sum += {p}_efo_step(&efo{ramp(len(measured))});",
              f"        q = {p}_kfq_step(&kfq{counts(len(inputs))}{counts(len(measured))});"]
    if control:
        lines.append(f"        sum += {p}_ctl_step(&ctl, ({p}_real)0{ramp(len(measured))});")
    status = "kf.status | efo.status | kfq.status" + (" | ctl.status" if control else "")
    lines += ["    }", '    printf("%g %ld %u\\n", (double)sum, (long)q, (unsigned)(' + status + "));",
              f"    return (sum == sum && ({status}) == 0u) ? 0 : 1;", "}", ""]
    return "\n".join(line for line in lines if line)


def _build(directory, name, cc, flags, tmp_path, real="float", stem="driver", link=True):
    source = tmp_path / f"{stem}.c"
    source.write_text(driver(directory, name))
    out = tmp_path / (stem if link else f"{stem}.o")
    run([cc, *flags, f"-D{name.upper()}_REAL={real}", "-I", directory, source,
         *([] if link else ["-c"]), "-o", out])
    return out, source


def _macros(cc, flags, directory, source):
    text = run([cc, *flags, "-I", directory, "-dM", "-E", source]).stdout
    return dict(re.findall(r"^#define (\w+) (.*)$", text, re.M))


# --------------------------------------------------------------------------- quick: the text


def _code(text):
    """A header without its comments and preprocessor lines."""
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S).replace("\\\n", " ")
    return "\n".join(line for line in code.split("\n") if not line.lstrip().startswith("#"))


@pytest.mark.parametrize("name", SHIPPED)
def test_every_function_is_declared_through_a_macro(name, shipped_actuator):
    """No inline keyword outside the macros' definitions, whose C90 fallback
    the C90 builds check: every function starts with one of the header's macros."""
    headers = {k.rsplit("/", 1)[-1]: v for k, v in shipped_actuator(name).render().items()
               if k.endswith(".h")}
    assert set(headers) >= {f"{name}_observer.h", f"{name}_observer_q.h"}
    for header, text in headers.items():
        code = _code(text)
        assert re.findall(r"\b(?:__)?inline(?:__)?\b", code) == [], header
        functions = re.findall(r"^(\w[^;{}]*?\))\n\{", code, re.M)
        defined = set(re.findall(r"^#define (\w+)", text, re.M))
        assert functions, header
        assert [f for f in functions if f.split()[0] not in defined] == [], header


@pytest.mark.parametrize("name", SHIPPED)
def test_no_cxx_comments(name, shipped_actuator):
    for header, text in shipped_actuator(name).render().items():
        if header.endswith(".h"):
            code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
            code = re.sub(r'"(?:\\.|[^"\\\n])*"', '""', code)  # strings: #error's text
            assert "//" not in code, header


# --------------------------------------------------------------------------- compilers


@pytest.mark.slow
@pytest.mark.parametrize("real", ["float", "double"])
@pytest.mark.parametrize("name", TOPOLOGIES)
def test_headers_build_and_run_as_c90(name, real, rendered, tmp_path):
    """Both product forms of the integer header: the host's (32 x 32 -> 64)
    and the Cortex-M0's (split)."""
    directory, _ = rendered(name)
    cc = compiler("c")
    for wide in (0, 1):
        flags = [*C90, "-O1", f"-D{name.upper()}_Q_WIDE_MULTIPLY={wide}"]
        binary, source = _build(directory, name, cc, flags, tmp_path, real, f"driver{wide}")
        run([binary])
    macros = _macros(cc, C90, directory, source)
    assert macros[f"{name.upper()}_INLINE"] == "static __inline"
    assert macros[f"{name.upper()}_Q_INLINE"] == "static __inline"


@pytest.mark.slow
@pytest.mark.parametrize("language", sorted(LANGUAGES))
@pytest.mark.parametrize("name", TOPOLOGIES)
def test_headers_build_and_run_under_the_strict_flags(name, language, rendered, tmp_path):
    """C99 and C++11 with -Werror and the rest: the inline branch, both precisions."""
    directory, _ = rendered(name)
    cc = compiler(language)
    for real in ("float", "double"):
        flags = [*LANGUAGES[language], "-O1", *WARNINGS]
        binary, source = _build(directory, name, cc, flags, tmp_path, real, f"driver_{real}")
        run([binary])
    assert _macros(cc, flags, directory, source)[f"{name.upper()}_INLINE"] == "static inline"


@pytest.mark.slow
@pytest.mark.parametrize("name", TOPOLOGIES)
def test_headers_build_as_c90_for_a_cortex_m0(name, rendered, tmp_path):
    """C90 has no 64-bit integer: the integer header needs long long, which
    C90 compilers for 32-bit cores offer as an extension (-Wno-long-long)."""
    directory, _ = rendered(name)
    cc = tool("arm-none-eabi-gcc")
    _build(directory, name, cc, [*CORTEX_M0, *C90, "-Wno-long-long"], tmp_path, link=False)


@pytest.mark.slow
def test_a_macro_defined_before_the_include_wins(rendered, tmp_path):
    name = SHIPPED[0]
    directory, _ = rendered(name)
    source = tmp_path / "driver.c"
    source.write_text(driver(directory, name))
    chosen = [f"-D{name.upper()}_INLINE=static __inline__",
              f"-D{name.upper()}_Q_INLINE=static __inline__"]
    cc = compiler("c")
    run([cc, *C90, *chosen, "-I", directory, source, "-o", tmp_path / "driver"])
    macros = _macros(cc, [*C90, *chosen], directory, source)
    assert macros[f"{name.upper()}_INLINE"] == macros[f"{name.upper()}_Q_INLINE"] \
        == "static __inline__"


# --------------------------------------------------------------------------- MISRA C:2012


@pytest.mark.slow
@pytest.mark.parametrize("name", MISRA_TOPOLOGIES)
def test_misra_findings_are_advisory_or_documented(name, rendered):
    """Each header alone in each of its builds, then all of them together:
    no mandatory finding, and every required one is a documented deviation."""
    tool("cppcheck")
    directory, _ = rendered(name)
    headers = sorted(directory.glob("*.h"))
    texts = {h.name: h.read_text() for h in headers}
    found = set()
    for header in headers:
        for defines in misra.configurations(header).values():
            found |= misra.analyse(header, defines)
    for real in ("float", "double"):
        found |= misra.analyse_project(headers, [f"-D{name.upper()}_REAL={real}"])
    assert [f for f in found if f.category == "mandatory"] == []
    missing = misra.undocumented(found, texts)
    assert missing == [], "\n".join(
        f"{f.header}:{f.line}: rule {f.rule} ({f.category}) is not a documented deviation: "
        f"{texts[f.header].splitlines()[f.line - 1].strip()}" for f in missing)


@pytest.mark.parametrize("text, expected", [
    ("/* a\n * MISRA C:2012 deviations:\n *   Rule 5.6 (required): why\n */", {"5.6"}),
    ("/* MISRA C:2012 deviations, all here:\n * Rule 10.4 (required), Rule 10.7 (required):"
     " why */", {"10.4", "10.7"}),
    ("/* Rule 5.6 (required): outside the section */", set()),
    ("/* MISRA C:2012 deviations: none */ /* Rule 5.6 (required): after it */", set()),
])
def test_documented_deviations(text, expected):
    assert misra.documented_deviations(text) == expected


def test_undocumented_counts_required_and_mandatory_only():
    text = "/* MISRA C:2012 deviations:\n * Rule 10.1 (required): why */"
    found = {misra.Finding("a.h", 1, "10.1"), misra.Finding("a.h", 2, "12.1"),
             misra.Finding("a.h", 3, "10.4"), misra.Finding("a.h", 4, "9.1")}
    assert misra.undocumented(found, {"a.h": text}) == [misra.Finding("a.h", 3, "10.4"),
                                                        misra.Finding("a.h", 4, "9.1")]


def test_every_rule_has_a_category():
    assert set(misra.RULE_CATEGORY.values()) == set(misra.CATEGORIES)
    assert misra.category("12.1") == "advisory" and misra.category("10.1") == "required"
    assert misra.category("9.1") == "mandatory"
    assert misra.category("99.9") == "required"  # unknown: the strict reading
