"""The words the generated controller's comments use: units and where the
impedance targets come from, all from the topology file (nothing assumes the
paper's N and m)."""

from __future__ import annotations

from ..units import UnitError, parse_unit
from .design import Signals

__all__ = ["header_text"]

_COUNTS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven",
           8: "eight", 9: "nine", 10: "ten"}
_KINDS = {"N*m": "a torque", "N": "a force"}


def _words(unit: str) -> str:
    """A unit as the comments write it: ``N*m*s/rad`` -> ``N m s/rad``."""
    return unit.replace("*", " ")


def _kind(unit: str) -> str:
    """``a torque`` or ``a force`` by the unit's dimension, else ``the command``."""
    try:
        dim = parse_unit(unit)
    except UnitError:
        return "the command"
    return next((k for u, k in _KINDS.items() if parse_unit(u) == dim), "the command")


def _per(numerator: str, denominator: str) -> str:
    compound = any(c in denominator for c in " */")
    return f"{numerator}/({denominator})" if compound else f"{numerator}/{denominator}"


def header_text(ctl: Signals) -> dict:
    """The controller's labels for the templates, as text.

    ``force``, ``load``, ``command``: the units of the controlled force (the
    estimated input), the load coordinate and the command; ``kn``: the
    nominal gain's (force per command); ``command_kind``: ``a torque``,
    ``a force`` or ``the command``; ``targets``: the impedance targets' units
    (``M_g kg, B_g N s/m, K_g N/m``); ``heading`` and ``stable``: where the
    targets come from (the file's ``[control] source``, the file, or the
    defaults scaled from the plant); ``example``: the first target's name.
    """
    u = ctl.units
    if ctl.scaled:
        whose, heading = "the default", "The default impedances, scaled from the plant"
    else:
        whose = ctl.source or "the topology file's"
        heading = f"{whose[:1].upper()}{whose[1:]} impedances"
    n = len(ctl.impedances)
    stable = f"{whose} {_COUNTS.get(n, str(n))} {'is' if n == 1 else 'are'} stable"
    return {
        "force": _words(u.force), "load": _words(u.load), "command": _words(u.command),
        "kn": _per(_words(u.force), _words(u.command)), "command_kind": _kind(u.command),
        "targets": (f"M_g {_words(u.mass)}, B_g {_words(u.damping)}, "
                    f"K_g {_words(u.stiffness)}"),
        "heading": heading, "stable": stable,
        "example": ctl.impedances[0].name if ctl.impedances else "",
    }
