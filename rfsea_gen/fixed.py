"""Integer-only observers: fixed-point formats, integer matrices and their proof.

For cores without an FPU (Cortex-M0/M0+, M3) the steady-state Kalman filter
and the EFO of :mod:`rfsea_gen.observers` run in integers: ``fixed_design`` chooses the
formats and the integer coefficients, ``check_bounds`` proves that no
intermediate overflows, :class:`FixedKalman` is the bit-exact reference of
the generated C step (numpy int64 arithmetic), and ``fixed_context`` prints
the design for ``templates/observer_q.h.j2``.

Signals and their units (one count of each is worth its LSB, in SI):

* measured coordinate ``j``: raw sensor counts ``Y_j``, LSB the sensor step;
  accepted while ``|Y_j| <= y_max_j`` (a sample beyond it is a range fault);
* known input ``j``: ``U_j``, LSB a power of two (SI), full scale
  ``[observer.fixed] inputs`` or the default below; saturated at ``u_max_j``;
* state ``i``: ``X_i``, LSB a power of two (a Q format of its SI unit),
  saturated at ``x_max_i <= 2**STATE_BITS``;
* innovation ``j``: ``E_j = Y_j 2**g_j - round(C' X)``, LSB ``step_j 2**-g_j``;
* the estimate: the estimated state's format (``est_lsb``, ``est_max``).

Formats, by range analysis of the filter ``x+ = Phi x + Ad M y + Bd u``
(``Phi = Ad (I - M C)``, stable). A state's bound is ``BOUND_MARGIN`` times
its l1 gain from the measurements at their count limits plus its l1 gain
from the inputs at their full scales (the worst case those can drive it to
from zero); the estimated state's is the estimate's full scale (beyond it the
estimate saturates). A state's LSB is a power of two ``RESOLUTION_BITS``
below the filter's own a-priori error ``sqrt(P_ii)``, fewer bits where the
count ranges would not reach ``2**TARGET_COUNT_BITS``; each sensor's count
range is the largest power of two whose worst case every state's format
holds (:func:`_ranges`); the estimated state's LSB is the finest that holds
its full scale. A state whose change per sample takes more than a step
coefficient holds (2**15 of its LSBs per LSB of a signal) gets an LSB coarser
by the bits that needs, at most ``RESOLUTION_BITS`` (:func:`_coarsened`; the
estimate also for the integer EFO's row, which shares its format). Defaults: the estimate's full scale is the static estimate at
the count limits (the EFO's ``s^0`` row); an input's, the one whose steady
effect on the estimate is that full scale, cut to ``INPUT_SHARE`` of any
state's format.

Arithmetic. A new state is the old one plus one row over ``(Ad - I)``,
``Ad M`` and ``Bd`` (the identity stays exact, the coefficients carry only
the change per sample), a :class:`StepRow`: ``round(sum_j sign(c_j)
floor(|c_j| v_j / 2**k_j) / 2**s)``, every coefficient a magnitude below
``2**COEFF_BITS`` with a shift of its own (so each keeps ``COEFF_BITS``
significant bits), summed ``GUARD_BITS`` below the output LSB and rounded
half up, then saturated into 32 bits. In C every 32-bit signal is split as
``v = vh 65536 + vl``, so each term is formed exactly from 16 x 16 -> 32-bit
products (one Cortex-M0 ``MULS`` each); an accumulator is int32 where
:func:`check_bounds` proves its bound below 2**31, else int64 with most of
its sums in int32 partials (:func:`_split_plan`). :class:`FixedKalman`
computes the same bits with numpy int64.

The EFO (:func:`fixed_efo_design`, :class:`FixedEFOReference`): the Q filters
in Q formats of their signals' counts, the rows on the deviations from rest,
the estimate in the Kalman filter's format.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from .context import _l1_gain, _sorted, kalman_rest
from .errors import DesignError
from .observers import Designs
from .printing import comment_text, literal
from .topology import DEFAULT_LIMIT_COUNTS

__all__ = ["FixedRow", "StepRow", "FixedDesign", "FixedKalman", "fixed_design", "check_bounds",
           "FixedEFO", "FixedEFOReference", "fixed_efo_design", "check_efo_bounds",
           "fixed_context", "counts", "COUNT_BITS", "STATE_BITS", "COEFF_BITS", "SPLIT_BITS",
           "BOUND_MARGIN", "STATUS"]

#: Counts accepted at most (a sensor limit beyond this is cut to it), and at
#: least: the count range is the largest power of two between them whose
#: worst case the states' formats hold.
COUNT_BITS = 31
MIN_COUNT_BITS = 8
#: The share of a state's format that default input full scales may take.
INPUT_SHARE = 0.25
#: A state's LSB is at most this many bits below the filter's own a-priori
#: error, fewer where the count ranges would not reach 2**TARGET_COUNT_BITS.
RESOLUTION_BITS = 8
TARGET_COUNT_BITS = 20
#: Every state, input and estimate is at most this many bits in magnitude.
STATE_BITS = 30
#: A step coefficient's magnitude is below 2**COEFF_BITS (its own shift gives
#: it that many significant bits): its product with a 16-bit half of a 32-bit
#: signal is one 32-bit multiply (MULS on a Cortex-M0).
COEFF_BITS = 16
#: Guard bits of a step row's accumulator below its output LSB: each term is
#: floored there, the sum rounded half up to the LSB.
GUARD_BITS = 6
#: A term shifted right by at least this many bits multiplies only the high
#: half of its signal: the low half's share is below one guard unit.
HIGH_ONLY_SHIFT = 32
#: init_from's exact rows: coefficients keep at least SIGNIFICANT_BITS bits,
#: the largest at most LONG_BITS; terms below 2**-NEGLIGIBLE_BITS LSB are left
#: out (also in the step's rows).
SIGNIFICANT_BITS = 14
LONG_BITS = 28
NEGLIGIBLE_BITS = 8
#: The half-width of the split of a 32-bit signal into 16-bit halves.
SPLIT_BITS = 16
#: State bounds are this many times the l1 worst case (a start from rest
#: reaches twice it).
BOUND_MARGIN = 1.0
#: The largest |accumulator| allowed: int64 with headroom for the rounding term.
_ACC_LIMIT = 2**62
#: A state no signal reaches gets this bound (SI): only required to be finite.
_UNREACHED = 1.0
#: The status flags, the float header's values (the names carry ``_Q_``).
STATUS = {"INPUT": 2, "RANGE": 4, "STATE": 8}


@dataclass(frozen=True)
class FixedRow:
    """One integer linear combination: ``round(sum c v / 2**shift)``.

    ``terms`` are ``(kind, index, c)`` with kind ``"x"`` (state), ``"e"``
    (innovation), ``"u"`` (known input) or ``"y"`` (measured counts).
    ``bound`` is the largest |sum| the signals' bounds allow.
    """

    terms: tuple
    shift: int
    bound: int = 0


@dataclass(frozen=True)
class StepRow:
    """One row of the step: ``round(sum_j sign(c_j) floor(|c_j| w_j / 2**k_j) / 2**shift)``.

    ``terms`` are ``(kind, index, c, k)`` as :class:`FixedRow`'s, with a shift
    ``k >= 0`` of their own and ``|c| < 2**COEFF_BITS``; ``w`` is the signal
    ``v``, or for a term with ``k >= HIGH_ONLY_SHIFT`` its high half ``v >> 16``
    (and ``k - 16`` the shift). ``shift`` is the row's guard bits; ``bound``
    the largest |accumulator|, the rounding term included.
    """

    terms: tuple
    shift: int
    bound: int = 0

    @property
    def wide(self) -> bool:
        """Whether the accumulator needs int64 (else int32 suffices)."""
        return self.bound >= 2**31


@dataclass(frozen=True)
class FixedDesign:
    """The integer Kalman filter: formats, saturation limits, rows (see the module)."""

    n_states: int
    estimate_state: int
    random_walk: bool
    y_lsb: tuple          # sensor steps (SI per count)
    y_max: tuple          # accepted |counts|
    u_lsb: tuple
    u_max: tuple
    x_lsb: tuple
    x_max: tuple
    e_gain: tuple         # g_j: E_j = Y_j 2**g_j - C' X
    e_lsb: tuple
    e_max: tuple
    innovation: tuple     # StepRow per output, over "x"
    fused: tuple          # StepRow per state: the change over one sample
    correct: StepRow      # the estimated state's correction M E, over "e"
    rest: tuple           # FixedRow per state, over "y": init_from
    estimate_full_scale: float
    input_full_scale: tuple

    @property
    def est_lsb(self) -> float:
        return self.x_lsb[self.estimate_state]

    @property
    def est_max(self) -> int:
        return self.x_max[self.estimate_state]


# --------------------------------------------------------------------------- design


def _power_of_two_lsb(bound: float) -> float:
    """The smallest power of two ``q`` with ``bound / q <= 2**STATE_BITS``."""
    return float(2.0 ** int(np.ceil(np.log2(bound / 2.0**STATE_BITS))))


def _sensor_counts(designs: Designs) -> np.ndarray:
    """Each sensor's limit in counts (its ``limit``, by default 2**31 counts)."""
    spec = designs.spec
    return np.array([np.floor(spec.sensor_limits.get(y, DEFAULT_LIMIT_COUNTS * spec.sensor_steps[y])
                              / spec.sensor_steps[y] * (1 + 1e-12))
                     for y in designs.model.outputs])


