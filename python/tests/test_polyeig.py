"""cvomni.polyeig against numpy: (A0 + lambda A1 + lambda^2 A2) v = 0 as MATLAB's polyeig."""

import numpy as np
import pytest

import cvomni


def companion_eigenvalues(A0, A1, A2):
    """Eigenvalues of the first companion linearisation, for invertible A2 (written here, numpy only)."""
    n = A0.shape[0]
    inv = np.linalg.inv(A2)
    C = np.block([[np.zeros((n, n)), np.eye(n)], [-inv @ A0, -inv @ A1]])
    return np.linalg.eigvals(C)


def residuals(A0, A1, A2, lam, V):
    out = []
    for k, l in enumerate(lam):
        v = V[:, k]
        r = (A0 + l * A1 + l * l * A2) @ v
        scale = (np.linalg.norm(A0, 2) + abs(l) * np.linalg.norm(A1, 2) + abs(l) ** 2 * np.linalg.norm(A2, 2)) * np.linalg.norm(v)
        out.append(np.linalg.norm(r) / scale)
    return np.array(out)


def match(a, b):
    """Greedy pairing of two eigenvalue sets; returns the largest distance relative to 1 + |lambda|."""
    b = list(b)
    worst = 0.0
    for x in a:
        d = [abs(x - y) / (1 + abs(x)) for y in b]
        k = int(np.argmin(d))
        worst = max(worst, d[k])
        b.pop(k)
    return worst


@pytest.mark.parametrize("n, seed", [(1, 0), (3, 1), (9, 2), (15, 3)])
def test_random_against_companion(n, seed):
    rng = np.random.default_rng(seed)
    A0, A1, A2 = (rng.standard_normal((n, n)) for _ in range(3))
    lam, V = cvomni.polyeig(A0, A1, A2)
    assert lam.shape == (2 * n,) and lam.dtype == np.complex128
    assert V.shape == (n, 2 * n) and V.dtype == np.complex128
    assert np.all(np.isfinite(lam))
    assert residuals(A0, A1, A2, lam, V).max() < 1e-10
    np.testing.assert_allclose(np.linalg.norm(V, axis=0), 1.0, atol=1e-12)
    assert match(lam, companion_eigenvalues(A0, A1, A2)) < 1e-9


def test_singular_leading_matrix_gives_infinite_eigenvalues():
    rng = np.random.default_rng(7)
    n = 6
    A0, A1 = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    A2 = rng.standard_normal((n, 2)) @ rng.standard_normal((2, n))  # rank 2: n - 2 = 4 infinite eigenvalues
    lam, V = cvomni.polyeig(A0, A1, A2)
    inf = np.isinf(lam.real)
    assert inf.sum() == n - 2
    np.testing.assert_array_equal(lam[inf].imag, 0.0)
    finite = ~inf
    assert residuals(A0, A1, A2, lam[finite], V[:, finite]).max() < 1e-10
    # the finite ones are the reciprocals of the zero-free eigenvalues of the reversed problem
    # (A2 + mu A1 + mu^2 A0) w = 0 has mu = 1 / lambda; its n - 2 zero roots are the infinite lambdas
    mu = companion_eigenvalues(A2, A1, A0)
    expected = 1.0 / mu[np.abs(mu) > 1e-8]
    assert len(expected) == n + 2
    assert match(lam[finite], expected) < 1e-7


def test_diagonal_known_roots():
    # (lambda - 1)(lambda - 2) and (lambda + 3)(lambda - 0.5) on the diagonal
    A2 = np.eye(2)
    A1 = np.diag([-3.0, 2.5])
    A0 = np.diag([2.0, -1.5])
    lam, _ = cvomni.polyeig(A0, A1, A2)
    np.testing.assert_allclose(np.sort(lam.real), [-3.0, 0.5, 1.0, 2.0], atol=1e-13)
    np.testing.assert_allclose(lam.imag, 0.0, atol=1e-13)


def test_complex_pair():
    # lambda^2 + 1 = 0
    lam, V = cvomni.polyeig(np.eye(1), np.zeros((1, 1)), np.eye(1))
    np.testing.assert_allclose(np.sort_complex(lam), [-1j, 1j], atol=1e-14)


def test_float32_and_layouts():
    rng = np.random.default_rng(3)
    A = [rng.standard_normal((5, 5)) for _ in range(3)]
    lam, _ = cvomni.polyeig(*A)
    lam32, _ = cvomni.polyeig(*[a.astype(np.float32) for a in A])
    assert match(lam32, cvomni.polyeig(*[a.astype(np.float32).astype(np.float64) for a in A])[0]) < 1e-12
    lamF, _ = cvomni.polyeig(*[np.asfortranarray(a) for a in A])
    assert match(lamF, lam) < 1e-12
    lamT, _ = cvomni.polyeig(*[np.ascontiguousarray(a.T).T for a in A])
    assert match(lamT, lam) < 1e-12
