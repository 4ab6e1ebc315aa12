"""Discrete linear recursions, one run or a batch, against a sample-by-sample loop."""

import numpy as np
import pytest

from rfsea_gen.lti import BATCH_BLOCK, BLOCK, lifted, recurse


def loop(Phi, g, x0):
    X, x = np.empty_like(g), np.array(x0, float)
    for k in range(len(g)):
        X[k] = x
        x = Phi @ x + g[k]
    return X


def system(seed, n=5, radius=0.999):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    return radius * A / np.max(np.abs(np.linalg.eigvals(A))), rng


@pytest.mark.parametrize("N", [0, 1, 2, BLOCK, BLOCK + 1, BLOCK + 2, 3 * BLOCK + 5, 3000])
def test_one_run_equals_the_loop(N):
    Phi, rng = system(N)
    g, x0 = rng.standard_normal((N, 5)), rng.standard_normal(5)
    X = recurse(Phi, g, x0)
    assert X.shape == (N, 5)
    if N:
        np.testing.assert_allclose(X, loop(Phi, g, x0), rtol=0, atol=1e-11)


@pytest.mark.parametrize("shared", [True, False])
@pytest.mark.parametrize("N", [1, BATCH_BLOCK + 3, 500])
def test_a_batch_equals_one_loop_per_run(shared, N):
    Phi, rng = system(7)
    D = 4
    Phis = Phi if shared else np.stack([Phi * (1 - 0.01 * d) for d in range(D)])
    g, x0 = rng.standard_normal((D, N, 5)), rng.standard_normal((D, 5))
    X = recurse(Phis, g, x0)
    for d in range(D):
        np.testing.assert_allclose(X[d], loop(Phi if shared else Phis[d], g[d], x0[d]),
                                   rtol=0, atol=1e-11)


def test_a_rigid_body_mode_grows_as_in_the_loop():
    """A double integrator (a Jordan block at 1) is not diagonalisable: lifted
    powers must still reproduce its linear growth."""
    T = 1e-3
    Phi = np.array([[1.0, T], [0.0, 1.0]])
    g = np.tile([0.5 * T ** 2, T], (20000, 1))
    X = recurse(Phi, g)
    np.testing.assert_allclose(X, loop(Phi, g, np.zeros(2)), rtol=1e-12, atol=1e-15)
    t = np.arange(20000) * T
    np.testing.assert_allclose(X[:, 0], 0.5 * t ** 2, rtol=1e-9, atol=1e-15)


def test_lifted_block_maps_a_block_of_drives():
    Phi, rng = system(3, n=3)
    P, T = lifted(Phi, 4)
    x0, G = rng.standard_normal(3), rng.standard_normal((4, 3))
    X = (P @ x0 + T @ G.reshape(-1)).reshape(4, 3)
    ref = loop(Phi, np.vstack([G, np.zeros((1, 3))]), x0)[1:]
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-12)