def _phi(kf) -> np.ndarray:
    n = kf.Ad.shape[0]
    return kf.Ad @ (np.eye(n) - kf.M @ kf.C)


def _resolutions(designs: Designs, est: int, bits: int) -> np.ndarray:
    """Each state's LSB: a power of two ``2**bits`` below the filter's own
    a-priori error (sqrt of the Riccati ``P`` diagonal), so its rounding is noise
    far below the filter's; the estimated state's is coarse enough for its full
    scale when ``[observer.fixed] estimate`` gives one."""
    kf, spec = designs.kalman, designs.spec
    sigma = np.sqrt(np.maximum(np.diag(kf.P), 0.0))
    sigma = np.where(sigma > 0, sigma, _UNREACHED)
    lsb = 2.0 ** np.floor(np.log2(sigma / 2.0**bits))
    if spec.fixed_estimate is not None:
        lsb[est:] = np.maximum(lsb[est:], _power_of_two_lsb(spec.fixed_estimate))
    return lsb


def _formats(designs: Designs, est: int, fail):
    """``(state LSBs, ranges)``: the finest resolution (``RESOLUTION_BITS`` down
    to 1 bit below the filter's error) whose count ranges (:func:`_ranges`)
    reach ``2**TARGET_COUNT_BITS`` counts per sensor, or the sensor's limit;
    the coarsest when none does."""
    sensors = np.minimum(_sensor_counts(designs), 2.0**TARGET_COUNT_BITS)
    found = None
    for bits in range(RESOLUTION_BITS, 0, -1):
        x_lsb = _resolutions(designs, est, bits)
        try:
            ranges = _ranges(designs, x_lsb, est, fail)
        except DesignError:
            continue
        found = x_lsb, ranges
        if np.all(ranges[0] >= sensors):
            return found
    if found is None:
        _ranges(designs, _resolutions(designs, est, 0), est, fail)   # says why
    return found


def _full_scales(designs: Designs, y_range: np.ndarray, est: int, l1_y=None):
    """``(estimate, inputs)``: the full scales, from ``[observer.fixed]`` or derived.

    The estimate's default is the static estimate at the count limits (or, for
    a model without one, the estimated state's l1 bound there); an input's,
    the one whose steady effect on the estimate equals that full scale (the
    DC gain of the filter from the input to the estimated state), or, for an
    input with no steady effect, 1 in its unit. ``l1_y`` is the filter's l1
    gain from the samples to the state, when the caller has it already.
    """
    spec, kf, m = designs.spec, designs.kalman, designs.model
    estimate = spec.fixed_estimate
    if estimate is None:
        static = designs.static_row
        estimate = 0.0 if static is None else float(np.abs(static) @ y_range)
        if not estimate > 0:
            l1_y = _l1_gain(_phi(kf), kf.Ad @ kf.M) if l1_y is None else l1_y
            estimate = float(l1_y[est] @ y_range)
    n = kf.Ad.shape[0]
    steady = np.linalg.solve(np.eye(n) - _phi(kf), kf.Bd)[est] if kf.Bd.size else np.zeros(0)
    inputs = []
    for j, name in enumerate(m.inputs):
        if name in spec.fixed_inputs:
            inputs.append(float(spec.fixed_inputs[name]))
        elif abs(steady[j]) > 0:
            inputs.append(float(estimate / abs(steady[j])))
        else:
            inputs.append(1.0)
    return estimate, np.array(inputs)


def _input_share(designs: Designs, inputs, gain_u, capacity, est):
    """Default input full scales cut so that the known inputs together take at most
    ``INPUT_SHARE`` of any state's format (the rest is the sensors'); a full scale
    given in ``[observer.fixed]`` is kept as given."""
    out = np.array(inputs, dtype=float)
    for j, name in enumerate(designs.model.inputs):
        if name in designs.spec.fixed_inputs:
            continue
        reach = gain_u[:est, j] * len(out)
        fits = np.where(reach > 0, INPUT_SHARE * capacity[:est] / np.where(reach > 0, reach, 1),
                        np.inf)
        out[j] = min(out[j], float(fits.min()))
    return out


def _ranges(designs: Designs, x_lsb: np.ndarray, est: int, fail):
    """``(y_max, estimate full scale, input full scales, state bounds)``.

    Each sensor's count range is a power of two ``2**k_j`` (cut to the
    sensor's limit), as large as the states' formats allow: starting from
    ``2**COUNT_BITS``, while a state's l1 bound (module docstring) exceeds its
    format, the sensor that contributes most to it loses one bit.
    """
    kf = designs.kalman
    steps = np.array([designs.spec.sensor_steps[y] for y in designs.model.outputs])
    phi = _phi(kf)
    l1_y = _l1_gain(phi, kf.Ad @ kf.M)
    gain_y = BOUND_MARGIN * l1_y * steps   # per count
    gain_u = BOUND_MARGIN * _l1_gain(phi, kf.Bd) if kf.Bd.size else np.zeros((len(phi), 0))
    capacity = 2.0**STATE_BITS * x_lsb
    sensors = _sensor_counts(designs)
    bits = np.full(len(steps), COUNT_BITS)
    while True:
        y_max = np.minimum(np.minimum(sensors, 2.0**bits), 2.0**31 - 1)
        estimate, inputs = _full_scales(designs, y_max * steps, est, l1_y)
        inputs = _input_share(designs, inputs, gain_u, capacity, est)
        parts = gain_y * y_max
        bound = parts.sum(axis=1) + gain_u @ inputs
        bound = np.where(bound > 0, bound, capacity)
        bound[est:] = estimate
        over = np.flatnonzero(bound > capacity)
        if not over.size:
            return y_max.astype(np.int64), estimate, inputs, bound
        worst = over[np.argmax(bound[over] / capacity[over])]
        j = int(np.argmax(np.where(bits > MIN_COUNT_BITS, parts[worst], -1.0)))
        if bits[j] <= MIN_COUNT_BITS or parts[worst, j] <= 0:
            fail(f"2**{MIN_COUNT_BITS} counts per sensor already drive "
                 f"{(designs.kalman.states or designs.model.states)[worst]} beyond its 32-bit "
                 "format; give smaller full "
                 "scales in [observer.fixed]")
        bits[j] -= 1


def _quantised_row(coefficients: dict, limits: dict, fail) -> FixedRow:
    """``{(kind, index): real}`` -> integers over one shift.

    A term whose worst case (its coefficient times its signal's bound) is
    below ``2**-NEGLIGIBLE_BITS`` of an output LSB is left out. The shift
    gives every other coefficient at least ``SIGNIFICANT_BITS`` bits (so a
    small coefficient of a large signal, as in a difference of two positions,
    keeps its relative precision), within ``LONG_BITS`` bits for the largest
    and the accumulator's bound. A coefficient within 16 bits is a "short"
    term (two 16x16 products), a larger one a "long" term (one 32x32 -> 64
    product).
    """
    kept = {k: v for k, v in coefficients.items()
            if abs(v) * float(limits[k[0]][k[1]]) >= 2.0**-NEGLIGIBLE_BITS}
    if not kept:
        return FixedRow((), 1)
    largest = max(abs(v) for v in kept.values())
    wanted = max(SIGNIFICANT_BITS - 1 - int(np.floor(np.log2(abs(v)))) for v in kept.values())
    shift = max(1, min(wanted, LONG_BITS - 1 - int(np.floor(np.log2(largest))), 62))
    while shift >= 1:
        terms = tuple((kind, index, int(np.round(v * 2.0**shift)))
                      for (kind, index), v in sorted(kept.items()))
        terms = tuple(t for t in terms if t[2])
        if sum(abs(c) * int(limits[k][i]) for k, i, c in terms) < _ACC_LIMIT // 4:
            return FixedRow(terms, shift)
        shift -= 1
    fail(f"a coefficient of {largest:.6g} LSB per LSB does not fit the formats")


