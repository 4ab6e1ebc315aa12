"""Integer-only Kalman filter: fixed-point formats, integer matrices and their proof.

For cores without an FPU (Cortex-M0/M0+, M3) the steady-state Kalman filter
of :mod:`rfsea_gen.observers` runs in integers: ``fixed_design`` chooses the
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
its full scale. Defaults: the estimate's full scale is the static estimate at
the count limits (the EFO's ``s^0`` row); an input's, the one whose steady
effect on the estimate is that full scale, cut to ``INPUT_SHARE`` of any
state's format.

Arithmetic. A new state is the old one plus one row over ``(Ad - I)``,
``Ad M`` and ``Bd`` (the identity stays exact, the coefficients carry only
the change per sample): ``(sum_j c_j v_j + 2**(s-1)) >> s`` (round half up,
one shift per row, every coefficient with at least ``SIGNIFICANT_BITS``
bits), saturated into 32 bits. In C every 32-bit signal is split as ``v =
vh 65536 + vl`` and every coefficient's magnitude likewise when it exceeds
16 bits, so every product is 16 x 16 -> 32 bits (one Cortex-M0 ``MULS``);
the products are summed exactly in int64, so the result is the exact sum's
rounding, which :class:`FixedKalman` computes with int64 matrix products.
:func:`check_bounds` proves from the saturation limits that no sum overflows.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .context import _l1_gain, _sorted, kalman_rest
from .errors import DesignError
from .observers import Designs
from .printing import comment_text, literal
from .topology import DEFAULT_LIMIT_COUNTS

__all__ = ["FixedRow", "FixedDesign", "FixedKalman", "fixed_design", "check_bounds",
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
#: A coefficient within 2**COEFF_BITS - 1 is "short" (two products in C).
COEFF_BITS = 16
#: Coefficients keep at least this many significant bits; the largest of a
#: row at most LONG_BITS; terms below 2**-NEGLIGIBLE_BITS LSB are left out.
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
    innovation: tuple     # FixedRow per output, over "x"
    fused: tuple          # FixedRow per state: the change over one sample
    correct: FixedRow     # the estimated state's correction M E, over "e"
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


def _full_scales(designs: Designs, y_range: np.ndarray, est: int):
    """``(estimate, inputs)``: the full scales, from ``[observer.fixed]`` or derived.

    The estimate's default is the static estimate at the count limits (or, for
    a model without one, the estimated state's l1 bound there); an input's,
    the one whose steady effect on the estimate equals that full scale (the
    DC gain of the filter from the input to the estimated state), or, for an
    input with no steady effect, 1 in its unit.
    """
    spec, kf, m = designs.spec, designs.kalman, designs.model
    estimate = spec.fixed_estimate
    if estimate is None:
        estimate = float(np.abs(designs.efo.static_row) @ y_range)
        if not estimate > 0:
            estimate = float(_l1_gain(_phi(kf), kf.Ad @ kf.M)[est] @ y_range)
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
    gain_y = BOUND_MARGIN * _l1_gain(phi, kf.Ad @ kf.M) * steps   # per count
    gain_u = BOUND_MARGIN * _l1_gain(phi, kf.Bd) if kf.Bd.size else np.zeros((len(phi), 0))
    capacity = 2.0**STATE_BITS * x_lsb
    sensors = _sensor_counts(designs)
    bits = np.full(len(steps), COUNT_BITS)
    while True:
        y_max = np.minimum(np.minimum(sensors, 2.0**bits), 2.0**31 - 1)
        estimate, inputs = _full_scales(designs, y_max * steps, est)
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
                 f"{designs.model.states[worst]} beyond its 32-bit format; give smaller full "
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
    x_max = np.floor(bound / x_lsb).astype(np.int64)
    u_lsb = np.array([_power_of_two_lsb(b) for b in input_fs])
    u_max = np.floor(input_fs / u_lsb).astype(np.int64) if n_u else np.zeros(0, np.int64)
    e_gain, e_lsb, e_max = _innovation_formats(kf, steps, y_max, x_max * x_lsb)
    limits = {"x": x_max, "e": e_max, "u": u_max, "y": y_max}
    lsb = {"x": x_lsb, "e": e_lsb, "u": u_lsb, "y": steps}
    S = kalman_rest(kf, steps)

    def row(out_lsb, blocks):
        """The quantised row of (kind, matrix row) blocks, in ``out_lsb``."""
        return _quantised_row({(kind, j): v * lsb[kind][j] / out_lsb
                               for kind, values in blocks for j, v in enumerate(values) if v},
                              limits, fail)
    innovation = tuple(row(e_lsb[j], [("x", kf.C[j])]) for j in range(len(steps)))
    fused = tuple(row(x_lsb[i], [("x", (kf.Ad - np.eye(n))[i]), ("e", (kf.Ad @ kf.M)[i]),
                                 ("u", kf.Bd[i])]) for i in range(n))
    correct = row(x_lsb[est], [("e", kf.M[est])])
    rest = tuple(row(x_lsb[i], [("y", S[i])]) for i in range(n))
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
    """``sum |c| max|v|`` in exact integers: the largest |accumulator| of the row."""
    return sum(abs(c) * int(limits[kind][index]) for kind, index, c in row.terms)


def _with_bounds(design: FixedDesign, fail) -> FixedDesign:
    """``design`` with each row's accumulator bound, refused where it could overflow."""
    limits = _signal_bounds(design)

    def bounded(row):
        return FixedRow(row.terms, row.shift, _row_bound(row, limits))
    design = replace(design, innovation=tuple(map(bounded, design.innovation)),
                     fused=tuple(map(bounded, design.fused)), correct=bounded(design.correct),
                     rest=tuple(map(bounded, design.rest)))
    problem = check_bounds(design)
    if problem:
        fail(problem)
    return design


