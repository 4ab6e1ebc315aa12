"""Study files: what a design study varies, and how it runs each draw.

A study file (TOML) names the observers' model(s) and the plant, the
relative errors of the plant's parameters, the hardware and design choices
to try, the scenario and the number of Monte Carlo draws::

    [study]
    description = "two-mass against unlumped observers, plant masses +-20 %"
    design = ["../rfsea_twomass.toml", "../rfsea.toml"]   # one or more
    plant = "../rfsea.toml"                               # the truth
    draws = 200
    seed = 2017

    [scenario]                # one of: case, profile (closed loop), log
    case = "paper-2"

    [errors]                  # relative error of plant parameters, per draw
    M_l = { distribution = "uniform", relative = 0.2 }    # U(-0.2, 0.2)
    M_s = { distribution = "normal", relative = 0.05 }    # N(0, 0.05^2)

    [choices]                 # lists: every combination is tried
    q_cutoff_hz = [10.0, 25.0, 50.0]
    sample_time = [5e-4, 1e-3]
    step = { x_s = [1.2e-6, 5e-6] }          # encoder step of a measured coordinate
    counts = { theta_m = [4096, 20000] }     # counts over the sensor's stated range
    parameters = { K_s = [1.0e5, 1.4e5] }    # hardware: observers' model and plant
    random_walk = { F_ext = [1e2, 1e3] }     # noise settings of the design
    input_noise = { tau_m = [1e-9, 1e-8] }

    [output]
    heatmap = ["q_cutoff_hz", "sample_time"]  # two choices (default: the first two)

Paths are relative to the study file. Scenarios:

``case = NAME``
    An open-loop case of :data:`rfsea_gen.simulate.CASES`.
``profile = NAME`` (or ``FILE.csv``), ``mode = MODE``
    The closed-loop axis of :mod:`rfsea_gen.stage` under a control mode of
    :data:`rfsea_gen.control.BASE_MODES` or ``impedance-NAME`` of the
    observers' topology (default ``open``), with the controller designed on
    each observers' model (an unknown mode is refused with the draws).
``log = FILE.csv``, ``force = COLUMN``
    The known inputs of a recorded log (its columns named after the
    plant's known inputs, missing ones zero) drive the plant, and the log's
    ``force`` column (optional; zero without it) is the external force,
    linear between samples. The log fixes the sample time.

:func:`read_study` validates all of it before any draw runs: every error is
a :class:`~rfsea_gen.errors.StudyError` naming the file and the key.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RfseaError, StudyError
from ..topology import Topology
from ..topology import load as load_topology

__all__ = ["Distribution", "Choice", "Scenario", "Study", "read_study", "shipped_study",
           "SHIPPED_STUDIES", "CHOICE_GROUPS",
           "CHOICE_SCALARS", "DISTRIBUTIONS", "MAX_RUNS", "MAX_STUDY_BYTES"]

#: The largest study file read, in bytes.
MAX_STUDY_BYTES = 1_000_000
#: The most runs (draws times combinations of choices times designs) of a study.
MAX_RUNS = 2_000_000
#: Distributions of a relative error: name -> what ``relative`` is.
DISTRIBUTIONS = {"uniform": "the half-width", "normal": "the standard deviation"}
#: Choices that are one number each.
CHOICE_SCALARS = ("sample_time", "q_cutoff_hz", "q_order")
#: Choices that are one number per named coordinate, input or parameter.
CHOICE_GROUPS = ("step", "counts", "random_walk", "input_noise", "parameters")


@dataclass(frozen=True)
class Distribution:
    """The relative error of one plant parameter: ``value = nominal * (1 + e)``."""

    parameter: str
    kind: str
    relative: float

    def sample(self, rng: np.random.Generator) -> float:
        if self.kind == "uniform":
            return float(rng.uniform(-self.relative, self.relative))
        return float(rng.normal(0.0, self.relative))


@dataclass(frozen=True)
class Choice:
    """One hardware or design choice: a dotted ``key`` and the values to try."""

    key: str
    values: tuple


@dataclass(frozen=True, eq=False)
class Scenario:
    """What drives the plant: a paper ``case``, a closed-loop ``profile`` in a
    control ``mode``, or a recorded ``log`` (its samples in ``t``,
    ``inputs`` by name and ``force``)."""

    kind: str
    name: str
    mode: str = "open"
    t: np.ndarray | None = None
    inputs: dict | None = None
    force: np.ndarray | None = None

    @property
    def sample_time(self) -> float | None:
        """The log's sample time (None for the other scenarios)."""
        return None if self.t is None else float(self.t[1] - self.t[0])


