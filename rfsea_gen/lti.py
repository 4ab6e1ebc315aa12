"""Discrete linear recursions ``x[k+1] = Phi x[k] + g[k]``, one run or a batch of runs.

Every linear part of a simulation (an exactly discretised plant, a Kalman
filter, an EFO) is such a recursion once its inputs are known in advance.
The drive ``g`` is formed for all samples at once with numpy; only the
recursion itself steps through the samples. It does so in blocks of
``BLOCK`` samples (``BATCH_BLOCK`` with one ``Phi`` per run), each one matrix product with the lifted matrices
``[Phi; Phi^2; ...]`` and the block-Toeplitz matrix of the drive, so a run of
N samples costs about ``N / BLOCK`` numpy calls rather than ``N``.

A batch is a leading axis: ``g`` of shape ``(D, N, n)`` runs ``D``
recursions, with one ``Phi`` for all of them or one per run
(``(D, n, n)``), as a Monte Carlo study over plants needs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BLOCK", "BATCH_BLOCK", "recurse", "lifted"]

#: Samples per lifted block: long enough to amortise the numpy call, short
#: enough that ``Phi^BLOCK`` of a marginally stable plant stays well scaled.
BLOCK = 32
#: Samples per block when every run has its own ``Phi``: the lifted matrices
#: are then one per run, and their size grows with the square of the block.
BATCH_BLOCK = 8


def lifted(Phi: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``(P, T)`` of an ``m``-sample block: ``X = P x0 + T G``.

    For a block of drives ``G = [g0; ...; g_{m-1}]`` (stacked) and the state
    ``x0`` at its start, the states ``X = [x1; ...; x_m]`` are ``P @ x0 +
    T @ G``, with ``P = [Phi; ...; Phi^m]`` and ``T`` lower block-Toeplitz
    with blocks ``Phi^(i-j)``. ``Phi`` may carry a leading batch axis.
    """
    n = Phi.shape[-1]
    powers = [np.broadcast_to(np.eye(n), Phi.shape)]
    for _ in range(m):
        powers.append(Phi @ powers[-1])
    powers = np.stack(powers)                        # (m + 1, ..., n, n)
    P = np.concatenate(list(powers[1:]), axis=-2)
    lag = np.arange(m)[:, None] - np.arange(m)[None]
    blocks = powers[np.clip(lag, 0, m)] * (lag >= 0)[(...,) + (None,) * (Phi.ndim)]
    # (m, m, ..., n, n) -> (..., m, n, m, n) -> (..., m n, m n)
    batch = Phi.ndim - 2
    order = tuple(range(2, 2 + batch)) + (0, 2 + batch, 1, 3 + batch)
    T = blocks.transpose(order).reshape(Phi.shape[:-2] + (m * n, m * n))
    return P, T


def recurse(Phi: np.ndarray, g: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
    """The states ``x[0..N-1]`` of ``x[k+1] = Phi x[k] + g[k]`` from ``x[0] = x0``.

    Parameters
    ----------
    Phi : (n, n) or (D, n, n) array
        The transition matrix, shared or one per run.
    g : (N, n) or (D, N, n) array
        The drive of each sample; its last row does not enter (it would
        give ``x[N]``).
    x0 : (n,) or (D, n) array, optional
        The initial states (zero when omitted).

    Returns
    -------
    X : array of the shape of ``g``
        ``X[..., k, :]`` is ``x[k]``.
    """
    g = np.asarray(g, dtype=float)
    batched = g.ndim == 3
    G = g if batched else g[None]
    D, N, n = G.shape
    Phi = np.asarray(Phi, dtype=float)
    x = np.zeros((D, n)) if x0 is None else np.broadcast_to(np.asarray(x0, float), (D, n))
    X = np.empty((D, N, n))
    if N:
        X[:, 0] = x
    m = min(BLOCK if Phi.ndim == 2 else BATCH_BLOCK, max(N - 1, 1))
    P, T = lifted(Phi, m)
    P_t, T_t = np.swapaxes(P, -1, -2), np.swapaxes(T, -1, -2)
    k = 0
    while k < N - 1:
        if N - 1 - k < m:   # the last, shorter block
            m = N - 1 - k
            P, T = lifted(Phi, m)
            P_t, T_t = np.swapaxes(P, -1, -2), np.swapaxes(T, -1, -2)
        drive = G[:, k:k + m].reshape(D, m * n)
        block = _times(x, P_t) + _times(drive, T_t)
        X[:, k + 1:k + 1 + m] = block.reshape(D, m, n)
        x = X[:, k + m]
        k += m
    return X if batched else X[0]


def _times(v: np.ndarray, M_t: np.ndarray) -> np.ndarray:
    """Row vectors ``v`` (D, a) times ``M_t`` (a, b), shared, or (D, a, b), one per row."""
    if M_t.ndim == 2:
        return v @ M_t
    return np.matmul(v[:, None, :], M_t)[:, 0]
