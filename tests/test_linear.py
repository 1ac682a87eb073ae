"""The batched Cholesky solve against numpy's LU solve, on both sides of the size switch."""

import numpy as np
import pytest

from backhoe import linear


def spd(rng, count, n):
    x = rng.normal(size=(count, n, n))
    return x @ x.swapaxes(-1, -2) + 0.05 * np.eye(n)


@pytest.mark.parametrize("count", [1, 3, linear.CHOLESKY_FROM - 1, linear.CHOLESKY_FROM, 1000])
@pytest.mark.parametrize("n", [1, 2, 4, 7])
def test_solve_matches_numpy(count, n):
    rng = np.random.default_rng(count * 10 + n)
    mass, rhs = spd(rng, count, n), rng.normal(size=(count, n))
    x = linear.solve(mass, rhs)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", mass, x), rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())
    np.testing.assert_allclose(x, np.linalg.solve(mass, rhs[..., None])[..., 0], rtol=1e-9, atol=1e-12)


def test_cholesky_path_itself_matches_numpy():
    rng = np.random.default_rng(5)
    mass, rhs = spd(rng, 10, 4), rng.normal(size=(10, 4))  # below the switch: the factorisation called directly
    np.testing.assert_allclose(linear._cholesky_solve(mass, rhs), np.linalg.solve(mass, rhs[..., None])[..., 0],
                               rtol=1e-10, atol=1e-12)


def test_batch_shapes_are_kept():
    rng = np.random.default_rng(6)
    mass, rhs = spd(rng, 600, 3).reshape(20, 30, 3, 3), rng.normal(size=(20, 30, 3))
    assert linear.solve(mass, rhs).shape == (20, 30, 3)


def test_indefinite_matrix_goes_to_numpy_with_the_same_answer():
    rng = np.random.default_rng(7)
    mass, rhs = spd(rng, 500, 4), rng.normal(size=(500, 4))
    mass[17] = np.diag([1.0, -2.0, 3.0, 4.0])  # nonsingular, not positive definite: no Cholesky factor
    assert linear._cholesky_solve(mass, rhs) is None
    np.testing.assert_allclose(linear.solve(mass, rhs), np.linalg.solve(mass, rhs[..., None])[..., 0], rtol=1e-12)


@pytest.mark.parametrize("count", [1, 5, 400])
def test_singular_matrix_raises_like_numpy(count):
    mass = np.tile(np.diag([1.0, 0.0, 1.0]), (count, 1, 1))
    with pytest.raises(np.linalg.LinAlgError), np.errstate(invalid="ignore", divide="ignore"):
        linear.solve(mass, np.ones((count, 3)))


@pytest.mark.parametrize("n", [1, 4])
def test_inputs_are_not_changed(n):
    rng = np.random.default_rng(8)
    mass, rhs = spd(rng, 300, n), rng.normal(size=(300, n))
    kept = mass.copy(), rhs.copy()
    linear.solve(mass, rhs)
    np.testing.assert_array_equal(mass, kept[0])
    np.testing.assert_array_equal(rhs, kept[1])