def _split_bound(row: FixedRow) -> int:
    """The largest |hh 2**32| + |mid 2**16| + |low| of the C step's three accumulators.

    A coefficient is applied as its sign and magnitude ``|c| = ch 65536 + cl``
    (``0 <= cl < 65536``). A short one (``ch = 0``) adds ``cl vh`` to mid and
    ``cl vl`` to low; a long one also ``ch vh`` to hh and ``ch vl`` to mid,
    with ``-2**15 <= vh < 2**15`` and ``0 <= vl < 2**16``: every product fits
    32 bits (``cl vh`` as a signed, ``cl vl`` as an unsigned one, since
    ``ch < 2**(LONG_BITS - 16)``).
    """
    half, low = 2**(SPLIT_BITS - 1), 2**SPLIT_BITS - 1
    hh = mid = lo = 0
    for _, _, c in row.terms:
        ch, cl = abs(c) >> SPLIT_BITS, abs(c) & low
        hh += ch * half
        mid += ch * low + cl * half
        lo += cl * low
    return hh * 2**(2 * SPLIT_BITS) + mid * 2**SPLIT_BITS + lo


def _high_bound(row: FixedRow) -> int:
    """The largest |sum of ch vh| of a row (its high accumulator)."""
    return sum((abs(c) >> SPLIT_BITS) * 2**(SPLIT_BITS - 1) for _, _, c in row.terms)


def _cross_bound(row: FixedRow) -> int:
    """The largest |sum of ch vl| of a row (its high-coefficient, low-signal sum)."""
    return sum((abs(c) >> SPLIT_BITS) * (2**SPLIT_BITS - 1) for _, _, c in row.terms)


def check_bounds(design: FixedDesign) -> str:
    """Why an intermediate of the step could overflow, or "" when none can.

    Every signal is bounded by its saturation (states ``x_max``, inputs
    ``u_max``, innovations ``e_max``, counts ``y_max``, all below 2**31), every
    coefficient by ``2**LONG_BITS``; so each 16x16 half product fits 32
    bits (:func:`_split_bound`), each row's accumulator is at most ``sum |c| max|v|`` (checked below
    ``2**62``, so adding the rounding term cannot overflow int64), and a new
    state, ``|x| + |row| / 2**s + 1``, fits int64 before its saturation.
    """
    limits = _signal_bounds(design)
    for kind, values in limits.items():
        if any(not 0 <= int(v) <= 2**31 - 1 for v in values):
            return f"a {kind} bound does not fit 32 bits"
    if any(v > 2**STATE_BITS for v in design.x_max):
        return "a state bound exceeds 2**STATE_BITS"
    rows = [*design.innovation, *design.fused, design.correct, *design.rest]
    for row in rows:
        if any(abs(c) >= 2**LONG_BITS for _, _, c in row.terms):
            return f"a coefficient exceeds {LONG_BITS} bits"
        if not 1 <= row.shift <= 62:
            return f"a shift of {row.shift} is outside 1..62"
        if _row_bound(row, limits) >= _ACC_LIMIT:
            return f"a row's accumulator can reach {_row_bound(row, limits)}, beyond 2**62"
    for row in (*design.innovation, *design.fused, design.correct):
        if _split_bound(row) >= _ACC_LIMIT:
            return f"a row's split accumulators can reach {_split_bound(row)}, beyond 2**62"
    for j, g in enumerate(design.e_gain):
        if design.y_max[j] * 2**g + design.innovation[j].bound // 2**design.innovation[j].shift + 1 >= _ACC_LIMIT:
            return "an innovation can overflow 64 bits"
    return ""


# --------------------------------------------------------------------------- reference


