"""The example topology files shipped with rfsea-gen, and new files started from them.

The repository's ``derive/*.toml`` are installed as the package data
``rfsea_gen.example_topologies`` (see pyproject.toml) and read here through
importlib.resources, so a wheel and an editable install find the same files.
:func:`scaffold` is the text ``rfsea-gen init`` writes: an example with its
topology name replaced. Nothing is written here (that is :mod:`rfsea_gen.emit`),
and the text is validated by :mod:`rfsea_gen.topology`, like any topology file.

>>> from rfsea_gen import examples
>>> examples.names()                               # doctest: +SKIP
('arm_sea', 'fsea', 'rfsea', 'rfsea_twomass')
>>> text = examples.scaffold("my_sea", examples.default())
"""

from __future__ import annotations

import copy
import functools
import re
from importlib import resources
from importlib.resources.abc import Traversable

from .errors import UsageError
from .topology import identifier_problem, loads

__all__ = ["PACKAGE", "names", "path", "text", "default", "scaffold"]

#: The package whose resources are the example topology files.
PACKAGE = "rfsea_gen.example_topologies"

_TABLE = re.compile(r"\s*\[\s*([A-Za-z0-9_.\s]+?)\s*\]\s*(?:#.*)?\Z")
_NAME_KEY = re.compile(r"(\s*name\s*=\s*)\"[^\"\\]*\"")


def names() -> tuple[str, ...]:
    """The examples' names (their file names without ``.toml``), sorted; empty when
    the package data is not installed (a broken installation)."""
    try:
        root = resources.files(PACKAGE)
    except ModuleNotFoundError:
        return ()
    return tuple(sorted(r.name[:-len(".toml")] for r in root.iterdir()
                        if r.name.endswith(".toml") and r.is_file()))


def path(name: str) -> Traversable:
    """The example ``name`` as an importlib.resources Traversable.

    Raises
    ------
    UsageError
        When there is no example of that name (the message lists them).
    """
    known = _known()
    if name not in known:
        raise UsageError("--from", name, f"no such example (the examples: {', '.join(known)})")
    return resources.files(PACKAGE).joinpath(f"{name}.toml")


def text(name: str) -> str:
    """The text of the example ``name``."""
    return path(name).read_text(encoding="utf-8")


@functools.cache
def default() -> str:
    """The simplest example: the fewest parameters, then coordinates, then references."""
    def size(name):
        t = loads(text(name), f"{name}.toml")
        return len(t.parameters), len(t.coordinates), len(t.references), name
    return min(_known(), key=size)


def _known() -> tuple[str, ...]:
    """:func:`names`, refusing an installation without examples."""
    known = names()
    if not known:
        raise UsageError("--from", "", f"no examples: the package data {PACKAGE} is not "
                         "installed; reinstall rfsea-gen")
    return known


def scaffold(name: str, template: str | None = None) -> str:
    """A new topology file's text: the example ``template`` (default :func:`default`)
    with its ``[topology] name`` replaced by ``name``, under a comment saying where
    it came from. The text is validated and differs from the example in the
    name alone.

    Raises
    ------
    UsageError
        When ``name`` cannot be a topology name (as the topology file rules
        require), or there is no example ``template``.
    """
    problem = identifier_problem(name)
    if problem:
        raise UsageError("init", "NAME", problem)
    template = template or default()
    original = text(template)
    new = _replace_name(original, name, template)
    before, after = loads(original, f"{template}.toml").raw, loads(new, f"{name}.toml").raw
    expected = copy.deepcopy(dict(before))
    expected["topology"]["name"] = name
    if after != expected:  # a bug in the example or here, not the user's
        raise AssertionError(f"renaming the example {template} changed more than its name")
    return (f"# {name}.toml: a topology file for rfsea-gen, started from its example "
            f"{template}\n# (rfsea-gen init {name} --from {template}). Describe your "
            f"actuator below; then\n#   rfsea-gen generate {name}.toml --out generated\n"
            "#\n" + new)


def _replace_name(source: str, name: str, template: str) -> str:
    """``source`` with the string of the ``name`` key of its ``[topology]`` table replaced."""
    lines = source.splitlines(keepends=True)
    table = None
    for k, line in enumerate(lines):
        header = _TABLE.match(line.rstrip("\r\n"))
        if header:
            table = re.sub(r"\s+", "", header[1])
        elif table == "topology":
            m = _NAME_KEY.match(line)
            if m:
                lines[k] = f'{m[1]}"{name}"{line[m.end():]}'
                return "".join(lines)
    raise AssertionError(f"the example {template} writes no name = \"...\" under [topology]")
