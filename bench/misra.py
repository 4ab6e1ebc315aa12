"""MISRA C:2012 findings of the generated C headers, from cppcheck's misra addon.

Every header a topology generates is analysed on its own, in a translation
unit that includes nothing else: the float observer and the controller in
float and in double, the integer observer in both of its product forms
(``<NAME>_Q_WIDE_MULTIPLY`` 0 and 1). Then all of a topology's translation
units are analysed together ("project"), for the rules that look across
translation units (identifiers, typedefs, declarations).

Each finding is classified by the category of its rule (:data:`RULE_CATEGORY`,
the public metadata of MISRA C:2012 with its amendments 1 and 2). A required
or mandatory finding is *documented* when the header's comment lists its rule
under "MISRA C:2012 deviations" (a line ``Rule N.M (required): reason``);
:func:`undocumented` returns the others, which tests/test_portability.py
requires to be none.

    .venv/bin/python bench/misra.py [--topology FILE ...] [--strict]

Without ``--topology`` the shipped topologies (``derive/*.toml``) are
rendered from the templates into a temporary directory (``generated/`` is not
read). ``--strict`` exits 1 when a required or mandatory finding is
undocumented. Without a rule-texts file the addon names each rule by number
only, which is all this needs.
"""

from __future__ import annotations

import argparse
import collections
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import NamedTuple

__all__ = ["RULE_CATEGORY", "CATEGORIES", "Finding", "configurations", "analyse", "analyse_project",
           "category", "documented_deviations", "undocumented", "render", "main"]

ROOT = Path(__file__).resolve().parent.parent

#: The category of every MISRA C:2012 rule (with amendments 1 and 2) and
#: directive ("D4.1"), as the guidelines publish it.
RULE_CATEGORY = {
    **dict.fromkeys(["1.1", "1.3", "1.4"], "required"), "1.2": "advisory",
    **dict.fromkeys(["2.1", "2.2"], "required"),
    **dict.fromkeys(["2.3", "2.4", "2.5", "2.6", "2.7"], "advisory"),
    "3.1": "required", "3.2": "required",
    "4.1": "required", "4.2": "advisory",
    **dict.fromkeys([f"5.{i}" for i in range(1, 10)], "required"), "5.9": "advisory",
    "6.1": "required", "6.2": "required",
    **dict.fromkeys([f"7.{i}" for i in range(1, 5)], "required"),
    **dict.fromkeys([f"8.{i}" for i in range(1, 15)], "required"),
    **dict.fromkeys(["8.7", "8.9", "8.11", "8.13"], "advisory"),
    "9.1": "mandatory", **dict.fromkeys(["9.2", "9.3", "9.4", "9.5"], "required"),
    **dict.fromkeys([f"10.{i}" for i in range(1, 9)], "required"), "10.5": "advisory",
    **dict.fromkeys([f"11.{i}" for i in range(1, 10)], "required"),
    **dict.fromkeys(["11.4", "11.5"], "advisory"),
    "12.1": "advisory", "12.2": "required", "12.3": "advisory", "12.4": "advisory",
    "12.5": "mandatory",
    **dict.fromkeys(["13.1", "13.2", "13.5"], "required"),
    **dict.fromkeys(["13.3", "13.4"], "advisory"), "13.6": "mandatory",
    **dict.fromkeys([f"14.{i}" for i in range(1, 5)], "required"),
    **dict.fromkeys(["15.1", "15.4", "15.5"], "advisory"),
    **dict.fromkeys(["15.2", "15.3", "15.6", "15.7"], "required"),
    **dict.fromkeys([f"16.{i}" for i in range(1, 8)], "required"),
    **dict.fromkeys(["17.1", "17.2", "17.7"], "required"),
    **dict.fromkeys(["17.3", "17.4", "17.6"], "mandatory"),
    **dict.fromkeys(["17.5", "17.8"], "advisory"),
    **dict.fromkeys(["18.1", "18.2", "18.3", "18.6", "18.7", "18.8"], "required"),
    **dict.fromkeys(["18.4", "18.5"], "advisory"),
    "19.1": "mandatory", "19.2": "advisory",
    **dict.fromkeys([f"20.{i}" for i in range(1, 15)], "required"),
    **dict.fromkeys(["20.1", "20.5", "20.10"], "advisory"),
    **dict.fromkeys([f"21.{i}" for i in range(1, 22)], "required"), "21.12": "advisory",
    **dict.fromkeys(["21.13", "21.17", "21.18", "21.19", "21.20"], "mandatory"),
    **dict.fromkeys([f"22.{i}" for i in range(1, 11)], "required"),
    **dict.fromkeys(["22.2", "22.4", "22.5", "22.6"], "mandatory"),
    "D1.1": "required", "D2.1": "required", "D3.1": "required",
    **dict.fromkeys(["D4.1", "D4.3", "D4.7", "D4.10", "D4.11", "D4.12", "D4.14"], "required"),
    **dict.fromkeys(["D4.2", "D4.4", "D4.5", "D4.6", "D4.8", "D4.9", "D4.13"], "advisory"),
}

CATEGORIES = ("mandatory", "required", "advisory")

#: The stdint.h constant macros, for the analysis only: cppcheck reads no
#: system header, and without them it would take INT64_C(1) for a call.
_STDINT_MACROS = ("#define INT32_C(c) c\n#define UINT32_C(c) c ## U\n"
                  "#define INT64_C(c) c ## LL\n#define UINT64_C(c) c ## ULL\n")