def _high_half(limit: int) -> int:
    """The largest |v >> 16| of a signal with ``|v| <= limit``."""
    return -((-int(limit)) >> SPLIT_BITS)


def _term_parts(c: int, k: int, limit: int) -> tuple:
    """``(largest |term|, largest |partial product|)`` of a step term over a
    signal with ``|v| <= limit``: the floor adds at most 1 to ``|c| v / 2**k``.
    The partial product is ``|c| vh`` (plus ``|c| vl >> 16`` when ``16 <= k <
    HIGH_ONLY_SHIFT``, the high half's exact share), or ``|c| vh 2**(16 - k)``
    for ``k < 16``."""
    m, vh = abs(c), _high_half(limit)
    if k >= HIGH_ONLY_SHIFT:
        return (m * vh >> (k - SPLIT_BITS)) + 1, m * vh
    if k >= SPLIT_BITS:
        return (m * int(limit) >> k) + 1, m * vh + 2**SPLIT_BITS
    return (m * int(limit) >> k) + 1, m * vh << (SPLIT_BITS - k)


def _step_coefficient(a: float, limit: int):
    """``(c, t)``: ``|a| 2**t`` rounded below ``2**COEFF_BITS`` with as many bits as
    its signal's high-half product allows in 31 bits."""
    t = COEFF_BITS - 1 - int(np.floor(np.log2(abs(a))))
    vh = _high_half(limit)
    while True:
        m = int(np.round(abs(a) * 2.0**t))
        if m < 2**COEFF_BITS and m * vh + 2**SPLIT_BITS < 2**31:
            return (m if a > 0 else -m), t
        t -= 1


def _step_row(coefficients: dict, limits: dict, fail) -> StepRow:
    """``{(kind, index): real}`` -> a :class:`StepRow` (terms negligible as in
    :func:`_quantised_row` left out). Every coefficient gets its own shift and
    ``COEFF_BITS`` bits (a small coefficient of a large signal keeps its
    relative precision); the row's guard bits are ``GUARD_BITS`` (1 for a
    single term), fewer where a large coefficient would need a negative shift."""
    kept = {k: v for k, v in coefficients.items()
            if abs(v) * float(limits[k[0]][k[1]]) >= 2.0**-NEGLIGIBLE_BITS}
    if not kept:
        return StepRow((), 1)
    scaled = {key: _step_coefficient(v, limits[key[0]][key[1]]) for key, v in sorted(kept.items())}
    # one term has no floors to sum: its rounding depends only on k + shift, and
    # the least guard keeps its accumulator smallest
    guard = min(GUARD_BITS if len(scaled) > 1 else 1, min(t for _, t in scaled.values()))
    if guard < 1:
        largest = max(abs(v) for v in kept.values())
        fail(f"a coefficient of {largest:.6g} LSB per LSB does not fit the formats")
    terms = tuple((kind, index, c, t - guard) for (kind, index), (c, t) in scaled.items() if c)
    return StepRow(terms, guard)


def _update_rows(kf, est) -> list:
    """``(output kind, output index, blocks)`` of every step row: the innovations
    over the states, each state's change per sample, the estimate's correction."""
    n = kf.Ad.shape[0]
    rows = [("e", j, [("x", kf.C[j])]) for j in range(kf.C.shape[0])]
    rows += [("x", i, [("x", (kf.Ad - np.eye(n))[i]), ("e", (kf.Ad @ kf.M)[i]),
                       ("u", kf.Bd[i])]) for i in range(n)]
    return rows + [("x", est, [("e", kf.M[est])])]


def _signal_formats(kf, x_lsb, signals) -> tuple:
    """``(lsb, limits)`` by signal kind for state LSBs ``x_lsb`` (``lsb["e_gain"]``:
    the innovations' fractional bits)."""
    bound, steps, y_max, u_lsb, u_max = signals
    x_max = np.floor(bound / x_lsb).astype(np.int64)
    e_gain, e_lsb, e_max = _innovation_formats(kf, steps, y_max, x_max * x_lsb)
    return ({"x": x_lsb, "e": e_lsb, "u": u_lsb, "y": steps, "e_gain": e_gain},
            {"x": x_max, "e": e_max, "u": u_max, "y": y_max})


def _excess_bits(a: float, limit: int) -> int:
    """How many bits too large ``a`` (output LSBs per input LSB) is for a step
    coefficient: its shift (:func:`_step_coefficient`) must leave one guard bit."""
    return max(0, 1 - _step_coefficient(a, limit)[1])


def _worst_terms(kf, est, lsb, limits):
    """``(excess bits, output kind, output index, (kind, index), coefficient)`` of
    each step row's largest term that does not fit (terms negligible as in
    :func:`_step_row` are not counted)."""
    for out_kind, i, blocks in _update_rows(kf, est):
        terms = [(kind, j, v * lsb[kind][j] / lsb[out_kind][i])
                 for kind, values in blocks for j, v in enumerate(values) if v]
        terms = [(_excess_bits(a, limits[k][j]), k, j, a) for k, j, a in terms
                 if abs(a) * float(limits[k][j]) >= 2.0**-NEGLIGIBLE_BITS]
        worst = max(terms, default=(0,), key=lambda t: (t[0], abs(t[-1])))
        if worst[0] > 0:
            yield worst[0], out_kind, i, worst[1:3], worst[3]


def _coarsened(kf, est, x_lsb, signals) -> np.ndarray:
    """State LSBs coarsened by the bits a step coefficient into them needs (at
    most ``RESOLUTION_BITS`` each, what the formats keep below the filter's own
    error; a coarser LSB only widens a state's format, so the bounds hold).

    A state's change per sample can be many of its LSBs per LSB of a fine
    innovation (a stiff spring's deflection measured in fine counts moves the
    estimate by 2**16 of its LSBs per count): its coefficient would need a
    negative shift, which the step rows do not have.
    """
    x_lsb = np.array(x_lsb, dtype=float)
    coarsened = np.zeros(len(x_lsb), dtype=int)
    for _ in range(RESOLUTION_BITS):
        lsb, limits = _signal_formats(kf, x_lsb, signals)
        grow = np.zeros(len(x_lsb), dtype=int)
        for bits, out_kind, i, _, _ in _worst_terms(kf, est, lsb, limits):
            if out_kind == "x":
                grow[i] = max(grow[i], min(bits, RESOLUTION_BITS - coarsened[i]))
        if not grow.any():
            break
        coarsened += grow
        x_lsb = x_lsb * 2.0**grow
    return x_lsb


def _coefficient_problem(kf, est, lsb, limits, designs, estimate_fs) -> str:
    """What to change when a step coefficient does not fit (empty when all do):
    the row, the term, how large it is and the setting that makes it smaller."""
    worst = max(_worst_terms(kf, est, lsb, limits), default=None, key=lambda t: t[0])
    if worst is None:
        return ""
    bits, out_kind, i, (kind, j), a = worst
    m = designs.model
    states = kf.states or m.states
    state_units = getattr(kf, "state_units", None) or ("",) * len(states)
    names = {"x": states, "e": m.outputs, "u": m.inputs}
    units = {"x": state_units, "e": [m.units.get(y, "") for y in m.outputs],
             "u": [m.units.get(u, "") for u in m.inputs]}
    signal = {"x": "state {}", "e": "the {} innovation", "u": "input {}"}

    def format_of(k, index):
        return f"{_power_text(lsb[k][index])} {units[k][index]}".rstrip()
    why = (f"the step row of {signal[out_kind].format(names[out_kind][i])} takes "
           f"{abs(a):.6g} of its LSBs ({format_of(out_kind, i)}) per LSB of "
           f"{signal[kind].format(names[kind][j])} ({format_of(kind, j)}), {bits} bit(s) more "
           f"than a {COEFF_BITS}-bit step coefficient with a shift holds")
    if out_kind == "x" and i == est:
        change = (f"give [observer.fixed] estimate, the estimate's full scale (now "
                  f"{estimate_fs:.6g} {units['x'][est]}), at least {2**bits}x larger: "
                  "a coarser estimate LSB").replace(" )", ")")
    elif kind == "u":
        change = (f"give {names['u'][j]} a full scale at least {2**bits}x smaller in "
                  "[observer.fixed] inputs: a finer input LSB")
    else:
        change = ("the formats of the two signals are too far apart; give smaller full "
                  "scales in [observer.fixed] or coarser sensor steps in [observer.sensors]")
    return f"{why}; {change}"


