"""Fixtures: the shipped topologies through the pipeline, loaded once per session.

Helpers and path constants live in ``harness.py``; test modules import them
from there. Every shipped topology is loaded once (``shipped_actuator``), and
the :class:`rfsea_gen.Actuator` caches its model and observers, so no test
designs the same observers twice.
"""

import pytest

import rfsea_gen

from harness import DERIVE, FRESH, SHIPPED, case2_columns


@pytest.fixture(scope="session")
def shipped_actuator():
    """``get(name)``: the shipped topology ``name`` through the pipeline, loaded once."""
    loaded = {}

    def get(name):
        if name not in loaded:
            loaded[name] = rfsea_gen.load(DERIVE / f"{name}.toml")
        return loaded[name]
    return get


@pytest.fixture(scope="session")
def fresh_actuator():
    """``get(name)``: a topology of tests/data/topologies through the pipeline, once."""
    loaded = {}

    def get(name):
        if name not in loaded:
            loaded[name] = rfsea_gen.load(FRESH / f"{name}.toml")
        return loaded[name]
    return get


@pytest.fixture(params=SHIPPED)
def shipped(request, shipped_actuator):
    """Each shipped topology's :class:`~rfsea_gen.Actuator`."""
    return shipped_actuator(request.param)


@pytest.fixture(scope="session")
def rfsea(shipped_actuator):
    """The derivation of derive/rfsea.toml (the unlumped RFSEA)."""
    return shipped_actuator("rfsea").derivation


@pytest.fixture(scope="session")
def twomass(shipped_actuator):
    """The derivation of derive/rfsea_twomass.toml (the paper's two-mass model)."""
    return shipped_actuator("rfsea_twomass").derivation


@pytest.fixture(scope="session")
def case2(shipped_actuator):
    """``get(name)``: the columns [inputs..., measured...] of the paper's Case 2 on
    the shipped topology ``name`` (:func:`harness.case2_columns`), simulated
    once; read-only (copy before changing)."""
    runs = {}

    def get(name):
        if name not in runs:
            columns = case2_columns(shipped_actuator(name))
            columns.flags.writeable = False
            runs[name] = columns
        return runs[name]
    return get



@pytest.fixture(scope="session")
def shipped_derivation(shipped_actuator):
    """``get(name)``: the derivation of the shipped topology ``name``."""
    return lambda name: shipped_actuator(name).derivation


@pytest.fixture(scope="session")
def control_setup(shipped_actuator):
    """``get(name)``: ``(model, observers, controller)`` of a shipped topology."""
    def get(name="rfsea"):
        act = shipped_actuator(name)
        return act.model, act.observers, act.controller
    return get


@pytest.fixture(scope="session")
def simulated(shipped_actuator):
    """``get(observer, case, plant)``: the paper's study with the observers of one shipped
    topology on the plant of another, run once per combination."""
    from rfsea_gen.simulate import CASES, simulate

    results = {}

    def get(observer, case, plant="rfsea"):
        key = (observer, case, plant)
        if key not in results:
            results[key] = simulate(shipped_actuator(observer).observers,
                                    shipped_actuator(plant).model, CASES[case])
        return results[key]
    return get
