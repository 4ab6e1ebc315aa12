"""bench/percall.py: the per-call benchmark measures the filters it claims to.

* its chain topology is a valid topology file for any number of masses;
* (slow) its wrappers, built as separate translation units and called through
  volatile function pointers, run the generated KF and EFO steps and CasADi's
  of the same filters: the sums of the estimates agree to float rounding; a
  baseline tree's wrappers build and run beside them.

Missing compilers skip the slow test, or fail it under
``RFSEA_REQUIRE_TOOLCHAINS=1``.
"""

import importlib.util
import sys
from types import SimpleNamespace

import pytest

from harness import GENERATED, ROOT, SHIPPED, compiler

_spec = importlib.util.spec_from_file_location("bench_percall", ROOT / "bench" / "percall.py")
percall = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = percall   # its dataclasses look their module up there
_spec.loader.exec_module(percall)


@pytest.mark.parametrize("masses", [2, 3])
def test_chain_topology_loads(masses, tmp_path):
    import rfsea_gen

    path = tmp_path / f"chain{masses}.toml"
    path.write_text(percall.chain_topology(masses))
    actuator = rfsea_gen.load(path)
    assert list(actuator.observers.model.outputs) == [f"x{i}" for i in range(1, masses + 1)]


@pytest.mark.slow
@pytest.mark.parametrize("real", ["float", "double"])
@pytest.mark.parametrize("name", SHIPPED)
def test_wrappers_run_the_same_filters(name, real, tmp_path):
    cc = str(compiler("c"))
    args = SimpleNamespace(real=real, steps=4096, repeats=2, runs=1, levels=[("-O2",)],
                           baseline=GENERATED)
    subject, = percall.subjects([name], GENERATED, False, tmp_path)
    (row,) = percall.measure_subject(subject, tmp_path, cc, args)
    assert len(row) == 9, row          # built and ran, with the baseline's two wrappers
    _, level, kf, kf_ref, efo, efo_ref, agree, kf_base, efo_base = row
    assert level == "-O2" and min(kf, kf_ref, efo, efo_ref, kf_base, efo_base) > 0
    # 4096 steps over a 1024-row table: rounding only (float 2e-6 measured)
    assert agree < (1e-4 if real == "float" else 1e-9), row
