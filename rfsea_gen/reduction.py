"""Observer models: the first-order model an observer is designed on, and its reductions.

The numeric :class:`~rfsea_gen.model.Model` is the full model the plant
simulation integrates. An observer is designed on a :class:`StateSpace`:
the full augmented model, or a reduction of it that the sample rate and the
sensors call for (unobservable rigid-body modes that do not reach the
estimated inputs left out, parasitic fast modes residualised). Each
reduction keeps the map back to the full model's states and says, in one
line per step, what it dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la

from .errors import DesignError
from .printing import state_combination

__all__ = ["StateSpace", "full_state_space", "observer_state_space", "reduction_cutoff_hz",
           "fast_modes", "FastMode", "AUTO_FRACTION", "reduced_process_noise"]

#: Without ``[observer] reduce_above_hz``, the modes at or above this fraction
#: of the sample rate are residualised: ``f >= fs/4``, i.e. ``|lambda| T >= pi/2``,
#: fewer than four samples per period, where the discretised mode is no longer
#: resolved (the threshold the sample-time check has always used).
AUTO_FRACTION = 0.25
#: Largest norm of the Sylvester solution that separates the slow and the
#: fast invariant subspaces (in balanced coordinates): beyond it the two
#: subspaces are nearly parallel (modes clustered at the cut-off) and the
#: residualised model would be ill-conditioned.
MAX_SEPARATION = 1e6


@dataclass(frozen=True)
class StateSpace:
    """``x' = A x + B u``, ``y = C x + D u`` (continuous time), the model an observer uses.

    ``x`` holds the plant states then the estimated inputs (as constant
    states, last); ``u`` the known inputs; ``y`` the measured outputs.
    ``basis`` maps this model's state to the full model's augmented state
    (``x_full ~= basis @ x``, exact for the identity reduction; on the slow
    manifold for a residualised one). ``notes`` has one line per reduction
    step, in the topology's names (what was dropped, and why).
    ``projection`` is the left inverse the other way (``projection @ basis =
    I``): what a reduction does to whatever enters the full state, inputs and
    process noise alike (``B = projection @ B_full``); None stands for the
    pseudo-inverse of ``basis`` (:meth:`left_inverse`).
    """

    states: tuple
    state_units: tuple
    inputs: tuple
    estimated: tuple
    outputs: tuple
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    basis: np.ndarray
    notes: tuple = field(default=())
    projection: np.ndarray | None = None

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def left_inverse(self) -> np.ndarray:
        """``projection``, or the pseudo-inverse of ``basis`` without one."""
        return self.projection if self.projection is not None else np.linalg.pinv(self.basis)

    @property
    def estimated_rows(self) -> tuple:
        """Indices of the estimated inputs among ``states`` (the last ones)."""
        n, k = self.n_states, len(self.estimated)
        return tuple(range(n - k, n))


def full_state_space(model) -> StateSpace:
    """The full augmented model of a :class:`~rfsea_gen.model.Model`, unreduced."""
    n_x = model.A.shape[0]
    return StateSpace(states=tuple(model.states), state_units=tuple(model.state_units),
                      inputs=tuple(model.inputs), estimated=tuple(model.estimated),
                      outputs=tuple(model.outputs), A=model.A, B=model.B, C=model.C,
                      D=model.D, basis=np.eye(n_x), projection=np.eye(n_x))


def reduction_cutoff_hz(spec) -> tuple[float, str]:
    """The frequency above which modes are residualised, and why (for the notes).

    ``spec.reduce_above_hz`` when the file gives it, else :data:`AUTO_FRACTION`
    of the sample rate.
    """
    if getattr(spec, "reduce_above_hz", None) is not None:
        return float(spec.reduce_above_hz), "observer.reduce_above_hz"
    rate = 1.0 / spec.sample_time
    return AUTO_FRACTION * rate, f"a quarter of the {rate:.4g} Hz sample rate"


def observer_state_space(model, spec) -> StateSpace:
    """The model an observer is designed on: the modes above the cut-off residualised.

    The cut-off is ``[observer] reduce_above_hz`` or, without it, a quarter of
    the sample rate (:data:`AUTO_FRACTION`). A mode's frequency is its
    eigenvalue's modulus over 2 pi (the undamped natural frequency). Without a
    mode at or above the cut-off this is :func:`full_state_space`.

    Singular perturbation: the plant part of ``A`` (balanced) is brought to a
    sorted real Schur form, slow eigenvalues first, and block-diagonalised by
    a Sylvester equation into invariant slow and fast subspaces
    ``x = V_s z_s + V_f z_f``. The fast part is set to its quasi-static value
    ``z_f = -A_f^-1 B_f u`` for every input (known and estimated), which adds
    a feedthrough to the outputs: of the known inputs into ``D``, of the
    estimated inputs into their columns of ``C``. The DC gain of every
    input-output pair is kept exactly. The slow coordinates are then chosen
    as the full model's own states that the slow subspace determines best
    (pivoted QR on its rows, coordinates with their velocities where the
    count allows), so the reduced states keep the file's names; the
    estimated inputs are always kept. ``basis`` maps the reduced state to the
    full one on the slow manifold (the inputs' quasi-static part left out).

    Raises
    ------
    DesignError
        When the slow and fast subspaces cannot be separated reliably.
    """
    full = full_state_space(model)
    cutoff, why = reduction_cutoff_hz(spec)
    n = model.n_plant_states
    A_p = model.A[:n, :n]
    fast = np.abs(np.linalg.eigvals(A_p)) >= 2 * np.pi * cutoff
    if n == 0 or not np.any(fast):
        return full
    B_all = np.hstack([model.B[:n], model.A[:n, n:]])    # known, then estimated inputs
    D_all = np.hstack([model.D, model.C[:, n:]])
    V_s, W_s, T_s, V_f, W_f, T_f = _separate(A_p, 2 * np.pi * cutoff, model, why)
    masters = _masters(V_s, _state_groups(model))
    P = V_s[masters]
    P_inv = np.linalg.inv(P)
    A_r = P @ T_s @ P_inv
    B_r = P @ W_s @ B_all
    C_r = model.C[:, :n] @ V_s @ P_inv
    D_r = D_all - model.C[:, :n] @ V_f @ np.linalg.solve(T_f, W_f @ B_all)
    basis_p = V_s @ P_inv
    basis_p[masters] = np.eye(len(masters))   # exact: the masters are the states themselves
    return _augmented(model, full, masters, A_r, B_r, C_r, D_r, basis_p, P @ W_s,
                      _notes(model, fast_modes(model, spec), cutoff, why, masters,
                             spec.sample_time))


def _separate(A, wc, model, why):
    """Slow and fast invariant subspaces of ``A``: ``(V_s, W_s, T_s, V_f, W_f, T_f)``
    with ``A V_s = V_s T_s``, ``W_s A = T_s W_s`` (likewise fast) and
    ``[W_s; W_f] = [V_s, V_f]^-1``; slow means ``|lambda| < wc``."""
    _, (scale, _) = la.matrix_balance(A, permute=False, separate=True)
    balanced = A / scale[:, None] * scale[None, :]
    T, U, n_slow = la.schur(balanced, output="real",
                            sort=lambda re, im: abs(complex(re, im)) < wc)
    T11, T12, T22 = T[:n_slow, :n_slow], T[:n_slow, n_slow:], T[n_slow:, n_slow:]
    X = la.solve_sylvester(T11, -T22, -T12) if n_slow else np.zeros((0, len(A)))
    if not np.all(np.isfinite(X)) or np.abs(X).max(initial=0.0) > MAX_SEPARATION:
        raise DesignError(model.path, "observer.reduce_above_hz",
                          f"the modes below and above the cut-off ({why}) are too close to "
                          "separate reliably: move the cut-off between two well-separated "
                          "modes")
    U1, U2 = U[:, :n_slow], U[:, n_slow:]
    V_s = scale[:, None] * U1
    V_f = scale[:, None] * (U1 @ X + U2)
    W_s = (U1.T - X @ U2.T) / scale[None, :]
    W_f = U2.T / scale[None, :]
    return V_s, W_s, T11, V_f, W_f, T22


def _state_groups(model) -> list:
    """Each coordinate's plant states: its position with its velocity, or its
    position alone for a first-order coordinate (no velocity state)."""
    n = model.n_dof
    velocity = model.rate_rows()[:, n:model.n_plant_states]
    groups = [[i] for i in range(n)]
    for k in range(velocity.shape[1]):
        groups[int(np.argmax(np.abs(velocity[:, k])))].append(n + k)
    return groups


def _masters(V_s, groups) -> list:
    """The rows of ``V_s`` (full states) that best determine the slow subspace.

    Rows are compared as directions (each scaled to unit length, so units do
    not matter). Coordinates are picked from the position rows (pivoted QR)
    and kept with their velocities (``x``, ``x_dot``; a first-order
    coordinate has none), as many as make up the slow subspace's dimension;
    when no such choice fits it, or it is ill-conditioned, single states are
    picked. ``groups`` lists each coordinate's states (:func:`_state_groups`).
    """
    n_slow = V_s.shape[1]
    if n_slow == 0:
        return []
    rows = V_s / np.maximum(np.linalg.norm(V_s, axis=1, keepdims=True), 1e-300)
    positions = [g[0] for g in groups]
    _, _, pivots = la.qr(rows[positions].T, pivoting=True, mode="economic")
    masters = []
    for p in pivots:
        if len(masters) + len(groups[p]) <= n_slow:
            masters += groups[p]
        if len(masters) == n_slow:
            break
    if len(masters) == n_slow and np.linalg.cond(rows[sorted(masters)]) < 1e8:
        return sorted(masters)
    _, _, pivots = la.qr(rows.T, pivoting=True, mode="economic")
    return sorted(int(p) for p in pivots[:n_slow])


def _augmented(model, full, masters, A_r, B_r, C_r, D_r, basis_p, projection_p,
               notes) -> StateSpace:
    """The reduced plant with the estimated inputs appended as constant states.

    ``projection_p = P W_s`` maps the full plant state to the reduced one along
    the fast subspace: exactly the map ``B_r`` is made with, so process noise
    on the full state reaches the reduced one as the inputs do."""
    n, k = model.n_plant_states, len(model.inputs)
    n_r, n_e = len(masters), len(model.estimated)
    A = np.zeros((n_r + n_e, n_r + n_e))
    A[:n_r, :n_r], A[:n_r, n_r:] = A_r, B_r[:, k:]
    B = np.vstack([B_r[:, :k], np.zeros((n_e, k))])
    C = np.hstack([C_r, D_r[:, k:]])
    basis = np.zeros((n + n_e, n_r + n_e))
    basis[:n, :n_r], basis[n:, n_r:] = basis_p, np.eye(n_e)
    projection = np.zeros((n_r + n_e, n + n_e))
    projection[:n_r, :n], projection[n_r:, n:] = projection_p, np.eye(n_e)
    rows = list(masters) + list(range(n, n + n_e))
    return StateSpace(states=tuple(full.states[i] for i in rows),
                      state_units=tuple(full.state_units[i] for i in rows),
                      inputs=full.inputs, estimated=full.estimated, outputs=full.outputs,
                      A=A, B=B, C=C, D=D_r[:, :k].copy(), basis=basis, notes=tuple(notes),
                      projection=projection)


def _notes(model, modes, cutoff, why, masters, sample_time) -> list:
    """One line per dropped mode and one on the states kept."""
    notes = []
    for mode in modes:
        kind = "mode" if mode.eigenvalue.imag > 0 else "non-oscillating mode"
        damping = (f", damping ratio {mode.damping_ratio:.3g}" if mode.eigenvalue.imag > 0
                   else "")
        notes.append(f"dropped the {kind} at {mode.hz:.4g} Hz (mostly {mode.coordinate}"
                     f"{damping}): residualised, at or above the cut-off {cutoff:.4g} Hz "
                     f"({why}); {sample_time:g} s samples it {1 / (mode.hz * sample_time):.3g} "
                     "times per period")
    n = model.n_plant_states
    kept = [model.states[i] for i in masters]
    left = [s for i, s in enumerate(model.states[:n]) if i not in masters]
    notes.append(f"the observer's plant states are ({', '.join(kept) or 'none'}); "
                 f"({', '.join(left)}) follow them on the slow manifold")
    return notes


@dataclass(frozen=True)
class FastMode:
    """A mode :func:`observer_state_space` residualises: its frequency (the
    eigenvalue's modulus over 2 pi), damping ratio, the coordinate it mostly
    moves (the largest share of its kinetic energy; a first-order coordinate
    counts what its damper dissipates per radian) and its eigenvalue (the
    one with a non-negative imaginary part)."""

    hz: float
    damping_ratio: float
    coordinate: str
    eigenvalue: complex


def _first_order_damping(model) -> np.ndarray:
    """Each coordinate's own damping ``C_ii`` if it is a first-order coordinate, else 0."""
    first = [model.states.index(name) for name in getattr(model, "first_order", ())]
    out = np.zeros(model.n_dof)
    out[first] = np.abs(np.diag(model.damping))[first]
    return out


def fast_modes(model, spec) -> tuple:
    """The :class:`FastMode` s at or above the reduction's cut-off, slowest first."""
    cutoff, _ = reduction_cutoff_hz(spec)
    n = model.n_plant_states
    eig, vec = np.linalg.eig(model.A[:n, :n])
    inertia = np.abs(np.diag(model.mass))
    # a first-order coordinate has no kinetic energy: its share is what its
    # damper dissipates per radian of the mode, C_ii |lam| |v_i|^2
    friction = _first_order_damping(model)
    modes = []
    for lam, v in zip(eig, vec.T):
        if abs(lam) < 2 * np.pi * cutoff or lam.imag < 0:
            continue                       # slow, or the conjugate of a mode listed
        energy = ((inertia * abs(lam) ** 2 + friction * abs(lam))
                  * np.abs(v[: model.n_dof]) ** 2)
        modes.append(FastMode(hz=abs(lam) / (2 * np.pi), damping_ratio=-lam.real / abs(lam),
                              coordinate=model.states[int(np.argmax(energy))],
                              eigenvalue=complex(lam)))
    return tuple(sorted(modes, key=lambda m: m.hz))


def reduced_process_noise(ss: StateSpace, W: np.ndarray) -> np.ndarray | None:
    """A process-noise intensity ``W`` on ``ss``'s states: as given when it is sized
    to them, projected (``Pi W Pi'``, ``Pi`` = :meth:`StateSpace.left_inverse`) when
    it is sized to the full model's augmented state, else None (the wrong size).

    The projection is the one the reductions apply to the inputs, so a
    ``W = B_full q B_full'`` given on the full state gives the reduced model's
    ``B q B'`` exactly: the noise that drives the residualised fast modes
    drives their quasi-static response only, which the filter leaves out.
    """
    W = np.asarray(W, dtype=float)
    n_x, n_full = ss.n_states, ss.basis.shape[0]
    if W.shape == (n_x, n_x):
        return W
    if W.shape != (n_full, n_full):
        return None
    Pi = ss.left_inverse()
    W_r = Pi @ W @ Pi.T
    return (W_r + W_r.T) / 2


# --------------------------------------------------------------------------- observable part


class UndetectableError(ValueError):
    """An estimated input is not detectable from the outputs: the message names
    the unobservable, non-decaying combination of states it belongs to."""


def _unobservable_subspace(A, C, tol=1e-9) -> np.ndarray:
    """Orthonormal basis of the unobservable subspace of ``(A, C)``.

    The largest A-invariant subspace in the null space of ``C``:
    ``N_0 = ker C``, ``N_{k+1} = {x in N_k : A x in N_k}``, each step an SVD
    (no powers of ``A``, which the states' mixed scales would make useless).
    The states are balanced first, so the tolerance compares like with like.
    """
    n = A.shape[0]
    scale = _state_scales(A, C)
    A_b, C_b = A * scale[None, :] / scale[:, None], C * scale[None, :]
    norm = max(float(np.linalg.norm(A_b, 2)), float(np.linalg.norm(C_b, 2)), 1e-300)
    V = _null_space(C_b, tol * norm, n)
    while V.shape[1]:
        leaving = A_b @ V - V @ (V.T @ A_b @ V)
        Z = _null_space(leaving, tol * norm, V.shape[1])
        if Z.shape[1] == V.shape[1]:
            break
        V = V @ Z
    # back to the states' own coordinates, orthonormal again
    if not V.shape[1]:
        return V
    q, _ = np.linalg.qr(V * scale[:, None])
    return q


def _state_scales(A, C, sweeps=20) -> np.ndarray:
    """Power-of-two state scales ``d`` that balance ``D^-1 A D`` (Osborne's
    iteration on the off-diagonal row and column norms; the outputs' columns
    count with the columns). A state with an empty row or column keeps 1."""
    n = A.shape[0]
    d = np.ones(n)
    off = np.abs(A) * (1 - np.eye(n))
    for _ in range(sweeps):
        changed = False
        for i in range(n):
            col = np.hypot(np.linalg.norm(off[:, i] * d[i] / d), np.linalg.norm(C[:, i]) * d[i])
            row = np.linalg.norm(off[i] * d / d[i])
            if col == 0 or row == 0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(row / col))
            if f != 1.0:
                d[i] *= f
                changed = True
        if not changed:
            break
    return d


def _null_space(M, tol, n) -> np.ndarray:
    if M.size == 0:
        return np.eye(n)
    _, s, vh = np.linalg.svd(M)
    rank = int(np.sum(s > tol))
    return vh[rank:].T


def _non_decaying(A, V, tol=1e-9) -> np.ndarray:
    """Orthonormal basis of the part of the A-invariant subspace ``span V``
    whose modes do not decay (real part >= 0: rigid bodies, random walks)."""
    if not V.shape[1]:
        return V
    A_V = V.T @ A @ V
    # "decaying" against the model's own rates: the rounding of an exact zero
    # eigenvalue is of the order of the largest entry of A, not of A_V
    limit = tol * max(float(np.abs(A).max(initial=0.0)), 1e-300)
    T, Z, sdim = la.schur(A_V, output="real", sort=lambda re, im: re >= -limit)
    return V @ Z[:, :sdim]


def _dropped_states(U, estimated_rows) -> list:
    """Indices of the states to leave out: as many as ``U`` has columns, those
    whose rows of ``U`` determine it best (pivoted QR), never an estimated input."""
    rows = U.copy()
    rows[list(estimated_rows)] = 0.0
    _, _, pivots = la.qr(rows.T, pivoting=True, mode="economic")
    return sorted(int(i) for i in pivots[: U.shape[1]])


def observable_part(ss: StateSpace, tol: float = 1e-9, named=None) -> StateSpace:
    """``ss`` less its unobservable, non-decaying directions (they cannot reach
    the estimated inputs' estimates).

    The unobservable subspace of ``(A, C)`` is computed
    (:func:`_unobservable_subspace`); its decaying modes stay (a Kalman
    filter lets them decay on their own). Its non-decaying part ``U`` (rigid
    bodies no sensor sees: the absolute position under a torque sensor alone)
    is left out: the reduced state is the quotient by ``U``, ``z = L x`` with
    ``L U = 0``, ``x_full ~= basis @ z`` modulo ``U``. Whole physical states
    are dropped where ``U`` is spanned by them (``theta_m`` alone, keeping
    ``theta_m_dot``); otherwise the kept states are counted relative to the
    dropped ones: such a state takes the name of the coordinate it equals,
    from ``named`` (a mapping of names to rows over ``ss``'s states, e.g. a
    spring deflection ``x_s = x_l - theta_m/N``, and its ``x_s_dot``), or
    else ``<name>_rel``; a note gives the combination.

    Raises
    ------
    UndetectableError
        When an unobservable, non-decaying direction has a component on an
        estimated input: that input cannot be estimated from these outputs.
    """

    n = ss.n_states
    U = _non_decaying(ss.A, _unobservable_subspace(ss.A, ss.C, tol), tol)
    if not U.shape[1]:
        return ss
    # rounding of a residualised model (a rigid-body eigenvalue of 4e-11, not
    # 0) leaves entries of ~1e-11 on states the direction does not involve;
    # they would make those states "relative" to the dropped ones
    U = np.where(np.abs(U) < tol * np.abs(U).max(axis=0, keepdims=True), 0.0, U)
    est = list(ss.estimated_rows)
    on_estimated = U[est]
    if np.linalg.norm(on_estimated) > 1e-6:
        _, _, vh = np.linalg.svd(on_estimated)
        direction = U @ vh[0]
        raise UndetectableError(f"a mode that does not decay, in the direction "
                                f"{state_combination(direction, ss.states)}, is invisible to them")
    dropped = _dropped_states(U, est)
    kept = [i for i in range(n) if i not in dropped]
    S = np.eye(n)[:, kept]
    # L: the left inverse of S along U ([S U] is invertible: the pivoted QR chose
    # dropped rows on which U is nonsingular)
    L = np.linalg.inv(np.hstack([S, U]))[: len(kept)]
    L[np.abs(L) < 1e-12 * np.abs(L).max()] = 0.0
    relative = [not np.allclose(L[r], S[:, r], rtol=0, atol=1e-12) for r in range(len(kept))]
    names = tuple(_relative_name(L[r], ss.states[i], named or {}, ss.states) if rel
                  else ss.states[i] for r, (i, rel) in enumerate(zip(kept, relative)))
    A = L @ ss.A @ S
    A[np.abs(A) < 1e-15 * max(np.abs(ss.A).max(), 1e-300)] = 0.0
    notes = list(ss.notes)
    left_out = ", ".join(ss.states[i] for i in dropped)
    notes.append(f"left out {left_out}: not observable from ({', '.join(ss.outputs)}) and "
                 f"it does not reach {', '.join(ss.estimated)}")
    for r, (i, rel) in enumerate(zip(kept, relative)):
        if rel:
            notes.append(f"the filter's state {names[r]} is {state_combination(L[r], ss.states)}: "
                         f"{ss.states[kept[r]]} counted relative to the left-out "
                         f"{left_out}")
    return StateSpace(states=names, state_units=tuple(ss.state_units[i] for i in kept),
                      inputs=ss.inputs, estimated=ss.estimated, outputs=ss.outputs,
                      A=A, B=L @ ss.B, C=ss.C @ S, D=ss.D, basis=ss.basis @ S,
                      notes=tuple(notes), projection=L @ ss.left_inverse())


def _relative_name(row, name, named, taken) -> str:
    """The name of the state ``row @ x``: a coordinate of ``named`` it equals,
    else ``<name>_rel``."""
    for candidate, other in named.items():
        other = np.asarray(other, dtype=float)
        scale = max(float(np.abs(other).max(initial=0.0)), 1e-300)
        if candidate not in taken and np.allclose(row, other, rtol=0, atol=1e-9 * scale):
            return candidate
    return f"{name}_rel"


__all__ += ["observable_part", "UndetectableError"]