def fixed_design(designs: Designs, path="<design>") -> FixedDesign:
    """The integer Kalman filter of ``designs`` (formats by range analysis);
    ``path``, the topology file, is what an error names.

    Raises
    ------
    DesignError
        Key ``observer.fixed``: a coefficient or a bound the formats cannot hold.
    """
    kf, m, spec = designs.kalman, designs.model, designs.spec

    def fail(message):
        raise DesignError(path, "observer.fixed", message)

    n, n_u = kf.Ad.shape[0], kf.Bd.shape[1]
    est = n - len(m.estimated)
    steps = np.array([spec.sensor_steps[y] for y in m.outputs])
    x_lsb, (y_max, estimate_fs, input_fs, bound) = _formats(designs, est, fail)
    # the estimate is the output: as fine as its full scale allows in STATE_BITS
    x_lsb[est:] = _power_of_two_lsb(estimate_fs)
    u_lsb = np.array([_power_of_two_lsb(b) for b in input_fs])
    u_max = np.floor(input_fs / u_lsb).astype(np.int64) if n_u else np.zeros(0, np.int64)
    signals = (bound, steps, y_max, u_lsb, u_max)
    # the integer EFO shares the estimate's format: coarse enough for its row too
    # (first: coarsening only ever adds to it)
    x_lsb[est:] *= 2.0**min(_efo_estimate_excess(designs, steps, y_max, x_lsb[est]),
                            RESOLUTION_BITS)
    x_lsb = _coarsened(kf, est, x_lsb, signals)
    lsb, limits = _signal_formats(kf, x_lsb, signals)
    problem = _coefficient_problem(kf, est, lsb, limits, designs, estimate_fs)
    if problem:
        fail(problem)
    x_max, (e_gain, e_lsb, e_max) = limits["x"], (lsb["e_gain"], lsb["e"], limits["e"])
    S = kalman_rest(kf, steps)

    def row(out_lsb, blocks, quantise=_step_row):
        """The quantised row of (kind, matrix row) blocks, in ``out_lsb``."""
        return quantise({(kind, j): v * lsb[kind][j] / out_lsb
                         for kind, values in blocks for j, v in enumerate(values) if v},
                        limits, fail)
    innovation = tuple(row(e_lsb[j], [("x", kf.C[j])]) for j in range(len(steps)))
    updates = _update_rows(kf, est)[len(steps):]
    fused = tuple(row(x_lsb[i], blocks) for _, i, blocks in updates[:n])
    correct = row(x_lsb[est], updates[n][2])
    rest = tuple(row(x_lsb[i], [("y", S[i])], _quantised_row) for i in range(n))
    unit = np.zeros(n)
    unit[est] = 1.0
    random_walk = bool(np.array_equal(kf.Ad[est], unit) and not np.any(kf.Bd[est]))
    design = FixedDesign(
        n_states=n, estimate_state=est, random_walk=random_walk,
        y_lsb=tuple(float(s) for s in steps), y_max=tuple(int(v) for v in y_max),
        u_lsb=tuple(float(v) for v in u_lsb), u_max=tuple(int(v) for v in u_max),
        x_lsb=tuple(float(v) for v in x_lsb), x_max=tuple(int(v) for v in x_max),
        e_gain=tuple(int(v) for v in e_gain), e_lsb=tuple(float(v) for v in e_lsb),
        e_max=tuple(int(v) for v in e_max),
        innovation=innovation, fused=fused, correct=correct, rest=rest,
        estimate_full_scale=float(estimate_fs), input_full_scale=tuple(float(v) for v in input_fs))
    return _with_bounds(design, fail)


def _innovation_formats(kf, steps, y_max, x_bound):
    """``(g, lsb, max)`` of each innovation ``y - C x``: its worst case, in counts,
    fits ``STATE_BITS`` with ``g`` fractional bits below a count."""
    e_counts = y_max + (np.abs(kf.C) @ x_bound) / steps
    e_gain = np.maximum(0, np.floor(np.log2(2.0**STATE_BITS / e_counts))).astype(int)
    e_max = np.minimum(np.ceil(e_counts * 2.0**e_gain), 2**31 - 1).astype(np.int64)
    return e_gain, steps / 2.0**e_gain, e_max


def _signal_bounds(design: FixedDesign) -> dict:
    """The largest |value| of each kind of signal, as the step's saturations enforce."""
    return {"x": design.x_max, "e": design.e_max, "u": design.u_max, "y": design.y_max}


def _row_bound(row: FixedRow, limits: dict) -> int:
    """``sum |c| max|v|`` in exact integers: the largest |accumulator| of an exact row."""
    return sum(abs(c) * int(limits[kind][index]) for kind, index, c in row.terms)


def _step_bound(row: StepRow, limits: dict) -> int:
    """The largest |accumulator| of a step row: its terms' and the rounding term."""
    return sum(_term_parts(c, k, limits[kind][index])[0] for kind, index, c, k in row.terms) \
        + 2**(row.shift - 1)


def _step_rows(design: FixedDesign) -> tuple:
    return (*design.innovation, *design.fused, design.correct)


def _with_bounds(design: FixedDesign, fail) -> FixedDesign:
    """``design`` with each row's accumulator bound, refused where it could overflow."""
    limits = _signal_bounds(design)

    def exact(row):
        return FixedRow(row.terms, row.shift, _row_bound(row, limits))

    def step(row):
        return StepRow(row.terms, row.shift, _step_bound(row, limits))
    design = replace(design, innovation=tuple(map(step, design.innovation)),
                     fused=tuple(map(step, design.fused)), correct=step(design.correct),
                     rest=tuple(map(exact, design.rest)))
    problem = check_bounds(design)
    if problem:
        fail(problem)
    return design


def _step_problem(row: StepRow, limits: dict) -> str:
    """Why a step row could overflow, or "": every coefficient within
    ``COEFF_BITS`` bits, every partial product (:func:`_term_parts`) within 31
    bits (int64 where a term's exceeds them), the accumulator within its type."""
    if not 1 <= row.shift <= 30:
        return f"a guard shift of {row.shift} is outside 1..30"
    for kind, index, c, k in row.terms:
        if not 0 < abs(c) < 2**COEFF_BITS or not 0 <= k <= 62:
            return f"a step coefficient {c} >> {k} is outside {COEFF_BITS} bits or 0..62"
        term, partial = _term_parts(c, k, limits[kind][index])
        if k >= SPLIT_BITS and partial >= 2**31:
            return f"a partial product can reach {partial}, beyond 2**31"
    bound = _step_bound(row, limits)
    if bound != row.bound or bound >= _ACC_LIMIT:
        return f"a row's accumulator can reach {bound}, beyond 2**62 or its bound"
    return ""


def check_bounds(design: FixedDesign) -> str:
    """Why an intermediate of the step could overflow, or "" when none can.

    Every signal is bounded by its saturation (states ``x_max``, inputs
    ``u_max``, innovations ``e_max``, counts ``y_max``, all below 2**31). A
    step row's term (:class:`StepRow`) is formed from 32-bit products of a
    coefficient below ``2**COEFF_BITS`` and a 16-bit half of its signal, each
    bounded in 31 (signed) or 32 (unsigned) bits by :func:`_step_problem`; the
    row's accumulator is int32 where the sum of its terms' bounds and the
    rounding term stays below 2**31 (:attr:`StepRow.wide`), else int64 (below
    2**62). init_from's exact rows, ``sum |c| max|v|``, stay below 2**62. A new
    state, ``|x| + |row| + 1``, fits int64 before its saturation.
    """
    limits = _signal_bounds(design)
    for kind, values in limits.items():
        if any(not 0 <= int(v) <= 2**31 - 1 for v in values):
            return f"a {kind} bound does not fit 32 bits"
    if any(v > 2**STATE_BITS for v in design.x_max):
        return "a state bound exceeds 2**STATE_BITS"
    for row in design.rest:
        if any(abs(c) >= 2**LONG_BITS for _, _, c in row.terms):
            return f"a coefficient exceeds {LONG_BITS} bits"
        if not 1 <= row.shift <= 62:
            return f"a shift of {row.shift} is outside 1..62"
        if _row_bound(row, limits) >= _ACC_LIMIT:
            return f"a row's accumulator can reach {_row_bound(row, limits)}, beyond 2**62"
    for row in _step_rows(design):
        problem = _step_problem(row, limits)
        if problem:
            return problem
    # an int64 update row may fold its old state in: x 2**shift more
    if any(int(x) * 2**row.shift + row.bound >= _ACC_LIMIT
           for x, row in zip(design.x_max, design.fused)):
        return "an update row with its state folded in can reach beyond 2**62"
    for j, g in enumerate(design.e_gain):
        if design.y_max[j] * 2**g + (design.innovation[j].bound >> design.innovation[j].shift) \
                + 1 >= _ACC_LIMIT:
            return "an innovation can overflow 64 bits"
    return ""


