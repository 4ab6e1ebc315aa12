"""Frequency responses of a numeric model: every input to every coordinate.

The responses are evaluated from the second-order matrices
(:meth:`rfsea_gen.model.Model.transfer`). Resonances are the model's
underdamped poles, the eigenvalues of the non-augmented state matrix
``[[0, I], [-M^-1 K, -M^-1 C]]``; antiresonances are the underdamped zeros
of each response: the finite generalised eigenvalues of its Rosenbrock
pencil ``[[A - sI, b], [c, 0]]``. (The numerator's coefficients from
``scipy.signal.ss2tf`` are differences of large numbers: their rounding
noise is a polynomial of its own whose roots are spurious zeros far above
the model's modes. The pencil is solved by QZ, backward stable, and never
forms the coefficients.)
A pole and a zero that coincide cancel and are reported in neither list.
Each is reported as a frequency ``|p| / 2 pi`` in Hz and a damping ratio
``-Re(p) / |p|``; only complex pairs (``Im p > 0``) count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Model

__all__ = ["Mode", "Response", "FrequencyResponse", "frequency_grid", "poles", "numerator",
           "zeros", "modes", "frequency_response", "figure", "report_lines", "DEFAULT_BAND",
           "DEFAULT_POINTS", "INFINITE_ZERO_TOLERANCE", "SINGULAR_PENCIL_TOLERANCE"]

#: Default band in Hz and number of log-spaced points.
DEFAULT_BAND = (0.5, 200.0)
DEFAULT_POINTS = 600
#: A generalised eigenvalue of the Rosenbrock pencil larger than the (balanced)
#: pencil's norm over this is infinite: QZ returns an infinite one as
#: ``beta ~ eps``, i.e. ~1e16 times the norm, and no zero of a model in float
#: is meaningful that far above its entries.
INFINITE_ZERO_TOLERANCE = 1e-9
#: Relative size of ``alpha`` and ``beta`` both below which the pencil is
#: singular: the input does not reach the coordinate (an identically zero response).
SINGULAR_PENCIL_TOLERANCE = 1e-12
#: Relative distance at which a pole and a zero cancel.
CANCEL_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Mode:
    """An underdamped pole or zero pair: frequency ``|p|/2pi`` and damping ``-Re p/|p|``."""

    frequency_hz: float
    damping: float


@dataclass(frozen=True)
class Response:
    """One input -> coordinate response with its resonances and antiresonances."""

    input: str
    output: str
    resonances: tuple[Mode, ...]
    antiresonances: tuple[Mode, ...]

    def as_dict(self) -> dict:
        return {"input": self.input, "output": self.output,
                "resonances_hz": [m.frequency_hz for m in self.resonances],
                "resonance_damping": [m.damping for m in self.resonances],
                "antiresonances_hz": [m.frequency_hz for m in self.antiresonances],
                "antiresonance_damping": [m.damping for m in self.antiresonances]}


@dataclass(frozen=True)
class FrequencyResponse:
    """Responses of one model over a frequency grid.

    ``values[k, i, j]`` is the response of coordinate ``outputs[i]`` to
    input ``inputs[j]`` at ``freq_hz[k]``.
    """

    name: str
    freq_hz: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    values: np.ndarray
    poles: np.ndarray
    responses: tuple[Response, ...]

    def response(self, output: str, input: str) -> Response:
        return next(r for r in self.responses if r.output == output and r.input == input)

    def as_dict(self) -> dict:
        return {"topology": self.name, "responses": [r.as_dict() for r in self.responses]}


def frequency_grid(fmin: float = DEFAULT_BAND[0], fmax: float = DEFAULT_BAND[1],
                   points: int = DEFAULT_POINTS) -> np.ndarray:
    """Log-spaced frequencies in Hz from ``fmin`` to ``fmax``.

    Raises
    ------
    ValueError
        Unless ``0 < fmin < fmax`` (both finite) and ``points >= 2``.
    """
    if not (np.isfinite(fmin) and np.isfinite(fmax)) or fmin <= 0 or fmax <= 0:
        raise ValueError(f"the band must be positive and finite (got {fmin:g} to {fmax:g} Hz)")
    if fmin >= fmax:
        raise ValueError(f"fmin must be below fmax (got {fmin:g} >= {fmax:g} Hz)")
    if points < 2:
        raise ValueError(f"need at least 2 points (got {points})")
    return np.logspace(np.log10(fmin), np.log10(fmax), points)


def poles(model: Model) -> np.ndarray:
    """The model's poles: eigenvalues of the non-augmented state matrix."""
    return np.linalg.eigvals(model.plant_state_space()[0])


