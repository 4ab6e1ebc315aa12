"""A study's figures: error distributions, sensitivities, and a heatmap of two choices.

Each function returns a :class:`matplotlib.figure.Figure` made without
pyplot (no backend is chosen or switched), or None when the study has
nothing to show in it (no varied parameter, fewer than two choices).
"""

from __future__ import annotations

import numpy as np

from ..estimates import COLOURS, Estimates
from .evaluate import OBSERVERS
from .execute import StudyRun
from .table import column

__all__ = ["FIGURES", "distributions", "sensitivity", "heatmap"]


def _unit(run: StudyRun) -> str:
    top = run.study.designs[0]
    first = next(u for u in top.inputs if u.estimated)
    return top.unit_text(first.name)


def _ok(run: StudyRun) -> np.ndarray:
    return column(run, "status") == "ok"


def distributions(run: StudyRun):
    """The RMS error of each observer over the draws: one box per observers' model."""
    from matplotlib.figure import Figure

    study, unit, ok = run.study, _unit(run), _ok(run)
    design = column(run, "design")
    fig = Figure(figsize=(4 * len(OBSERVERS), 4))
    axes = fig.subplots(1, len(OBSERVERS), squeeze=False)[0]
    names = [t.name for t in study.designs]
    for ax, key in zip(axes, OBSERVERS):
        rms = column(run, f"rms.{key}")
        data = [rms[ok & (design == name)] for name in names]
        shown = [d if d.size else np.array([np.nan]) for d in data]
        ax.boxplot(shown, showfliers=True)
        ax.set_xticks(range(1, len(names) + 1), names)
        for i, d in enumerate(data):
            jitter = np.linspace(-0.15, 0.15, d.size) if d.size > 1 else np.zeros(d.size)
            ax.plot(i + 1 + jitter, d, ".", color=COLOURS[key], alpha=0.4, ms=3)
        ax.set_title(Estimates.LABELS[key])
        ax.set_ylabel(f"RMS error [{unit}]")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{study.name}: {ok.sum()} of {len(ok)} runs ({study.scenario.kind} "
                 f"{study.scenario.name}, plant {study.plant.name})", fontsize=9)
    fig.tight_layout()
    return fig


def sensitivity(run: StudyRun):
    """The KF's and the EFO's RMS error against each varied plant parameter's
    relative error, one panel per parameter, one colour per observers' model."""
    from matplotlib.figure import Figure

    study, unit, ok = run.study, _unit(run), _ok(run)
    if not study.errors:
        return None
    design = column(run, "design")
    fig = Figure(figsize=(4 * len(study.errors), 6.5))
    axes = fig.subplots(2, len(study.errors), squeeze=False, sharex="col")
    markers = "o^sDv<>"
    for col, dist in enumerate(study.errors):
        e = column(run, f"error.{dist.parameter}") * 100
        for row, key in enumerate(("kf", "efo")):
            ax = axes[row, col]
            rms = column(run, f"rms.{key}")
            for i, top in enumerate(study.designs):
                keep = ok & (design == top.name)
                ax.plot(e[keep], rms[keep], markers[i % len(markers)], ms=3, alpha=0.6,
                        label=top.name)
            ax.set_ylabel(f"{Estimates.LABELS[key]} RMS [{unit}]")
            ax.grid(True, alpha=0.3)
            if row == 1:
                ax.set_xlabel(f"error of {dist.parameter} [%]")
            if col == 0:
                ax.legend(fontsize=7)
    fig.suptitle(f"{study.name}: sensitivity to the plant's parameters", fontsize=9)
    fig.tight_layout()
    return fig


def heatmap(run: StudyRun):
    """The median KF and EFO RMS error over the study's two heatmap choices (over
    the draws and every other choice), for the first observers' model."""
    from matplotlib.figure import Figure

    study, unit, ok = run.study, _unit(run), _ok(run)
    if len(study.heatmap) != 2:
        return None
    (kx, ky), first = study.heatmap, study.designs[0].name
    xs = next(c.values for c in study.choices if c.key == kx)
    ys = next(c.values for c in study.choices if c.key == ky)
    design, cx, cy = column(run, "design"), column(run, kx), column(run, ky)
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2, squeeze=False)[0]
    for ax, key in zip(axes, ("kf", "efo")):
        rms = column(run, f"rms.{key}")
        grid = np.full((len(ys), len(xs)), np.nan)
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                keep = ok & (design == first) & (cx == x) & (cy == y)
                if keep.any():
                    grid[i, j] = np.median(rms[keep])
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        ax.set_title(f"{first}: median {Estimates.LABELS[key]} RMS [{unit}]", fontsize=9)
        low, high = np.nanmin(grid, initial=np.inf), np.nanmax(grid, initial=-np.inf)
        for i in range(len(ys)):
            for j in range(len(xs)):
                value = grid[i, j]
                text = "refused" if np.isnan(value) else f"{value:.3g}"
                bright = np.isfinite(value) and value > low + 0.6 * (high - low)
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="k" if bright else "w")
        fig.colorbar(image, ax=ax)
    fig.tight_layout()
    return fig


#: The figures of a study: file suffix -> function.
FIGURES = {"errors": distributions, "sensitivity": sensitivity, "heatmap": heatmap}