# --------------------------------------------------------------------------- reference


def _round_shift(total, shift):
    """Round half up: ``(total + 2**(shift-1)) >> shift`` (arithmetic shift)."""
    return (total + (np.int64(1) << np.int64(shift - 1))) >> np.int64(shift)


class _StepMatrix:
    """Step rows as arrays, evaluated on the signal vector ``[x..., e..., u...]``
    exactly as the C step (numpy int64: every product is below 2**47)."""

    def __init__(self, rows, offsets):
        self.rows = rows
        self.index = [np.array([offsets[k] + i for k, i, _, _ in r.terms], dtype=np.intp)
                      for r in rows]
        self.m = [np.array([abs(c) for _, _, c, _ in r.terms], dtype=np.int64) for r in rows]
        self.sign = [np.array([1 if c > 0 else -1 for _, _, c, _ in r.terms], dtype=np.int64)
                     for r in rows]
        self.high = [np.array([k >= HIGH_ONLY_SHIFT for *_, k in r.terms], dtype=bool)
                     for r in rows]
        self.k = [np.array([k - SPLIT_BITS if k >= HIGH_ONLY_SHIFT else k for *_, k in r.terms],
                           dtype=np.int64) for r in rows]
        self.shift = np.array([r.shift for r in rows], dtype=np.int64)

    def __call__(self, signals):
        out = np.zeros(len(self.rows), dtype=np.int64)
        for r in range(len(self.rows)):
            v = signals[self.index[r]]
            v = np.where(self.high[r], v >> np.int64(SPLIT_BITS), v)
            out[r] = np.sum(self.sign[r] * ((self.m[r] * v) >> self.k[r]))
        return _round_shift(out, self.shift)


def _matrix(rows, kind, width):
    """The rows' coefficients of one kind of signal as an int64 matrix."""
    out = np.zeros((len(rows), width), dtype=np.int64)
    for r, row in enumerate(rows):
        for k, index, c in row.terms:
            if k == kind:
                out[r, index] = c
    return out


class FixedKalman:
    """The generated integer step, bit for bit, in numpy int64 arithmetic.

    ``x`` holds ``x[k|k-1]`` in state LSBs; ``status`` the flags of
    :data:`STATUS`. ``step(u, y)`` takes the known inputs (input LSBs) and the
    measured counts and returns the estimate (``est_lsb``), as the C
    ``<name>_kfq_step`` does.
    """

    def __init__(self, design: FixedDesign):
        self.design = d = design
        n, n_y = d.n_states, len(d.y_max)
        offsets = {"x": 0, "e": n, "u": n + n_y}
        self._C = _StepMatrix(d.innovation, offsets)
        self._fused = _StepMatrix(d.fused, offsets)
        self._M = _StepMatrix([d.correct], offsets)
        self._S = _matrix(d.rest, "y", n_y)
        self._Ss = np.array([r.shift for r in d.rest], dtype=np.int64)
        self._g = np.array(d.e_gain, dtype=np.int64)
        self._xmax = np.array(d.x_max, dtype=np.int64)
        self._emax = np.array(d.e_max, dtype=np.int64)
        self._umax = np.array(d.u_max, dtype=np.int64)
        self._ymax = np.array(d.y_max, dtype=np.int64)
        self.init()

    def init(self):
        self.x = np.zeros(self.design.n_states, dtype=np.int64)
        self.status = 0

    def _saturate(self, value, limit):
        clipped = np.clip(value, -limit, limit)
        if np.any(clipped != value):
            self.status |= STATUS["STATE"]
        return clipped

    def _within(self, y):
        return bool(np.all((y <= self._ymax) & (y >= -self._ymax)))

    def init_from(self, *y):
        self.init()
        y = np.array(y, dtype=np.int64)
        if not self._within(y):
            self.status = STATUS["RANGE"]
            return
        self.x = self._saturate(_round_shift(self._S @ y, self._Ss), self._xmax)
        self.status = 0   # init_from starts clean (its rest is within the bounds)

    def step(self, *args) -> int:
        n_u = len(self.design.u_max)
        u = np.array(args[:n_u], dtype=np.int64)
        y = np.array(args[n_u:], dtype=np.int64)
        clipped = np.clip(u, -self._umax, self._umax)
        if np.any(clipped != u):
            self.status |= STATUS["INPUT"]
        u = clipped
        signals = np.concatenate([self.x, np.zeros(len(y), dtype=np.int64), u])
        if self._within(y):
            e = (y << self._g) - self._C(signals)
            clipped = np.clip(e, -self._emax, self._emax)
            if np.any(clipped != e):
                self.status |= STATUS["STATE"]
            e = clipped
        else:
            self.status |= STATUS["RANGE"]
            e = np.zeros(len(y), dtype=np.int64)
        n = self.design.n_states
        signals[n:n + len(e)] = e
        i = self.design.estimate_state
        estimate = self.x[i] + self._M(signals)[0]
        delta = self._fused(signals)
        self.x = self._saturate(self.x + delta, self._xmax)
        if self.design.random_walk:
            return int(self.x[i])
        return int(self._saturate(estimate, self._xmax[i]))

    def run(self, columns) -> np.ndarray:
        """Estimates of a run, rows ``[inputs..., counts...]`` (int)."""
        columns = np.asarray(columns, dtype=np.int64)
        return np.array([self.step(*row) for row in columns], dtype=np.int64)


# --------------------------------------------------------------------------- EFO


@dataclass(frozen=True)
class FixedEFO:
    """The integer EFO: one Q filter per measured signal in Q formats of its
    counts, the estimate in the Kalman filter's format (see
    :func:`fixed_efo_design`).

    ``xi`` is flattened ``j * order + i`` (measured signal ``j``, filter state
    ``i``), each in ``y_lsb[j] / 2**xi_gain``; ``rest`` the integer ``c`` with
    ``xi = c y`` at rest for constant counts ``y`` (``2**xi_gain`` for the
    filtered signal, 0 for its derivatives). The rows run on the deviations
    from rest ``d = xi - c y`` (kind ``"x"``) and the counts (``"y"``):
    ``filter`` is a :class:`StepRow` per state (its change over one sample),
    ``estimate`` the estimate's row from the old deviations and the counts.
    """

    order: int
    y_lsb: tuple
    y_max: tuple
    xi_gain: tuple
    xi_lsb: tuple
    xi_max: tuple
    rest: tuple
    d_max: tuple
    est_lsb: float
    est_max: int
    filter: tuple
    estimate: StepRow


def _efo_formats(designs: Designs, kalman: FixedDesign, fail):
    """``(xi_gain, xi_max, rest)`` per flattened state: each Q filter state's l1
    bound from its signal at the count limit, in the finest ``counts /
    2**gain`` that holds it in ``STATE_BITS``; its rest multiple of the counts."""
    from .context import efo_rest
    efo = designs.efo
    gain = BOUND_MARGIN * _l1_gain(efo.Af, efo.bf[:, None])[:, 0]
    r = efo_rest(efo)
    xi_gain, xi_max, rest = [], [], []
    for y_max in kalman.y_max:
        for i in range(efo.order):
            bound = max(float(gain[i]), 2.0**-COUNT_BITS) * y_max
            g = int(np.floor(np.log2(2.0**STATE_BITS / bound)))
            c = r[i] * 2.0**g
            if abs(c - np.round(c)) > 1e-6 * max(1.0, abs(c)):
                fail("a Q filter's rest is not a power-of-two multiple of its signal")
            xi_gain.append(g)
            xi_max.append(min(int(np.floor(bound * 2.0**g)), 2**STATE_BITS))
            rest.append(int(np.round(c)))
    return xi_gain, xi_max, rest