def _round_shift(total, shift):
    """Round half up: ``(total + 2**(shift-1)) >> shift`` (arithmetic shift)."""
    return (total + (np.int64(1) << np.int64(shift - 1))) >> np.int64(shift)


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
        n, n_y, n_u = d.n_states, len(d.y_max), len(d.u_max)
        self._C = _matrix(d.innovation, "x", n)
        self._Cs = np.array([r.shift for r in d.innovation], dtype=np.int64)
        self._A = _matrix(d.fused, "x", n)
        self._K = _matrix(d.fused, "e", n_y)
        self._B = _matrix(d.fused, "u", n_u)
        self._s = np.array([r.shift for r in d.fused], dtype=np.int64)
        self._M = _matrix([d.correct], "e", n_y)[0]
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
        if self._within(y):
            e = (y << self._g) - _round_shift(self._C @ self.x, self._Cs)
            clipped = np.clip(e, -self._emax, self._emax)
            if np.any(clipped != e):
                self.status |= STATUS["STATE"]
            e = clipped
        else:
            self.status |= STATUS["RANGE"]
            e = np.zeros(len(y), dtype=np.int64)
        i = self.design.estimate_state
        estimate = self.x[i] + _round_shift(self._M @ e, self.design.correct.shift)
        delta = _round_shift(self._A @ self.x + self._K @ e + self._B @ u, self._s)
        self.x = self._saturate(self.x + delta, self._xmax)
        if self.design.random_walk:
            return int(self.x[i])
        return int(self._saturate(estimate, self._xmax[i]))

    def run(self, columns) -> np.ndarray:
        """Estimates of a run, rows ``[inputs..., counts...]`` (int)."""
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
    terms = [_term(k, i, c, names) for k, i, c in row.terms]
    return {"index": index, "shift": row.shift, "half": str(1 << (row.shift - 1)),
            "terms": terms, "long": any(t["long"] for t in terms),
            "short": any(not t["long"] for t in terms), "bound": _bits_text(row.bound),
            # the high products' sum in 32 bits where its bound allows (fewer
            # registers and carries on a Cortex-M0)
            "hh32": _high_bound(row) < 2**31, "hl32": _cross_bound(row) < 2**31}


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
    state_units = [comment_text(u) for u in derivation.state_units]
    measured = list(m.outputs)
    est = d.estimate_state
    q = {
        "n": d.n_states,
        "random_walk": d.random_walk,
        "count_bits": COUNT_BITS, "target_count_bits": TARGET_COUNT_BITS,
        "state_bits": STATE_BITS, "coeff_bits": COEFF_BITS, "split_bits": SPLIT_BITS,
        "significant_bits": SIGNIFICANT_BITS, "long_bits": LONG_BITS,
        "negligible_bits": NEGLIGIBLE_BITS,
        "bound_margin": f"{BOUND_MARGIN:g}", "input_share": f"{INPUT_SHARE:g}",
        "status": [{"name": k, "value": f"{v}u"} for k, v in sorted(STATUS.items(),
                                                                     key=lambda kv: kv[1])],
        "states": [{"index": i, "name": s, "NAME": s.upper(), "unit": state_units[i],
                    "lsb": literal(d.x_lsb[i]), "lsb_text": _power_text(d.x_lsb[i]),
                    "max": str(d.x_max[i]), "max_si": literal(d.x_max[i] * d.x_lsb[i])}
                   for i, s in enumerate(m.states)],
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
        "innovation": [_row_context(r, j, measured) for j, r in enumerate(d.innovation)],
        "fused": [_row_context(r, i, measured) for i, r in enumerate(d.fused)],
        "correct": _row_context(d.correct, est, measured),
        "rest": [_row_context(r, i, measured) for i, r in enumerate(d.rest)],
        "long_terms": sum(abs(t[2]) >> SPLIT_BITS > 0
                          for r in (*d.innovation, *d.fused, d.correct) for t in r.terms),
        "short_terms": sum(abs(t[2]) >> SPLIT_BITS == 0
                           for r in (*d.innovation, *d.fused, d.correct) for t in r.terms),
        "split_x": _used(("x",), (*d.innovation, *d.fused, d.correct)),
        "split_e": _used(("e",), (*d.fused, d.correct)),
        "split_u": _used(("u",), d.fused),
        "largest_accumulator": _bits_text(max(r.bound for r in
                                              (*d.innovation, *d.fused, d.correct, *d.rest))),
    }
    return _sorted(q)


def _used(kinds, rows) -> list:
    """The C variables of the given kinds that some row multiplies, in order."""
    used = sorted({(k, i) for r in rows for k, i, _ in r.terms if k in kinds})
    return [f"{k}{i}_" for k, i in used]