def numerator(model: Model, output: str, input: str) -> np.ndarray:
    """Numerator coefficients (descending powers of s) over the monic ``det(sI - A)``
    of ``input`` -> ``output`` (a coordinate or an ``[outputs]`` entry).

    Formed from the response's :func:`zeros` and its gain, ``k * prod(s - z)``,
    so its degree is exact and it carries no rounding-noise leading terms. The
    gain ``k`` is the response at one point ``s0`` on the frequency scale of
    the poles, times ``prod(s0 - p) / prod(s0 - z)``.
    """
    j, row = model.all_inputs.index(input), _response_row(model, output)
    A, B, _ = model.plant_state_space()
    z = _pencil_zeros(A, B[:, [j]], row[None])
    if z is None:   # the input does not reach the signal
        return np.zeros(1)
    p = np.linalg.eigvals(A)
    s0 = _gain_point(p, np.concatenate([p, z]))
    g = _response_at(model, row, j, s0)
    gain = g * np.prod(s0 - p) / np.prod(s0 - z)
    if gain == 0:
        return np.zeros(1)
    return np.real(gain * np.poly(z)) if z.size else np.array([gain.real])


def zeros(model: Model, output: str, input: str) -> np.ndarray:
    """Finite zeros of one response: the finite generalised eigenvalues of the
    Rosenbrock pencil ``[[A - sI, b], [c, 0]]`` of its SISO state space (none
    when the input does not reach the coordinate)."""
    A, B, _ = model.plant_state_space()
    z = _pencil_zeros(A, B[:, [model.all_inputs.index(input)]],
                      _response_row(model, output)[None])
    return np.zeros(0, dtype=complex) if z is None else z


def _response_row(model: Model, output: str) -> np.ndarray:
    """The row over the plant state that reads a coordinate or an ``[outputs]`` entry."""
    row = model.signal_row(output)
    if row is None:
        raise ValueError(f"{output}: no coordinate or [outputs] entry of that name")
    return row


def _response_at(model: Model, row: np.ndarray, j: int, s0: complex) -> complex:
    """The response of the signal ``row`` (over ``[q; q']``) to input ``j`` at ``s0``.

    From the second-order solve, not the first-order resolvent: ``(s0 I - A)``
    mixes positions and velocities and loses digits on the poles' frequency
    scale. (A model with first-order coordinates has no ``[q; q']`` row: the
    resolvent it is.)
    """
    n = model.n_dof
    if len(row) != 2 * n:
        A, B, _ = model.plant_state_space()
        return complex(row @ np.linalg.solve(s0 * np.eye(len(A)) - A, B[:, j]))
    Q = np.linalg.solve(model.mass * s0**2 + model.damping * s0 + model.stiffness,
                        model.forcing[:, j])
    return complex(row[:n] @ Q + s0 * (row[n:] @ Q))


