"""Fill the templates: the generated files' text, from a template context.

``artefacts`` lists a topology's ``(template, output)`` pairs; ``render``
fills each template from the context of :func:`rfsea_gen.context.context`
and opens each output with its preamble (where it came from, not to be
edited), written once here in the comment syntax of the output's language.
Nothing is written to disk here: that is :mod:`rfsea_gen.emit`.

Notes
-----
The templates are the package data ``rfsea_gen.templates`` (the
repository's ``templates/``, mapped into the package by pyproject.toml) and
are read through importlib.resources, never from a path relative to this
file, so an editable install and a wheel load the same templates and a stray
``templates`` folder elsewhere is never picked up. They import their macros
from ``templates/_util.j2``; sums are printed by
:func:`rfsea_gen.printing.linear_combination`, registered as a template
global. The names the generated code reserves are in
:mod:`rfsea_gen.reserved`, beside this module.
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from pathlib import Path, PurePosixPath

import jinja2

from .printing import linear_combination

__all__ = ["TEMPLATES", "artefacts", "render", "template_names"]

#: The package whose resources are the templates (the repository's templates/).
TEMPLATES = "rfsea_gen.templates"

#: The preamble of each output language, by suffix; the template continues
#: the comment it opens. ``title`` is what a Python template sets.
_PREAMBLES = {
    ".h": ("/* {file}: generated from templates/{template} by {generator}.\n"
           " * Do not edit: change the topology file and run `rfsea-gen generate {source}`.\n"
           " *\n"
           " * {description}\n"
           " * Topology file {source}, sha256 {source_sha256}\n"),
    ".txt": ("# {file}: generated from templates/{template} by {generator}.\n"
             "# Do not edit: change the topology file and run `rfsea-gen generate {source}`.\n"
             "#\n"
             "# {description}\n"
             "# Topology file {source}, sha256 {source_sha256}\n"),
    ".py": ('"""{name} {title}: generated from templates/{template} by {generator}.\n'
            "\n"
            "Do not edit: change the topology file and run `rfsea-gen generate {source}`.\n"
            "\n"
            "{description}\n"
            "Topology file {source}, sha256 {source_sha256}.\n"),
}


def artefacts(name: str, control: bool = True, integer: bool = True) -> list[tuple[str, str]]:
    """``(template, output)`` pairs for one topology, outputs relative to ``generated/``.

    The controller's pair is left out for a topology that has no controller,
    the integer-only header's for one whose integer design is impossible.
    """
    pairs = [("observer.h.j2", f"{name}/{name}_observer.h"),
             ("observer.py.j2", f"{name}/{name}_observer.py")]
    if integer:
        pairs += [("observer_q.h.j2", f"{name}/{name}_observer_q.h")]
    # build manifests: a CMake INTERFACE library and a PlatformIO library
    pairs += [("CMakeLists.txt.j2", f"{name}/CMakeLists.txt"),
              ("library.json.j2", f"{name}/library.json")]
    if control:
        pairs += [("control.h.j2", f"{name}/{name}_control.h"),
                  ("control.py.j2", f"{name}/{name}_control.py")]
    return pairs + [("context.json.j2", f"{name}/{name}_context.json")]


def template_names() -> list[str]:
    """Every template of the package data (``*.j2``), sorted: those :func:`artefacts`
    pairs with an output, and the ``_`` ones they import or include."""
    return sorted(r.name for r in resources.files(TEMPLATES).iterdir() if r.name.endswith(".j2"))


class _ResourceLoader(jinja2.BaseLoader):
    """Templates read from the resources of the package :data:`TEMPLATES`."""

    def get_source(self, environment, template):
        try:
            root = resources.files(TEMPLATES)
        except ModuleNotFoundError:
            raise jinja2.TemplateNotFound(template, f"the package data {TEMPLATES} is not "
                                          f"installed for {Path(__file__).parent}: install "
                                          "rfsea-gen (in its repository: make)") from None
        resource = root.joinpath(*template.split("/"))
        if not resource.is_file():
            raise jinja2.TemplateNotFound(template)
        # a real file name (an editable install, an unpacked wheel) for tracebacks
        filename = str(resource) if isinstance(resource, Path) else None
        return resource.read_text(encoding="utf-8"), filename, lambda: True


@functools.lru_cache(maxsize=None)
def _environment() -> jinja2.Environment:
    """One environment per process: Jinja compiles each template once and caches it
    (the packaged templates do not change while the tool runs)."""
    env = jinja2.Environment(loader=_ResourceLoader(),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True,
                             autoescape=False)
    env.filters["tojson_sorted"] = lambda v: json.dumps(v, indent=1, sort_keys=True)
    env.globals["linear_combination"] = linear_combination
    return env


def _preamble(template: str, output: str, ctx: dict, module) -> str:
    """The opening comment of ``output`` ("" for a language without one)."""
    path = PurePosixPath(output)
    if path.suffix not in _PREAMBLES:
        return ""
    fields = {k: ctx[k] for k in ("name", "generator", "description", "source",
                                  "source_sha256")}
    fields.update(file=path.name, template=template)
    if hasattr(module, "title"):
        fields["title"] = module.title
    try:
        return _PREAMBLES[path.suffix].format_map(fields)
    except KeyError as err:
        raise jinja2.TemplateError(f"templates/{template} sets no {err.args[0]} "
                                   "for its preamble") from None


def render(ctx: dict) -> dict[str, str]:
    """Output path (relative to ``generated/``) -> rendered text."""
    env = _environment()
    out = {}
    for template, output in artefacts(ctx["name"], control="control" in ctx,
                                      integer="q" in ctx):
        try:  # a module, not a string: it also gives what the template sets (its title)
            module = env.get_template(template).make_module({"ctx": ctx})
        except Exception:
            env.handle_exception()  # re-raised with the template's line, as render() does
        out[output] = _preamble(template, output, ctx, module) + str(module)
    return out