@dataclass(frozen=True, eq=False)
class Study:
    """A validated study file."""

    path: str
    name: str
    description: str
    designs: tuple          # Topology of each observers' model
    plant: Topology
    draws: int
    seed: int
    errors: tuple           # Distribution of each varied plant parameter
    choices: tuple          # Choice of each varied setting
    scenario: Scenario
    heatmap: tuple          # two choice keys, or ()

    @property
    def combinations(self) -> list[dict]:
        """Every combination of the choices, as ``{key: value}`` (one empty one
        without choices), in the file's order."""
        keys = [c.key for c in self.choices]
        return [dict(zip(keys, values))
                for values in itertools.product(*(c.values for c in self.choices))]

    @property
    def runs(self) -> int:
        return self.draws * len(self.designs) * len(self.combinations)


#: The package folder of the shipped studies (beside the example topologies).
SHIPPED_STUDIES = ("rfsea_gen.example_topologies", "studies")


def shipped_study(name: str) -> Path | None:
    """The file of the shipped study ``name`` (``unlumped``), or None."""
    from importlib import resources

    try:
        folder = resources.files(SHIPPED_STUDIES[0]).joinpath(SHIPPED_STUDIES[1])
    except ModuleNotFoundError:
        return None
    candidate = folder.joinpath(f"{name}.toml")
    return Path(str(candidate)) if name.isidentifier() and candidate.is_file() else None


def read_study(path: str | Path) -> Study:
    """Read and validate a study file (see the module docstring).

    Raises
    ------
    StudyError
        Naming the file and the key; errors of the topologies it names are
        reported at those files.
    """
    from ..logs import read_data_text

    path = Path(path)
    try:
        text = read_data_text(path, MAX_STUDY_BYTES)
    except RfseaError as err:
        raise StudyError(path, err.key, err.message) from None
    try:
        raw = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as err:
        raise StudyError(path, "", f"not a valid TOML file ({str(err).splitlines()[0]})") \
            from None
    return _Reader(path, raw).study()