def _efo_signals(designs: Designs, kalman, fail) -> tuple:
    """``(xi_gain, xi_max, rest, lsb, limits, estimate coefficients)`` of the integer
    EFO on the count ranges ``kalman.y_max`` (the estimate's row over the filter
    deviations ``"x"`` and the counts ``"y"``, per unit, before its output LSB)."""
    efo = designs.efo
    order, steps = efo.order, np.array(kalman.y_lsb)
    n_y = len(steps)
    xi_gain, xi_max, rest = _efo_formats(designs, kalman, fail)
    xi_lsb = np.array([steps[j] * 2.0**-xi_gain[j * order + i]
                       for j in range(n_y) for i in range(order)])
    d_max = np.array([xi_max[s] + abs(rest[s]) * kalman.y_max[s // order]
                      for s in range(n_y * order)], dtype=np.int64)
    limits = {"x": d_max, "y": np.array(kalman.y_max, dtype=np.int64)}
    lsb = {"x": xi_lsb, "y": steps}
    r = np.array(rest[:order], dtype=float) * 2.0**-np.array(xi_gain[:order], dtype=float)
    static = efo.G[0] @ r + efo.H[0]
    coefficients = {**{("x", j * order + i): efo.G[0, j, i]
                       for j in range(n_y) for i in range(order)},
                    **{("y", j): static[j] for j in range(n_y)}}
    return xi_gain, xi_max, rest, lsb, limits, coefficients


def _efo_estimate_excess(designs: Designs, y_lsb, y_max, est_lsb) -> int:
    """How many bits coarser the estimate's LSB must be for the integer EFO's
    estimate row (0 without an EFO, or when its design fails for another reason)."""
    if designs.efo is None:
        return 0
    # what the EFO's formats read of the Kalman filter's design
    ranges = SimpleNamespace(y_lsb=tuple(float(v) for v in y_lsb),
                             y_max=tuple(int(v) for v in y_max))

    def fail(message):
        raise DesignError("", "", message)
    try:
        *_, lsb, limits, coefficients = _efo_signals(designs, ranges, fail)
    except DesignError:
        return 0
    terms = [(v * lsb[k][j] / est_lsb, limits[k][j]) for (k, j), v in coefficients.items() if v]
    return max((_excess_bits(a, limit) for a, limit in terms
                if abs(a) * float(limit) >= 2.0**-NEGLIGIBLE_BITS), default=0)


def fixed_efo_design(designs: Designs, kalman: FixedDesign | None = None,
                     path="<design>") -> FixedEFO:
    """The integer EFO of ``designs``, sharing the count ranges and the estimate's
    format of the integer Kalman filter ``kalman`` (designed here when None).

    Each Q filter state's bound is its l1 gain from its signal at the count
    limit (the filter is stable), its format the finest ``counts / 2**g`` that
    holds it in ``STATE_BITS``. The rows run on the deviations from rest, so
    that rounding the coefficients cannot move the filter's DC gain (1) nor
    the static estimate (whose coefficients are then not a difference of the
    large inverse-model terms); the estimate saturates at the Kalman filter's
    ``est_max``.

    Raises
    ------
    DesignError
        Key ``observer.fixed``: a coefficient or a bound the formats cannot hold.
    """
    def fail(message):
        raise DesignError(path, "observer.fixed", message)
    kalman = kalman if kalman is not None else fixed_design(designs, path)
    efo = designs.efo
    order, steps = efo.order, np.array(kalman.y_lsb)
    n_y = len(steps)
    xi_gain, xi_max, rest, lsb, limits, coefficients = _efo_signals(designs, kalman, fail)
    xi_lsb, d_max = lsb["x"], limits["x"]

    def row(out_lsb, coefficients, fail=fail):
        return _step_row({key: v * lsb[key[0]][key[1]] / out_lsb
                          for key, v in coefficients.items() if v}, limits, fail)
    eye = np.eye(order)
    filters = tuple(row(xi_lsb[j * order + i],
                        {("x", j * order + c): (efo.Af - eye)[i, c] for c in range(order)})
                    for j in range(n_y) for i in range(order))

    def estimate_fail(message):
        fail(f"the integer EFO's estimate row: {message}; give a larger full scale in "
             "[observer.fixed] estimate (a coarser estimate LSB)")
    estimate = row(kalman.est_lsb, coefficients, estimate_fail)
    design = FixedEFO(order=order, y_lsb=kalman.y_lsb, y_max=kalman.y_max,
                      xi_gain=tuple(xi_gain), xi_lsb=tuple(float(v) for v in xi_lsb),
                      xi_max=tuple(int(v) for v in xi_max), rest=tuple(rest),
                      d_max=tuple(int(v) for v in d_max), est_lsb=kalman.est_lsb,
                      est_max=kalman.est_max, filter=filters, estimate=estimate)
    return _efo_with_bounds(design, fail)


def _efo_limits(design: FixedEFO) -> dict:
    return {"x": design.d_max, "y": design.y_max}


def _efo_with_bounds(design: FixedEFO, fail) -> FixedEFO:
    """``design`` with each row's bound, refused where it could overflow."""
    limits = _efo_limits(design)

    def step(row):
        return StepRow(row.terms, row.shift, _step_bound(row, limits))
    design = replace(design, filter=tuple(map(step, design.filter)),
                     estimate=step(design.estimate))
    problem = check_efo_bounds(design)
    if problem:
        fail(problem)
    return design


def check_efo_bounds(design: FixedEFO) -> str:
    """:func:`check_bounds` for the integer EFO: "" when no intermediate can overflow.

    The states saturate at ``xi_max <= 2**STATE_BITS``, the accepted counts
    at ``y_max``, so a deviation ``xi - c y`` is within ``d_max`` (below 2**31,
    with ``|c y| <= 2**STATE_BITS`` as well); the rows are checked as the
    Kalman filter's (:func:`_step_problem`).
    """
    limits = _efo_limits(design)
    for kind, values in limits.items():
        if any(not 0 <= int(v) <= 2**31 - 1 for v in values):
            return f"a {kind} bound does not fit 32 bits"
    if any(v > 2**STATE_BITS for v in design.xi_max):
        return "a Q filter state bound exceeds 2**STATE_BITS"
    order = design.order
    if any(abs(c) * design.y_max[s // order] > 2**STATE_BITS for s, c in enumerate(design.rest)):
        return "a Q filter's rest exceeds 2**STATE_BITS"
    for row in (*design.filter, design.estimate):
        problem = _step_problem(row, limits)
        if problem:
            return problem
    if any(int(x) * 2**row.shift + row.bound >= _ACC_LIMIT
           for x, row in zip(design.xi_max, design.filter)):
        return "a filter row with its state folded in can reach beyond 2**62"
    return ""


class FixedEFOReference:
    """The generated ``<name>_efoq_step``, bit for bit (numpy int64).

    ``xi`` holds the Q filter states, ``estimate`` the last estimate,
    ``status`` the flags of :data:`STATUS`; ``step(*y)`` takes the measured
    counts and returns the estimate (``est_lsb``): a sample beyond its
    accepted counts leaves the filters as they are and returns the last
    estimate (``RANGE``).
    """

    def __init__(self, design: FixedEFO):
        self.design = d = design
        n = len(d.xi_max)
        offsets = {"x": 0, "y": n}
        self._filter = _StepMatrix(d.filter, offsets)
        self._estimate = _StepMatrix([d.estimate], offsets)
        self._rest = np.array(d.rest, dtype=np.int64)
        self._signal = np.repeat(np.arange(len(d.y_max)), d.order)
        self._xmax = np.array(d.xi_max, dtype=np.int64)
        self._ymax = np.array(d.y_max, dtype=np.int64)
        self.init()

    def init(self):
        self.xi = np.zeros(len(self.design.xi_max), dtype=np.int64)
        self.estimate = 0
        self.status = 0

    def _within(self, y):
        return bool(np.all((y <= self._ymax) & (y >= -self._ymax)))

    def _saturate(self, value, limit):
        clipped = np.clip(value, -limit, limit)
        if np.any(clipped != value):
            self.status |= STATUS["STATE"]
        return clipped

    def init_from(self, *y):
        """At rest at the counts ``y``: every filter at its signal, the estimate
        the static one."""
        self.init()
        y = np.array(y, dtype=np.int64)
        if not self._within(y):
            self.status = STATUS["RANGE"]
            return
        self.xi = self._rest * y[self._signal]
        self.estimate = int(np.clip(self._estimate(np.concatenate([0 * self.xi, y]))[0],
                                    -self.design.est_max, self.design.est_max))

    def step(self, *y) -> int:
        y = np.array(y, dtype=np.int64)
        if not self._within(y):
            self.status |= STATUS["RANGE"]
            return self.estimate
        signals = np.concatenate([self.xi - self._rest * y[self._signal], y])
        estimate = self._estimate(signals)[0]
        self.xi = self._saturate(self.xi + self._filter(signals), self._xmax)
        self.estimate = int(self._saturate(estimate, self.design.est_max))
        return self.estimate

    def run(self, columns) -> np.ndarray:
        """Estimates of a run, rows of measured counts (int)."""
        columns = np.asarray(columns, dtype=np.int64)
        return np.array([self.step(*row) for row in columns], dtype=np.int64)


def counts(values, lsb) -> np.ndarray:
    """SI values as integer counts of ``lsb`` (nearest; int64)."""
    return np.round(np.asarray(values, float) / np.asarray(lsb, float)).astype(np.int64)


# --------------------------------------------------------------------------- context


def _power_text(lsb: float) -> str:
    """``2^-20`` for a power of two, the shortest double otherwise."""
    exponent = np.log2(lsb)
    return f"2^{int(exponent)}" if exponent == int(exponent) else literal(lsb)


def _bits_text(value: int) -> str:
    """How many bits a bound takes: ``2^41.3``."""
    return f"2^{np.log2(max(int(value), 1)):.1f}"


def _term(kind: str, index: int, c: int, names) -> dict:
    """One printed term: its signal's C variable, the sign of its coefficient
    (``op``: ``+=`` or ``-=``) and its magnitude, short (below ``2**16``) or
    split into ``hi 65536 + lo`` with ``0 <= lo < 65536``."""
    # a trailing underscore: no declared name ends in one (rfsea_gen.reserved)
    var = names[index] if kind == "y" else f"{kind}{index}_"
    magnitude = abs(c)
    return {"kind": kind, "index": index, "var": var, "long": magnitude >> SPLIT_BITS > 0,
            "c": str(c), "op": "-=" if c < 0 else "+=", "mag": str(magnitude),
            "hi": str(magnitude >> SPLIT_BITS), "lo": str(magnitude & (2**SPLIT_BITS - 1))}


def _row_context(row: FixedRow, index: int, names) -> dict:
    """An exact row (init_from): its terms ``(int64_t)c * v`` and one shift."""
    terms = [_term(k, i, c, names) for k, i, c in row.terms]
    return {"index": index, "shift": row.shift, "half": str(1 << (row.shift - 1)),
            "terms": terms, "bound": _bits_text(row.bound)}


def _step_term(kind: str, index: int, c: int, k: int, limit: int, wide_row: bool) -> dict:
    """One step term's C expressions, split (16 x 16 -> 32 products) and wide
    (``(int64_t)m * v``), both ``floor(m w / 2**k)`` with ``m = |c|``; the sign
    is the operator (``+=``, ``-=``)."""
    var, m = f"{kind}{index}_", abs(c)
    high, low = f"{var}h_", f"{var}l_"
    _, partial = _term_parts(c, k, limit)

    def shifted(text, by):
        return f"({text}) >> {by}" if by else text
    if k >= HIGH_ONLY_SHIFT:
        split = wide = shifted(f"(int32_t){m} * {high}", k - SPLIT_BITS)
        form = "high"
    elif k >= SPLIT_BITS:
        split = shifted(f"(int32_t){m} * {high} + (int32_t)(({m}u * (uint32_t){low}) >> 16)",
                        k - SPLIT_BITS)
        form = "full"
    elif k >= 1 and partial + 2**(32 - k) < 2**31:
        split = (f"(int32_t){m} * {high} * INT32_C({2**(SPLIT_BITS - k)})"
                 f" + (int32_t)(({m}u * (uint32_t){low}) >> {k})")
        form = "full"
    else:
        # m vh 2^(16-k) as its two 32-bit words (a 64-bit product by a constant
        # would be folded into an __aeabi_lmul call)
        up = SPLIT_BITS - k
        split = (f"(int64_t)(((int32_t){m} * {high}) >> {32 - up}) * INT64_C(4294967296)"
                 f" + (int64_t)((uint32_t)((int32_t){m} * {high}) << {up})"
                 f" + (int64_t)(({m}u * (uint32_t){low}){f' >> {k}' if k else ''})")
        if not wide_row:
            split = f"(int32_t)({split})"
        form = "full"
    if form == "full":
        wide = shifted(f"(int64_t){m} * {var}", k)
        if not wide_row:
            wide = f"(int32_t)({wide})"
    return {"op": "-=" if c < 0 else "+=", "split": split, "wide": wide, "form": form,
            "var": var, "kind": kind, "index": index}


def _words(value: str, up: int) -> str:
    """``(int64_t)value * 2**up`` for an int32 ``value`` as its two 32-bit words
    (the high one by an arithmetic shift, the low one unsigned: exact, no
    64-bit multiply for the compiler to fold into a helper call)."""
    return (f"(int64_t)({value} >> {32 - up}) * INT64_C(4294967296)"
            f" + (int64_t)((uint32_t){value} << {up})")


def _split_plan(row: StepRow, limits: dict, state=None) -> dict:
    """How the split form of an int64 row keeps most of its sums in int32.

    A term ``floor(m v / 2**k)`` with ``k < 16`` is ``m vh 2**(16-k) + floor(m vl
    / 2**k)``: its ``m vh`` joins the int32 group of its ``k`` (added to the
    int64 accumulator once, as two words), its low part and the whole of every
    term with ``k >= 16`` the int32 partial sum ``p_``; a group or the partial
    takes a term only while its bound stays below 2**31 (otherwise the term
    goes to the accumulator alone). ``state`` ``(expression, bound)`` folds the
    old state into the accumulator (``x 2**shift`` joins the group of
    ``k = 16 - shift``), so the row's result is the new state. Exact integer
    identities throughout: the plan changes the C, not the bits.
    """
    partial, partial_bound, direct, groups = [], 0, [], {}

    def group(up, op, expr, bound):
        entries, total = groups.setdefault(up, ([], [0]))
        if total[0] + bound < 2**31:
            entries.append((op, expr))
            total[0] += bound
        else:
            direct.append(("+=", _words(f"({expr})" if op == "+=" else f"(-({expr}))", up)))
    if state is not None:
        group(row.shift, "+=", state[0], int(state[1]))
    for kind, index, c, k in row.terms:
        m, var = abs(c), f"{kind}{index}_"
        op = "-=" if c < 0 else "+="
        term = _step_term(kind, index, c, k, limits[kind][index], True)
        if k >= SPLIT_BITS:
            pieces = [(term["split"], _term_parts(c, k, limits[kind][index])[0])]
        else:
            group(SPLIT_BITS - k, op, f"(int32_t){m} * {var}h_",
                  m * _high_half(limits[kind][index]))
            if k == 0:
                direct.append((op, f"(int64_t)({m}u * (uint32_t){var}l_)"))
                continue
            pieces = [(f"(int32_t)(({m}u * (uint32_t){var}l_) >> {k})", 2**(32 - k))]
        for expr, bound in pieces:
            if partial_bound + bound < 2**31:
                partial.append((op, expr))
                partial_bound += bound
            else:
                direct.append((op, expr))
    return {"partial": partial, "groups": {up: entries for up, (entries, _) in groups.items()
                                           if entries}, "direct": direct}


def _split_lines(plan: dict, half: int, out: str, shift: int) -> list:
    """The C statements of a :func:`_split_plan`."""
    names = ["p_"] * bool(plan["partial"]) + [f"g{up}_" for up in sorted(plan["groups"])]
    # declarations first: C90 compilers (the header's Q_INLINE fallback) need them
    lines = [f"int32_t {', '.join(f'{n} = 0' for n in names)};"] if names else []
    lines.append("int64_t acc_;")
    lines += [f"p_ {op} {expr};" for op, expr in plan["partial"]]
    parts = [f"INT64_C({half})"] + ["p_"] * bool(plan["partial"])
    for up, entries in sorted(plan["groups"].items()):
        lines += [f"g{up}_ {op} {expr};" for op, expr in entries]
        parts.append(_words(f"g{up}_", up))
    lines.append(f"acc_ = {' + '.join(parts)};")
    lines += [f"acc_ {op} {expr};" for op, expr in plan["direct"]]
    lines.append(f"{out} = acc_ >> {shift};")
    return lines


def _step_row_context(row: StepRow, index: int, limits: dict, state=None) -> dict:
    """A step row's C: the wide form's terms, the split form's statements. An
    int64 row of the fused update folds ``state`` ``(expression, bound)`` in:
    its result is then the new state (``folded``)."""
    terms = [_step_term(k, i, c, s, limits[k][i], row.wide) for k, i, c, s in row.terms]
    acc = "int64_t" if row.wide else "int32_t"
    half = 1 << (row.shift - 1)
    folded = bool(row.wide and state is not None and row.terms)
    init = f"INT{acc[3:5]}_C({half})"
    if folded:
        init = f"(int64_t){state[0]} * INT64_C({2**row.shift}) + {init}"
    context = {"index": index, "shift": row.shift, "terms": terms, "acc": acc, "half": init,
               "bound": _bits_text(row.bound), "folded": folded, "split_lines": []}
    context["words"] = 0   # the int64 additions of the split form
    if row.wide:
        plan = _split_plan(row, limits, state if folded else None)
        context["split_lines"] = _split_lines(plan, half, "{out}", row.shift)
        context["words"] = len(plan["groups"]) + bool(plan["partial"]) + len(plan["direct"])
    return context


def _halves(rows, kinds, value=None) -> list:
    """The signals of the given kinds the rows multiply, with the halves they use:
    ``{"var", "index", "low", "high_only", "value"}``: whether a term multiplies
    its low half (split products only), whether a high-only term uses its high
    half, and the C expression of the signal (``value(kind, index)``)."""
    used = {}
    for row in rows:
        for t in row["terms"]:
            if t["kind"] in kinds:
                forms = used.setdefault((t["kind"], t["index"]), set())
                forms.add(t["form"])
    return [{"var": f"{k}{i}_", "index": i, "low": "full" in forms, "high_only": "high" in forms,
             "value": value(k, i) if value else ""}
            for (k, i), forms in sorted(used.items())]


def fixed_context(designs: Designs, derivation) -> dict:
    """The integer header's context: a plain dict, keys sorted, every number printed.

    It goes under the key ``q`` of :func:`rfsea_gen.context.context`'s dict
    for ``templates/observer_q.h.j2`` (which also reads ``prefix``,
    ``PREFIX`` and ``name`` from there). Rows are unrolled, nonzeros only;
    each term names its C variable (``x<i>``, ``e<j>``, ``u<j>`` or the
    measured name) and prints its coefficient whole (``c``) and split
    (``hi``, ``lo``).
    """
    topology = derivation.topology
    d = fixed_design(designs, topology.path)
    m = designs.model
    units = {k: comment_text(v) for k, v in m.units.items()}
    # the Kalman filter's states (the observer model's, fewer after a reduction)
    states = designs.kalman.states or m.states
    state_units = [comment_text(u) for u in (designs.kalman.state_units
                                             or derivation.state_units)]
    measured = list(m.outputs)
    est = d.estimate_state
    q = {
        "n": d.n_states,
        "random_walk": d.random_walk,
        "count_bits": COUNT_BITS, "target_count_bits": TARGET_COUNT_BITS,
        "state_bits": STATE_BITS, "coeff_bits": COEFF_BITS, "split_bits": SPLIT_BITS,
        "negligible_bits": NEGLIGIBLE_BITS,
        "bound_margin": f"{BOUND_MARGIN:g}", "input_share": f"{INPUT_SHARE:g}",
        "status": [{"name": k, "value": f"{v}u"} for k, v in sorted(STATUS.items(),
                                                                     key=lambda kv: kv[1])],
        "states": [{"index": i, "name": s, "NAME": s.upper(), "unit": state_units[i],
                    "lsb": literal(d.x_lsb[i]), "lsb_text": _power_text(d.x_lsb[i]),
                    "max": str(d.x_max[i]), "max_si": literal(d.x_max[i] * d.x_lsb[i])}
                   for i, s in enumerate(states)],
        "inputs": [{"index": j, "name": u, "NAME": u.upper(), "unit": units[u],
                    "lsb": literal(d.u_lsb[j]), "lsb_text": _power_text(d.u_lsb[j]),
                    "max": str(d.u_max[j]), "full_scale": literal(d.input_full_scale[j]),
                    "given": u in designs.spec.fixed_inputs}
                   for j, u in enumerate(m.inputs)],
        "outputs": [{"index": j, "name": y, "NAME": y.upper(), "unit": units[y],
                     "lsb": literal(d.y_lsb[j]), "max": str(d.y_max[j]),
                     "max_bits": _bits_text(d.y_max[j]),
                     "gain": d.e_gain[j], "scale": str(2**d.e_gain[j]),
                     "e_lsb": literal(d.e_lsb[j]), "e_max": str(d.e_max[j])}
                    for j, y in enumerate(measured)],
        "estimate": {"name": m.estimated[0], "unit": units[m.estimated[0]], "state": est,
                     "lsb": literal(d.est_lsb), "lsb_text": _power_text(d.est_lsb),
                     "max": str(d.est_max), "full_scale": literal(d.est_max * d.est_lsb),
                     "given": designs.spec.fixed_estimate is not None},
        "rest": [_row_context(r, i, measured) for i, r in enumerate(d.rest)],
        "largest_accumulator": _bits_text(max(r.bound for r in _step_rows(d))),
        "int32_rows": sum(not r.wide for r in _step_rows(d)),
        "int64_rows": sum(r.wide for r in _step_rows(d)),
        "guard_bits": GUARD_BITS, "high_only_shift": HIGH_ONLY_SHIFT,
    }
    limits = _signal_bounds(d)
    q["innovation"] = [_step_row_context(r, j, limits) for j, r in enumerate(d.innovation)]
    q["fused"] = [_step_row_context(r, i, limits, (f"kf->x[{i}]", d.x_max[i]))
                  for i, r in enumerate(d.fused)]
    q["correct"] = _step_row_context(d.correct, est, limits)
    step = [*q["innovation"], *q["fused"], q["correct"]]
    q["int64_additions"] = sum(r["words"] for r in step)
    q["full_terms"] = sum(t["form"] == "full" for r in step for t in r["terms"])
    q["high_terms"] = sum(t["form"] == "high" for r in step for t in r["terms"])
    q["split_x"] = _halves(step, ("x",), lambda k, i: f"kf->x[{i}]")
    q["split_e"] = _halves([*q["fused"], q["correct"]], ("e",))
    q["split_u"] = _halves(q["fused"], ("u",))
    # the integer EFO only with a float one
    q["efo"] = (None if designs.efo is None
                else _efo_context(designs, d, topology.path, measured))
    return _sorted(q)


def _efo_context(designs: Designs, kalman: FixedDesign, path, measured) -> dict:
    """The integer EFO's part of the context (``q.efo``)."""
    d = fixed_efo_design(designs, kalman, path)
    limits = _efo_limits(d)
    order = d.order

    def deviation(kind, index):
        if kind == "y":
            return measured[index]
        c = d.rest[index]
        y = measured[index // order]
        return f"efo->xi[{index}] - {y} * INT32_C({c})" if c else f"efo->xi[{index}]"
    filters = [_step_row_context(r, s, limits, (f"efo->xi[{s}]", d.xi_max[s]))
               for s, r in enumerate(d.filter)]
    estimate = _step_row_context(d.estimate, 0, limits)
    rows = [*filters, estimate]
    return {
        "order": order, "n": len(d.xi_max),
        "states": [{"index": s, "signal": measured[s // order], "derivative": s % order,
                    "gain": d.xi_gain[s], "max": str(d.xi_max[s]), "rest": str(d.rest[s]),
                    "max_si": literal(d.xi_max[s] * d.xi_lsb[s]), "lsb": literal(d.xi_lsb[s])}
                   for s in range(len(d.xi_max))],
        "filter": filters, "estimate": estimate,
        "halves": _halves(rows, ("x", "y"), deviation),
        "rest_halves": _halves([estimate], ("x", "y"),
                               lambda k, i: measured[i] if k == "y" else "0"),
        "largest_accumulator": _bits_text(max(r.bound for r in (*d.filter, d.estimate))),
        "int32_rows": sum(not r.wide for r in (*d.filter, d.estimate)),
        "int64_rows": sum(r.wide for r in (*d.filter, d.estimate)),
        "int64_additions": sum(r["words"] for r in rows),
        "full_terms": sum(t["form"] == "full" for r in rows for t in r["terms"]),
        "high_terms": sum(t["form"] == "high" for r in rows for t in r["terms"]),
    }
