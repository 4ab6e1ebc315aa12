"""The package as a new user gets it, outside the repository.

The sdist is built from a copy of the repository, and the wheel from the
unpacked sdist (as ``python -m build`` does), both without build isolation
(setuptools >= 77 comes with the test extra). The wheel is installed with
``--no-deps --no-index`` into a fresh venv under ``tmp_path``; the
dependencies come from this test environment through ``PYTHONPATH``, whose
``.pth`` files (the repository's editable install among them) are not
processed, so ``rfsea_gen`` is imported from the fresh venv alone. There,
from a directory outside the repository: ``init``, ``generate``,
``simulate``, ``report`` and ``python -m rfsea_gen``.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import sysconfig
import tarfile
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

import rfsea_gen

from harness import DERIVE, GENERATED, ROOT, SHIPPED, run

pytestmark = pytest.mark.slow

#: What the repository holds besides the sdist's files (caches, builds, the venv).
_NOT_SOURCE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info",
                                     "__pycache__", "*.py[cod]", ".pytest_cache",
                                     ".hypothesis")


def _files(directory: Path, pattern="*") -> list[str]:
    """Paths under ``directory`` matching ``pattern``, relative, as sdist/wheel entries."""
    return sorted(p.relative_to(directory).as_posix() for p in directory.rglob(pattern)
                  if p.is_file() and "__pycache__" not in p.parts)


def _build(command, cwd):
    """Run a build step of this environment's Python in ``cwd``."""
    return run([sys.executable, *command], cwd=cwd)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``(sdist, wheel)``: the sdist of a copy of the repository, the wheel of the sdist."""
    if int(metadata.version("setuptools").split(".")[0]) < 77:
        pytest.fail("the build needs setuptools >= 77, which the test extra installs "
                    "(pip install -e '.[test]')")
    tmp = tmp_path_factory.mktemp("build")
    src, dist = tmp / "src", tmp / "dist"
    shutil.copytree(ROOT, src, ignore=_NOT_SOURCE)
    _build(["-c", "import sys; from setuptools import build_meta as b; "
                  "b.build_sdist(sys.argv[1])", dist], cwd=src)
    (sdist,) = dist.glob("*.tar.gz")
    with tarfile.open(sdist) as tar:
        safe = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}  # 3.11.4+
        tar.extractall(tmp / "unpacked", **safe)
    (unpacked,) = (tmp / "unpacked").iterdir()
    _build(["-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
            "--no-index", "-w", dist, unpacked], cwd=tmp)
    (wheel,) = dist.glob("*.whl")
    return sdist, wheel


def test_the_wheel_carries_the_package_templates_and_examples(built):
    _, wheel = built
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta = z.read(f"rfsea_gen-{rfsea_gen.__version__}.dist-info/METADATA").decode()
    expected = ({f"rfsea_gen/{f}" for f in _files(ROOT / "rfsea_gen", "*.py")}
                | {f"rfsea_gen/templates/{f}" for f in _files(ROOT / "templates")}
                | {f"rfsea_gen/example_topologies/{n}.toml" for n in SHIPPED}
                | {f"rfsea_gen/example_topologies/studies/{f}"
                   for f in _files(DERIVE / "studies")})
    assert expected <= names, sorted(expected - names)
    # nothing outside the package: no site-packages/templates, no tests
    assert {n.split("/")[0] for n in names} == {"rfsea_gen", wheel.name.split("-py3")[0]
                                                + ".dist-info"}
    assert "Requires-Python: >=3.11" in meta.splitlines()
    assert f"Version: {rfsea_gen.__version__}" in meta.splitlines()


def test_the_sdist_carries_its_own_tests(built):
    sdist, _ = built
    with tarfile.open(sdist) as tar:
        names = {m.name.split("/", 1)[1] for m in tar.getmembers() if m.isfile()}
    expected = ({"Makefile", "LICENSE", "README.md", "MANIFEST.in", "pyproject.toml"}
                | {f"tests/{f}" for f in _files(ROOT / "tests", "*.py")}
                | {f"derive/{f}" for f in _files(DERIVE)}
                | {f"templates/{f}" for f in _files(ROOT / "templates")}
                | {f"generated/{f}" for f in _files(GENERATED)}
                | {f"bench/{f}" for f in _files(ROOT / "bench", "*.py")})
    assert expected <= names, sorted(expected - names)
    assert not [n for n in names if "__pycache__" in n or n.endswith((".pyc", ".tmp"))]


@pytest.fixture(scope="module")
def venv(built, tmp_path_factory):
    """A fresh venv outside the repository with the wheel installed (and no pip)."""
    _, wheel = built
    home = tmp_path_factory.mktemp("venv") / "venv"
    run([sys.executable, "-m", "venv", "--without-pip", home])
    python = home / "bin" / "python"
    run([sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-deps",
         "--no-index", wheel])
    return home


def _environment(home):
    """The dependencies from this test environment, the package from the fresh venv."""
    paths = sysconfig.get_paths()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env.update(PYTHONPATH=os.pathsep.join(dict.fromkeys([paths["purelib"], paths["platlib"]])),
               PYTHONNOUSERSITE="1", MPLBACKEND="Agg", VIRTUAL_ENV=str(home),
               PATH=f"{home / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    return env


def test_the_installed_package_works_outside_the_repository(venv, tmp_path):
    env = _environment(venv)
    work = tmp_path / "project"
    work.mkdir()

    def rfsea_gen_cmd(*argv):
        return run([venv / "bin" / "rfsea-gen", *argv], cwd=work, env=env)

    # imported from the fresh venv, and the repository's editable finder is not active
    probe = run([venv / "bin" / "python", "-c",
                 "import json, sys, importlib.resources as r, rfsea_gen\n"
                 "print(json.dumps({'file': rfsea_gen.__file__, 'finders': "
                 "[getattr(f, '__name__', type(f).__name__) for f in sys.meta_path], "
                 "'modules': [m for m in sys.modules if 'editable' in m], "
                 "'templates': str(r.files('rfsea_gen.templates'))}))"],
                cwd=work, env=env)
    found = json.loads(probe.stdout)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(venv),
                                                    "platbase": str(venv)}))
    assert Path(found["file"]).is_relative_to(site), found
    assert Path(found["templates"]).is_relative_to(site), found
    assert not [f for f in found["finders"] if "Editable" in f], found
    assert found["modules"] == [], found
    # a stray templates folder in site-packages is never picked up
    (site / "templates").mkdir()
    (site / "templates" / "observer.h.j2").write_text("STRAY TEMPLATE\n")

    assert rfsea_gen_cmd("init", "my_sea").stdout == "my_sea.toml\n"
    rfsea_gen_cmd("generate", "my_sea.toml", "--out", "firmware/generated")
    out = work / "firmware" / "generated"
    written = {p.relative_to(out).as_posix(): p.read_text() for p in out.rglob("*")
               if p.is_file()}
    assert written == rfsea_gen.load(work / "my_sea.toml").render()  # the repository's templates
    assert "run `rfsea-gen generate my_sea.toml`" in written["my_sea/my_sea_observer.h"]

    sim = json.loads(rfsea_gen_cmd("simulate", "my_sea.toml", "--json").stdout)
    assert sim["observer"] == "my_sea" and sim["cases"]
    rfsea_gen_cmd("report", "my_sea.toml", "--out", "report")
    assert (work / "report" / "report.html").stat().st_size > 0
    # a study of the user's own topology, on two local processes
    (work / "my_study.toml").write_text(
        '[study]\ndesign = "my_sea.toml"\ndraws = 4\n[scenario]\ncase = "paper-1"\n'
        '[choices]\nq_cutoff_hz = [10.0, 20.0]\n')
    summary = json.loads(rfsea_gen_cmd("study", "my_study.toml", "--workers", "2",
                                       "--json").stdout)
    assert summary["runs"] == 8 and summary["designs"]["my_sea"]["ok"] == 8
    assert (work / "my_study_study" / "my_study.csv").is_file()
    shipped = run([venv / "bin" / "python", "-c", "from rfsea_gen.study import read_study, "
                   "shipped_study; print(read_study(shipped_study('unlumped')).plant.name)"],
                  cwd=work, env=env)
    assert shipped.stdout.strip() == "rfsea"
    version = run([venv / "bin" / "python", "-m", "rfsea_gen", "--version"], cwd=work, env=env)
    assert version.stdout.strip() == f"rfsea-gen {rfsea_gen.__version__}"
