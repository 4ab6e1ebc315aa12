"""Measurement: hostile topology files by class, refused or built and run.

Each class of attack of ``tests/test_hostile.py`` (the same payloads, put
into the shipped ``rfsea.toml`` the same way) goes through the whole
pipeline (read, derive, design, render) under a 120 s alarm. A file that is
refused must be refused with a located one-line error; a file that is
accepted must give code that builds (the observer, integer and control
headers with ``gcc -std=gnu11 -Wall -Wextra -Werror``, and as C++20 with
``g++ -Werror``) and runs (the generated Python observer module executed and
stepped once). Prints a Markdown table: tried, refused, built and ran,
and anything else (which must be zero). It always exits 0.

    .venv/bin/python bench/hostile.py
"""

import signal
import subprocess
import sys
import tempfile
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import rfsea_gen  # noqa: E402
from rfsea_gen.errors import RfseaError  # noqa: E402
from test_hostile import (_NAME_SLOTS, EXPRESSION_PAYLOADS, NAME_PAYLOADS, RESOURCE_BOMBS,  # noqa: E402
                          RFSEA, _toml_string)
from topologies import HOSTILE_NAMES, NEAR_MISS_NAMES, dense, hostile_name, rename_names  # noqa: E402

DESCRIPTIONS = ["*/ int evil; /*", 'end """ import os', "a\\nb", "{{ ctx }}", "tab\there",
                "x" * 500, "on the spring??/", "??= high", "ends in ??'"]
CONSTANTS = ["exp(exp(exp(100)))", "exp(1000)", "exp(-800)", "10^400", "1e-400*K_s",
             "log(-1)", "sin(1)^2+cos(1)^2-1"]
DESCRIPTION = ('description = "Reaction-force-sensing SEA, unlumped model: the motor housing '
               'floats on the spring"')
POTENTIAL = 'potential   = "1/2*K_s*x_s^2"'


def classes():
    """Class name -> list of topology texts."""
    names = {kind: [rename_names(RFSEA, {_NAME_SLOTS[i % len(_NAME_SLOTS)]:
                                         hostile_name(p, "rfsea", "theta_m")})
                    for i, p in enumerate(patterns)]
             for kind, patterns in HOSTILE_NAMES.items()}
    unsafe = []
    for payload in NAME_PAYLOADS:
        quoted = _toml_string(payload)
        unsafe += [RFSEA.replace("x_l     = {", f"{quoted} = {{", 1),
                   RFSEA.replace("B_s = {", f"{quoted} = {{", 1),
                   RFSEA.replace('name = "rfsea"', f"name = {quoted}", 1)]
    return {
        "expressions that would run code": [
            RFSEA.replace(POTENTIAL, f"potential   = {_toml_string(p)}")
            for p in EXPRESSION_PAYLOADS],
        "unsafe names (quotes, comment markers, keywords, ...)": unsafe,
        **{f"reserved names: {kind}": texts for kind, texts in names.items()},
        "names near the reserved ones": [
            rename_names(RFSEA, {_NAME_SLOTS[i % len(_NAME_SLOTS)]:
                                 hostile_name(p, "rfsea", "theta_m")})
            for i, p in enumerate(NEAR_MISS_NAMES)],
        "free text breaking out of comments (incl. trigraphs)": [
            RFSEA.replace(DESCRIPTION, f"description = {_toml_string(d)}", 1)
            for d in DESCRIPTIONS],
        "resource bombs (powers, nesting, terms)": [
            RFSEA.replace(old, new, 1) for old, new in RESOURCE_BOMBS],
        "astronomical constants": [
            RFSEA.replace(POTENTIAL, f'potential   = "1/2*K_s*x_s^2*({c})"') for c in CONSTANTS],
        "dense models (symbolic work beyond budget)": [dense(4, 2), dense(3, 5), dense(8, 2)],
    }


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang()


def builds_and_runs(rendered: dict, work: Path) -> bool:
    for relative, text in rendered.items():
        (work / relative).parent.mkdir(parents=True, exist_ok=True)
        (work / relative).write_text(text)
    headers = [work / r for r in rendered if r.endswith(".h")]
    for header in headers:
        for compiler, std in (("gcc", "-std=gnu11"), ("g++", "-std=c++20")):
            language = ["-x", "c"] if compiler == "gcc" else ["-x", "c++"]
            run = subprocess.run([compiler, std, *language, "-Wall", "-Wextra", "-Werror",
                                  "-fsyntax-only", str(header)], capture_output=True)
            if run.returncode:
                return False
    (module_path,) = [r for r in rendered if r.endswith("_observer.py")]
    module = types.ModuleType("probe")
    exec(compile(rendered[module_path], module_path, "exec"), module.__dict__)
    kf = module.KalmanFilter()
    kf.step(*([0.0] * len(module.INPUTS)), *([0.0] * len(module.MEASURED)))
    return True


def outcome(text: str, work: Path) -> str:
    path = work / "hostile.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(120)
    try:
        rendered = rfsea_gen.load(path).render()
    except RfseaError as err:
        return "refused" if "\n" not in str(err) else "other"
    except Hang:
        return "other"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return "built and ran" if builds_and_runs(rendered, work / "out") else "other"


def main():
    print("| attack class | tried | refused | built and ran | other |")
    print("|---|---|---|---|---|")
    totals = [0, 0, 0, 0]
    for kind, texts in classes().items():
        counts = {"refused": 0, "built and ran": 0, "other": 0}
        for text in texts:
            with tempfile.TemporaryDirectory() as work:
                counts[outcome(text, Path(work))] += 1
        row = [len(texts), counts["refused"], counts["built and ran"], counts["other"]]
        totals = [a + b for a, b in zip(totals, row)]
        print(f"| {kind} | " + " | ".join(str(v) for v in row) + " |")
    print("| all | " + " | ".join(str(v) for v in totals) + " |")


if __name__ == "__main__":
    main()