class _Reader:
    """Validation of one study file's tables."""

    def __init__(self, path: Path, raw: dict):
        self.path, self.raw = path, raw

    def fail(self, key: str, message: str):
        raise StudyError(self.path, key, message)

    def table(self, key: str, required: bool = True) -> dict:
        value = self.raw.get(key)
        if value is None and not required:
            return {}
        if not isinstance(value, dict):
            self.fail(key, "missing table" if value is None else "must be a table")
        return value

    def keys(self, table: dict, where: str, allowed) -> None:
        for key in table:
            if key not in allowed:
                self.fail(f"{where}.{key}" if where else key,
                          f"unknown key (one of {', '.join(sorted(allowed))})")

    def number(self, value, key: str, integer: bool = False) -> float:
        kinds = (int,) if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kinds) \
                or not math.isfinite(value):
            self.fail(key, "must be " + ("an integer" if integer else "a finite number"))
        return value

    def topology(self, value, key: str) -> Topology:
        if not isinstance(value, str) or not value:
            self.fail(key, "must be the path of a topology file")
        return load_topology(self.path.parent / value)

    # ------------------------------------------------------------------ sections

    def study(self) -> Study:
        self.keys(self.raw, "", {"study", "scenario", "errors", "choices", "output"})
        head = self.table("study")
        self.keys(head, "study", {"name", "description", "design", "plant", "draws", "seed"})
        designs = head.get("design")
        designs = [designs] if isinstance(designs, str) else designs
        if not isinstance(designs, list) or not designs:
            self.fail("study.design", "must be a topology file or a list of them")
        design_tops = tuple(self.topology(d, f"study.design[{i}]")
                            for i, d in enumerate(designs))
        if len({t.name for t in design_tops}) < len(design_tops):
            self.fail("study.design", "names the same topology twice")
        plant = self.topology(head.get("plant", designs[0]), "study.plant")
        draws = self.number(head.get("draws", 1), "study.draws", integer=True)
        seed = self.number(head.get("seed", 0), "study.seed", integer=True)
        if draws < 1:
            self.fail("study.draws", f"must be at least 1 (got {draws})")
        if seed < 0:
            self.fail("study.seed", f"must not be negative (got {seed})")
        scenario = self.scenario(plant)
        errors = self.errors(plant)
        choices = self.choices(design_tops, plant, scenario)
        study = Study(path=str(self.path), name=self.text(head, "name", self.path.stem),
                      description=self.text(head, "description", ""), designs=design_tops,
                      plant=plant, draws=draws, seed=seed, errors=errors, choices=choices,
                      scenario=scenario, heatmap=self.heatmap(choices))
        if study.runs > MAX_RUNS:
            self.fail("study.draws", f"{study.runs} runs (draws x designs x combinations of "
                                     f"choices) is more than {MAX_RUNS}")
        return study

    def text(self, table, key, default):
        value = table.get(key, default)
        if not isinstance(value, str) or not value.isprintable() or len(value) > 500:
            self.fail(f"study.{key}", "must be one line of printable text")
        return value

    def scenario(self, plant: Topology) -> Scenario:
        from ..control import BASE_MODES
        from ..profiles import PROFILES
        from ..simulate import CASES

        table = self.table("scenario")
        kinds = [k for k in ("case", "profile", "log") if k in table]
        if len(kinds) != 1:
            self.fail("scenario", "needs exactly one of case, profile or log")
        kind = kinds[0]
        allowed = {"case": {"case"}, "profile": {"profile", "mode"},
                   "log": {"log", "force"}}[kind]
        self.keys(table, "scenario", allowed)
        name = table[kind]
        if not isinstance(name, str) or not name:
            self.fail(f"scenario.{kind}", "must be a name or a file")
        if kind == "case":
            if name not in CASES:
                self.fail("scenario.case", f"unknown case {name!r} (one of {', '.join(CASES)})")
            return Scenario("case", name)
        if kind == "profile":
            if not name.lower().endswith(".csv") and name not in PROFILES:
                self.fail("scenario.profile", f"unknown profile {name!r} (one of "
                                              f"{', '.join(PROFILES)} or a FILE.csv)")
            if name.lower().endswith(".csv"):
                name = str(self.path.parent / name)
            mode = table.get("mode", "open")
            if not isinstance(mode, str) or (mode not in BASE_MODES
                                             and not mode.startswith("impedance-")):
                self.fail("scenario.mode", f"unknown control mode {mode!r} (one of "
                                           f"{', '.join(BASE_MODES)} or impedance-NAME)")
            return Scenario("profile", name, mode=mode)
        return self.log(table, plant)

    def log(self, table, plant: Topology) -> Scenario:
        from ..logs import read_log

        force = table.get("force")
        if force is not None and not isinstance(force, str):
            self.fail("scenario.force", "must be the name of a column of the log")
        path = self.path.parent / table["log"]
        log = read_log(path, needed=[force] if force else ())
        if len(log.t) < 3:
            self.fail("scenario.log", "the log needs at least 3 samples")
        known = [u.name for u in plant.inputs if not u.estimated]
        inputs = {}
        for name in known:
            if name in log.columns:
                inputs[name] = np.nan_to_num(log.columns[name], nan=0.0)
        if not inputs and known:
            self.fail("scenario.log", f"the log has no column of the plant's known inputs "
                                      f"({', '.join(known)})")
        values = None if force is None else np.asarray(log.columns[force], float)
        if values is not None and not np.all(np.isfinite(values)):
            self.fail("scenario.force", f"column {force} has missing or non-finite samples")
        return Scenario("log", Path(path).name, t=np.asarray(log.t, float), inputs=inputs,
                        force=values)

    def errors(self, plant: Topology) -> tuple:
        table = self.table("errors", required=False)
        names = [p.name for p in plant.parameters]
        out = []
        for name, spec in table.items():
            key = f"errors.{name}"
            if name not in names:
                self.fail(key, f"the plant {plant.name} has no parameter {name}")
            if not isinstance(spec, dict):
                self.fail(key, "must be a table { distribution = ..., relative = ... }")
            self.keys(spec, key, {"distribution", "relative"})
            kind = spec.get("distribution", "uniform")
            if kind not in DISTRIBUTIONS:
                self.fail(f"{key}.distribution", f"unknown distribution {kind!r} (one of "
                                                 f"{', '.join(DISTRIBUTIONS)})")
            relative = self.number(spec.get("relative"), f"{key}.relative")
            if not 0 <= relative <= 10:
                self.fail(f"{key}.relative", f"must be from 0 to 10 (got {relative:g})")
            out.append(Distribution(name, kind, float(relative)))
        return tuple(out)

    def choices(self, designs, plant: Topology, scenario: Scenario) -> tuple:
        table = self.table("choices", required=False)
        self.keys(table, "choices", set(CHOICE_SCALARS) | set(CHOICE_GROUPS))
        out = []
        for key, values in table.items():
            if key in CHOICE_GROUPS:
                if not isinstance(values, dict) or not values:
                    self.fail(f"choices.{key}", "must be a table of name = [values]")
                for name, listed in values.items():
                    self.check_target(key, name, designs, plant)
                    out.append(Choice(f"{key}.{name}", self.values(listed, f"{key}.{name}")))
            else:
                out.append(Choice(key, self.values(values, key)))
        for choice in out:
            self.check_values(choice, scenario)
        return tuple(out)

    def values(self, listed, key) -> tuple:
        where = f"choices.{key}"
        if not isinstance(listed, list) or not listed:
            self.fail(where, "must be a non-empty list of values to try")
        if len(listed) > 1000:
            self.fail(where, "more than 1000 values")
        integer = key == "q_order" or key.startswith("counts.")
        values = tuple(self.number(v, where, integer=integer) for v in listed)
        if len(set(values)) < len(values):
            self.fail(where, "lists a value twice")
        return values

    def check_target(self, group, name, designs, plant):
        key = f"choices.{group}.{name}"
        if group in ("step", "counts"):
            for top in designs:
                if name not in top.measured:
                    self.fail(key, f"{top.name} does not measure {name}")
                if group == "counts":
                    sensor = ((top.raw.get("observer") or {}).get("sensors") or {}).get(name)
                    if not isinstance(sensor, dict) or "range" not in sensor:
                        self.fail(key, f"{top.name} states no sensor range for {name} "
                                       "(observer.sensors): give step instead")
        elif group in ("random_walk", "input_noise"):
            estimated = group == "random_walk"
            for top in designs:
                if name not in [u.name for u in top.inputs if u.estimated == estimated]:
                    kind = "estimated" if estimated else "known"
                    self.fail(key, f"{top.name} has no {kind} input {name}")
        else:
            owners = [t for t in (*designs, plant) if name in [p.name for p in t.parameters]]
            if not owners:
                self.fail(key, f"no parameter {name} in the observers' models or the plant")

    def check_values(self, choice: Choice, scenario: Scenario):
        key = f"choices.{choice.key}"
        group = choice.key.split(".")[0]
        for v in choice.values:
            if group in ("sample_time", "q_cutoff_hz", "step", "counts") and v <= 0:
                self.fail(key, f"values must be positive (got {v:g})")
            if group in ("random_walk", "input_noise") and v < 0:
                self.fail(key, f"values must not be negative (got {v:g})")
            if group == "sample_time" and not 1e-7 <= v <= 10.0:
                self.fail(key, f"{v:g} s is outside 1e-7 s to 10 s")
            if group == "q_order" and not 1 <= v <= 8:
                self.fail(key, f"must be from 1 to 8 (got {v})")
        if group == "sample_time" and scenario.kind == "log":
            self.fail(key, "a log scenario fixes the sample time: it cannot be a choice")

    def heatmap(self, choices) -> tuple:
        table = self.table("output", required=False)
        self.keys(table, "output", {"heatmap"})
        keys = [c.key for c in choices if len(c.values) > 1]
        if "heatmap" not in table:
            return tuple(keys[:2]) if len(keys) >= 2 else ()
        pair = table["heatmap"]
        if not (isinstance(pair, list) and len(pair) == 2 and len(set(map(str, pair))) == 2):
            self.fail("output.heatmap", "must be two different choices")
        for k in pair:
            if k not in keys:
                self.fail("output.heatmap", f"{k!r} is not a choice with several values")
        return tuple(pair)