def _pencil_zeros(A, b, c):
    """Finite zeros of ``c (sI - A)^-1 b``, or None when it is identically zero.

    The pencil ``[[A, b], [c, 0]] - s [[I, 0], [0, 0]]`` is balanced by a
    diagonal similarity first (it leaves the second matrix and the zeros
    unchanged) so that positions and velocities of very different scales
    do not blur the infinite eigenvalues into finite ones.
    """
    import scipy.linalg

    n = len(A)
    M = np.block([[A, b], [c, np.zeros((1, 1))]])
    M, _ = scipy.linalg.matrix_balance(M, permute=False)
    E = np.zeros_like(M)
    E[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eig(M, E, right=False, homogeneous_eigvals=True)
    scale = max(np.abs(M).max(), 1e-300)
    if np.any((np.abs(alpha) <= SINGULAR_PENCIL_TOLERANCE * scale)
              & (np.abs(beta) <= SINGULAR_PENCIL_TOLERANCE)):
        return None
    finite = np.abs(alpha) * INFINITE_ZERO_TOLERANCE < np.abs(beta) * scale
    z = alpha[finite] / beta[finite]
    # a real zero has a real eigenvalue up to rounding; conjugate pairs stay pairs
    z = np.where(np.abs(z.imag) <= 1e-12 * np.abs(z), z.real, z)
    return np.sort_complex(z.astype(complex))


def _gain_point(poles_, roots) -> complex:
    """A point on the poles' frequency scale (where the resolvent is well
    conditioned), well away from every one of ``roots``."""
    scale = max(np.abs(poles_).max(initial=0.0), 1.0)
    for angle in (1.1, 1.3, 0.9, 1.5):
        s0 = 1.37 * scale * np.exp(1j * angle)
        if np.all(np.abs(s0 - roots) > 1e-3 * scale):
            return s0
    return s0


def modes(roots) -> tuple[Mode, ...]:
    """The underdamped pairs among ``roots`` (one per pair), by frequency."""
    roots = np.asarray(roots, dtype=complex)
    pairs = [r for r in roots if r.imag > 1e-9 * abs(r)]
    return tuple(sorted((Mode(float(abs(r) / (2 * np.pi)), float(-r.real / abs(r)))
                         for r in pairs), key=lambda m: m.frequency_hz))


def _cancel(pole_roots, zero_roots):
    """Drop pole/zero pairs that coincide (relative distance ``CANCEL_TOLERANCE``)."""
    p, z = list(pole_roots), list(zero_roots)
    for zero in list(z):
        match = next((q for q in p if abs(q - zero) <= CANCEL_TOLERANCE * max(abs(q), 1e-300)),
                     None)
        if match is not None:
            p.remove(match)
            z.remove(zero)
    return np.array(p, dtype=complex), np.array(z, dtype=complex)


def frequency_response(model: Model, freq_hz=None) -> FrequencyResponse:
    """Every input -> coordinate response over ``freq_hz`` (default band and grid)."""
    freq_hz = frequency_grid() if freq_hz is None else np.asarray(freq_hz, dtype=float)
    values = model.transfer(2j * np.pi * freq_hz)
    p = poles(model)
    responses = []
    for j, inp in enumerate(model.all_inputs):
        for i, out in enumerate(model.coordinates):
            kept_p, kept_z = _cancel(p, zeros(model, out, inp))
            responses.append(Response(inp, out, modes(kept_p), modes(kept_z)))
    return FrequencyResponse(model.name, freq_hz, tuple(model.all_inputs),
                             tuple(model.coordinates), values, p, tuple(responses))


# --------------------------------------------------------------------------- plot


def _panels(inputs, outputs, topology) -> list[tuple[str, str, bool]]:
    """``(input, output, as velocity)`` per plotted response.

    A known input's collocated coordinate (the one it acts on) is shown as a
    velocity, as in the paper's Figs. 5 and 7 (motor torque -> motor velocity);
    everything else as a position.
    """
    acts_on = {u.name: {str(s) for s in u.acts_on.free_symbols} for u in topology.inputs}
    estimated = {u.name for u in topology.inputs if u.estimated}
    return [(inp, out, inp not in estimated and out in acts_on[inp])
            for inp in inputs for out in outputs]


def _phase_deg(g):
    """Unwrapped phase in degrees, starting in [-270, 90) so overlays line up."""
    phase = np.degrees(np.unwrap(np.angle(g)))
    return phase - 360.0 * np.floor((phase[0] + 270.0) / 360.0)


def figure(results: list[tuple[FrequencyResponse, object]], title: str = ""):
    """Bode plots of the first result's responses, the others overlaid.

    ``results`` holds ``(FrequencyResponse, topology)`` pairs. Rows are
    magnitude (dB) and phase (degrees) per input; columns the coordinates.
    A compared model without a response of the same name is left out of
    that panel.
    """
    from matplotlib.figure import Figure   # no pyplot: no backend is chosen or switched

    first, top = results[0]
    panels = _panels(first.inputs, first.outputs, top)
    n_in, n_out = len(first.inputs), len(first.outputs)
    fig = Figure(figsize=(4.2 * n_out, 2.4 * 2 * n_in))
    axes = fig.subplots(2 * n_in, n_out, squeeze=False, sharex=True)
    for k, (inp, out, velocity) in enumerate(panels):
        row, col = 2 * (k // n_out), k % n_out
        mag, phase = axes[row, col], axes[row + 1, col]
        for fr, _ in results:
            if inp not in fr.inputs or out not in fr.outputs:
                continue
            g = fr.values[:, fr.outputs.index(out), fr.inputs.index(inp)]
            if velocity:
                g = g * 2j * np.pi * fr.freq_hz
            mag.semilogx(fr.freq_hz, 20 * np.log10(np.abs(g)), label=fr.name)
            phase.semilogx(fr.freq_hz, _phase_deg(g), label=fr.name)
        label = f"{out}_dot/{inp}" if velocity else f"{out}/{inp}"
        mag.set_title(label, fontsize=9)
        mag.set_ylabel("magnitude [dB]", fontsize=8)
        phase.set_ylabel("phase [deg]", fontsize=8)
        phase.set_xlabel("frequency [Hz]", fontsize=8)
        for ax in (mag, phase):
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig



# --------------------------------------------------------------------------- text


def _mode_text(modes_):
    return ", ".join(f"{m.frequency_hz:.4g} Hz (zeta {m.damping:.3g})" for m in modes_) or "-"


def report_lines(fr: FrequencyResponse) -> list[str]:
    """A readable table of every response's resonances and antiresonances."""
    scale = np.abs(fr.poles).max(initial=0.0)
    real = [f"{p.real if abs(p) > 1e-12 * scale else 0.0:.4g}" for p in fr.poles
            if abs(p.imag) <= 1e-9 * abs(p)]
    lines = [f"{fr.name}: frequency responses, {fr.freq_hz[0]:g}-{fr.freq_hz[-1]:g} Hz "
             f"({len(fr.freq_hz)} log-spaced points)",
             f"  poles: {_mode_text(modes(fr.poles))}; real: {', '.join(real) or '-'} rad/s"]
    # the columns line up on the longest name and resonance list
    names = [f"{r.output}/{r.input}" for r in fr.responses]
    peaks = [_mode_text(r.resonances) for r in fr.responses]
    w_name = max([16, *map(len, names)])
    w_peak = max([32, *map(len, peaks)])
    lines.append(f"  {'response':<{w_name}} {'resonances':<{w_peak}} antiresonances")
    for name, peak, r in zip(names, peaks, fr.responses):
        lines.append(f"  {name:<{w_name}} {peak:<{w_peak}} {_mode_text(r.antiresonances)}")
    return lines