_FINDING = re.compile(r"^(?P<file>.*?):(?P<line>\d+):misra-c2012-(?P<rule>\S+)$")
#: What cppcheck reports when it could not analyse a file: no finding would
#: then mean nothing, so these raise.
_FAILURES = ("syntaxError", "internalError", "preprocessorErrorDirective", "cppcheckError",
             "unknownMacro", "internalAstError", "misra-config")
_DEVIATION = re.compile(r"Rule (\d+\.\d+) \((?:mandatory|required|advisory)\)")


class Finding(NamedTuple):
    """One finding: the header (its file name), the line and the rule."""
    header: str
    line: int
    rule: str

    @property
    def category(self) -> str:
        return category(self.rule)


def category(rule: str) -> str:
    """The category of a rule; a rule the table lacks counts as required."""
    return RULE_CATEGORY.get(rule, "required")


def configurations(header: Path) -> dict[str, list[str]]:
    """``{label: defines}``: the builds of one header that are analysed."""
    stem = header.name.removesuffix(".h")
    macro = stem.rsplit("_", 2 if stem.endswith("_observer_q") else 1)[0].upper()
    if stem.endswith("_observer_q"):
        return {f"wide={w}": [f"-D{macro}_Q_WIDE_MULTIPLY={w}"] for w in (0, 1)}
    return {real: [f"-D{macro}_REAL={real}"] for real in ("float", "double")}


def _cppcheck(units: list[Path], include: Path, defines: list[str], work: Path) -> set:
    proc = subprocess.run(
        ["cppcheck", "--addon=misra", "--std=c99", "--quiet", "--error-exitcode=0",
         "--template={file}:{line}:{id}", f"--cppcheck-build-dir={work}", "-I", str(include),
         *defines, *map(str, units)],
        capture_output=True, text=True, cwd=work, check=False)
    failed = [line for line in proc.stderr.splitlines() if line.rsplit(":", 1)[-1] in _FAILURES]
    if failed or proc.returncode != 0:
        raise RuntimeError("cppcheck could not analyse the headers:\n" + proc.stderr[-2000:])
    found = set()
    for line in proc.stderr.splitlines():
        m = _FINDING.match(line.strip())
        if m and Path(m["file"]).name.endswith(".h"):
            found.add(Finding(Path(m["file"]).name, int(m["line"]), m["rule"]))
    return found


def _unit(header: Path, work: Path) -> Path:
    unit = work / f"tu_{header.stem}.c"
    unit.write_text(f'{_STDINT_MACROS}#include "{header.name}"\n')
    return unit


def analyse(header: Path, defines: list[str]) -> set:
    """The findings in ``header``, included alone in a translation unit."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        return _cppcheck([_unit(header, work)], header.parent, defines, work)


def analyse_project(headers: list[Path], defines: list[str]) -> set:
    """The findings of one translation unit per header, analysed together."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        units = [_unit(h, work) for h in headers]
        return _cppcheck(units, headers[0].parent, defines, work)


def documented_deviations(text: str) -> set:
    """The rules a header's comment lists under "MISRA C:2012 deviations"."""
    start = text.find("MISRA C:2012 deviations")
    end = text.find("*/", start)
    return set() if start < 0 else {m.group(1) for m in _DEVIATION.finditer(text[start:end])}


def undocumented(findings, headers: dict[str, str]) -> list:
    """The required and mandatory findings whose rule the header does not list
    as a deviation; ``headers``: header file name -> its text."""
    listed = {name: documented_deviations(text) for name, text in headers.items()}
    return sorted(f for f in findings if f.category != "advisory"
                  and f.rule not in listed.get(f.header, set()))


def render(topology: Path, out: Path) -> list[Path]:
    """The C headers of a topology, rendered from the templates into ``out``."""
    import rfsea_gen  # here, so that the table and the parsers load without it
    act = rfsea_gen.load(topology)
    act.write(out)
    return sorted((out / act.name).glob("*.h"))


def _by_rule(findings) -> str:
    counts = collections.Counter(f.rule for f in findings)
    key = lambda r: [int(x) if x.isdigit() else -1 for x in re.split(r"[^\d]+", r)]  # noqa: E731
    return " ".join(f"{r}:{counts[r]}" for r in sorted(counts, key=key)) or "-"


def _row(label, findings, headers):
    counts = collections.Counter(f.category for f in findings)
    missing = undocumented(findings, headers)
    cells = [counts[c] for c in CATEGORIES]
    return f"| {label} | {' | '.join(map(str, cells))} | {len(missing)} | {_by_rule(findings)} |"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", nargs="*", type=Path,
                        default=sorted((ROOT / "derive").glob("*.toml")))
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 when a required or mandatory finding is undocumented")
    args = parser.parse_args(argv)
    if shutil.which("cppcheck") is None:
        print("bench/misra.py: cppcheck not found", file=sys.stderr)
        return 2
    print("| header | build | mandatory | required | advisory | undocumented | by rule |")
    print("|---|---|---|---|---|---|---|")
    missing = 0
    with tempfile.TemporaryDirectory() as tmp:
        for topology in args.topology:
            headers = render(topology, Path(tmp))
            texts = {h.name: h.read_text() for h in headers}
            for header in headers:
                for label, defines in configurations(header).items():
                    found = analyse(header, defines)
                    missing += len(undocumented(found, texts))
                    print(_row(f"{header.name} | {label}", found, texts))
            observer = next(h for h in headers if h.name.endswith("_observer.h"))
            for real, defines in configurations(observer).items():
                found = analyse_project(headers, defines)
                missing += len(undocumented(found, texts))
                print(_row(f"{topology.stem}: all headers | {real}", found, texts))
    print(f"\nundocumented required/mandatory findings: {missing}")
    return 1 if (args.strict and missing) else 0


if __name__ == "__main__":
    sys.exit(main())
