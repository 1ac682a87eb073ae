"""Lagrange-Euler backend: agreement with Pinocchio, structure of M, batch shapes, statics by hand."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import imported_modules, load_named, random_forces, random_states, rel_diff

import backhoe
from backhoe.dynamics import lagrange_euler as le
from backhoe.dynamics import pinocchio_
from backhoe.model import presets
from backhoe.model.consistency import chain_findings

RTOL = 1e-10  # measured ~1e-15; anything near this is a bug, not round-off
N_STATES = 20


def _seeded_states(model, seed=0):
    return random_states(model.nq, N_STATES, seed)


# --------------------------------------------------------------------------
# Agreement with Pinocchio, quantity by quantity, on every model of the corpus


def test_tau_matches_pinocchio_without_load(any_model):
    q, v, a = _seeded_states(any_model, seed=1)
    ours = backhoe.inverse_dynamics(any_model, q, v, a, method="lagrange_euler")
    ref = backhoe.inverse_dynamics(any_model, q, v, a, method="pinocchio")
    assert rel_diff(ours, ref) < RTOL


def test_tau_matches_pinocchio_with_tip_force(any_model):
    q, v, a = _seeded_states(any_model, seed=2)
    force = random_forces(N_STATES, seed=3)
    ours = backhoe.inverse_dynamics(any_model, q, v, a, method="lagrange_euler", tip_force=force)
    ref = backhoe.inverse_dynamics(any_model, q, v, a, method="pinocchio", tip_force=force)
    assert rel_diff(ours, ref) < RTOL
    # the load matters: the comparison above is not dominated by the unloaded part
    unloaded = backhoe.inverse_dynamics(any_model, q, v, a, method="lagrange_euler")
    assert rel_diff(unloaded, ref) > 1e-3


def test_mass_matrix_matches_pinocchio(any_model):
    q, _, _ = _seeded_states(any_model, seed=4)
    ours = backhoe.mass_matrix(any_model, q, method="lagrange_euler")
    ref = backhoe.mass_matrix(any_model, q, method="pinocchio")
    assert rel_diff(ours, ref) < RTOL


def test_gravity_matches_pinocchio(any_model):
    q, _, _ = _seeded_states(any_model, seed=5)
    ours = backhoe.gravity(any_model, q, method="lagrange_euler")
    ref = backhoe.gravity(any_model, q, method="pinocchio")
    assert rel_diff(ours, ref) < RTOL


def test_velocity_term_matches_pinocchio(any_model):
    q, v, _ = _seeded_states(any_model, seed=6)
    ours = backhoe.velocity_term(any_model, q, v, method="lagrange_euler")
    ref = backhoe.velocity_term(any_model, q, v, method="pinocchio")
    assert rel_diff(ours, ref) < RTOL


def test_tip_jacobian_matches_pinocchio(any_model):
    q, _, _ = _seeded_states(any_model, seed=7)
    ours = le.tip_jacobian(any_model.chain, q)
    ref = pinocchio_.tip_jacobian(any_model, q)
    assert ours.shape == (N_STATES, 3, any_model.nq)
    assert rel_diff(ours, ref) < RTOL


# --------------------------------------------------------------------------
# Structure


def test_mass_matrix_symmetric_positive_definite(any_model):
    """On physically consistent models (all of the corpus but patel2014-literal)."""
    if chain_findings(any_model.chain):
        assert any_model.name == "patel2014-literal"  # the only inconsistent model, on purpose
        pytest.skip("physically inconsistent model: M need not be positive definite")
    q, _, _ = random_states(any_model.nq, N_STATES, seed=8)
    mass = le.mass_matrix(any_model.chain, q)
    assert rel_diff(mass, np.swapaxes(mass, -1, -2)) < 1e-14
    assert np.all(np.linalg.eigvalsh(mass) > 0.0)


@pytest.mark.parametrize("name", ["patel2014", "ur5"])
def test_velocity_term_equals_christoffel_form_of_eq_12(name):
    """h_i = sum_jk h_ijk v_j v_k with h_ijk = ½(dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i).

    The derivatives of M are central differences; no Pinocchio involved.
    """
    chain = load_named(name).chain
    q, v, _ = random_states(chain.nq, 5, seed=9)
    step = 1e-5
    eye = np.eye(chain.nq)
    # dm[n, k, i, j] = dM_ij/dq_k
    dm = np.stack([(le.mass_matrix(chain, q + step * e) - le.mass_matrix(chain, q - step * e)) / (2 * step)
                   for e in eye], axis=1)
    h_ijk = 0.5 * (np.einsum("nkij->nijk", dm) + np.einsum("njik->nijk", dm)
                   - np.einsum("nijk->nijk", dm))
    christoffel = np.einsum("nijk,nj,nk->ni", h_ijk, v, v)
    assert rel_diff(le.velocity_term(chain, q, v), christoffel) < 1e-7


@pytest.mark.parametrize("name", ["patel2014", "ur5"])
def test_tau_is_the_sum_of_its_parts(name):
    """tau = M a + h + g - J_tipᵀ F, each part from its own function."""
    chain = load_named(name).chain
    q, v, a = random_states(chain.nq, N_STATES, seed=10)
    force = random_forces(N_STATES, seed=11)
    parts = (np.einsum("nij,nj->ni", le.mass_matrix(chain, q), a) + le.velocity_term(chain, q, v)
             + le.gravity(chain, q) - np.einsum("naj,na->nj", le.tip_jacobian(chain, q), force))
    assert rel_diff(le.inverse_dynamics(chain, q, v, a, force), parts) < 1e-13


# --------------------------------------------------------------------------
# Batch shapes


def _all_outputs(chain, q, v, a, force):
    return {"tau": le.inverse_dynamics(chain, q, v, a, force),
            "tau_unloaded": le.inverse_dynamics(chain, q, v, a, None),
            "M": le.mass_matrix(chain, q), "g": le.gravity(chain, q),
            "h": le.velocity_term(chain, q, v), "J": le.tip_jacobian(chain, q)}


@pytest.mark.parametrize("name", ["patel2014", "z1"])
def test_single_state_shapes(name):
    chain = load_named(name).chain
    n = chain.nq
    q, v, a = (x[0] for x in random_states(n, 1, seed=12))
    out = _all_outputs(chain, q, v, a, random_forces(1, seed=13)[0])
    expected = {"tau": (n,), "tau_unloaded": (n,), "M": (n, n), "g": (n,), "h": (n,), "J": (3, n)}
    assert {k: x.shape for k, x in out.items()} == expected


@pytest.mark.parametrize("name", ["patel2014", "z1"])
def test_batch_shape_2x3_equals_per_state(name):
    chain = load_named(name).chain
    n = chain.nq
    q, v, a = (x.reshape(2, 3, n) for x in random_states(n, 6, seed=14))
    force = random_forces(6, seed=15).reshape(2, 3, 3)
    batched = _all_outputs(chain, q, v, a, force)
    expected = {"tau": (2, 3, n), "tau_unloaded": (2, 3, n), "M": (2, 3, n, n),
                "g": (2, 3, n), "h": (2, 3, n), "J": (2, 3, 3, n)}
    assert {k: x.shape for k, x in batched.items()} == expected
    for idx in np.ndindex(2, 3):
        single = _all_outputs(chain, q[idx], v[idx], a[idx], force[idx])
        for key, value in single.items():
            assert rel_diff(batched[key][idx], value) < 1e-12, key


def test_chunking_does_not_change_results(monkeypatch):
    chain = load_named("patel2014").chain
    q, v, a = random_states(chain.nq, 11, seed=16)
    force = random_forces(11, seed=17)
    whole = _all_outputs(chain, q, v, a, force)
    monkeypatch.setattr(le, "CHUNK", 4)  # 11 states: chunks of 4, 4, 3
    chunked = _all_outputs(chain, q, v, a, force)
    for key in whole:
        np.testing.assert_array_equal(chunked[key], whole[key])


def test_empty_batch():
    chain = load_named("patel2014").chain
    q = np.zeros((0, chain.nq))
    assert le.inverse_dynamics(chain, q, q, q, None).shape == (0, chain.nq)
    assert le.mass_matrix(chain, q).shape == (0, chain.nq, chain.nq)


def test_public_api_single_state_and_broadcast_force():
    model = backhoe.load_model("patel2014")
    q, v, a = (x[0] for x in random_states(model.nq, 1, seed=18))
    tau = backhoe.inverse_dynamics(model, q, v, a, method="lagrange_euler", tip_force=[100.0, 0.0, -50.0])
    assert tau.shape == (model.nq,)
    qs = np.stack([q, q])
    taus = backhoe.inverse_dynamics(model, qs, v, a, method="lagrange_euler", tip_force=[100.0, 0.0, -50.0])
    np.testing.assert_allclose(taus, np.stack([tau, tau]), rtol=1e-14)


# --------------------------------------------------------------------------
# M and the inverse dynamics of K motions from one kinematics


def _motions(nq, batch, K, seed):
    """q (B..., nq); v, a (K, B..., nq); forces (K, B..., 3)."""
    count = int(np.prod(batch, dtype=int))
    q, _, _ = random_states(nq, count, seed)
    _, v, a = random_states(nq, K * count, seed + 1)
    force = random_forces(K * count, seed + 2)
    return (q.reshape(batch + (nq,)), v.reshape((K,) + batch + (nq,)), a.reshape((K,) + batch + (nq,)),
            force.reshape((K,) + batch + (3,)))


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
@pytest.mark.parametrize("K", [1, 2, 3])
@pytest.mark.parametrize("loaded", [False, True])
def test_fused_equals_mass_matrix_and_inverse_dynamics(any_model, batch, K, loaded):
    chain = any_model.chain
    q, v, a, force = _motions(chain.nq, batch, K, seed=40)
    force = force if loaded else None
    M, tau = le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force)
    assert M.shape == batch + (chain.nq, chain.nq) and tau.shape == (K,) + batch + (chain.nq,)
    assert rel_diff(M, le.mass_matrix(chain, q)) < 1e-15
    for k in range(K):
        alone = le.inverse_dynamics(chain, q, v[k], a[k], None if force is None else force[k])
        assert rel_diff(tau[k], alone) < 1e-15, k


def test_fused_zero_force_rows_are_no_load_and_motions_are_independent():
    """The PD controller's gravity tau(q, 0, 0) beside the plant's bias tau(q, v, 0, F)."""
    chain = load_named("patel2014").chain
    q, v, a, force = _motions(chain.nq, (6,), 2, seed=43)
    v[0], a[0], force[0] = 0.0, 0.0, 0.0
    a[1] = 0.0
    _, tau = le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force)
    assert rel_diff(tau[0], le.gravity(chain, q)) < 1e-13
    assert rel_diff(tau[0], le.inverse_dynamics(chain, q, v[0], a[0], None)) < 1e-15
    assert rel_diff(tau[1], le.inverse_dynamics(chain, q, v[1], a[1], force[1])) < 1e-15


def test_fused_chunking_does_not_change_results(monkeypatch):
    chain = load_named("patel2014").chain
    q, v, a, force = _motions(chain.nq, (11,), 2, seed=46)
    whole = le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force)
    monkeypatch.setattr(le, "CHUNK", 4)  # 11 configurations: chunks of 4, 4, 3
    chunked = le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force)
    for x, y in zip(chunked, whole):
        np.testing.assert_array_equal(x, y)


def test_fused_empty_batch():
    chain = load_named("patel2014").chain
    q, v = np.zeros((0, chain.nq)), np.zeros((2, 0, chain.nq))
    M, tau = le.mass_matrix_and_inverse_dynamics(chain, q, v, v, None)
    assert M.shape == (0, chain.nq, chain.nq) and tau.shape == (2, 0, chain.nq)


# --------------------------------------------------------------------------
# Independent of Pinocchio: statics by hand


def test_gravity_at_rest_stretched_out_equals_hand_moments():
    """q = 0: the arm horizontal.  Holding torque of joint i = g · sum_{p>=i} m_p (x_com,p - x_joint,i).

    Boom, arm and bucket turn about -y, so a positive torque lifts what is
    ahead of the joint: gravity needs a positive holding torque.  The swing
    axis is vertical: gravity does no work on it.  Positions come from
    Table I (physical reading: COM measured from the link's own joint) and
    the preset's boom foot, not from the chain.
    """
    data = presets.patel2014()
    links = ["boom", "arm", "bucket"]
    joint_x = {"boom": data["boom_foot"][0]}
    joint_x["arm"] = joint_x["boom"] + presets.TABLE_I["boom"]["length"]
    joint_x["bucket"] = joint_x["arm"] + presets.TABLE_I["arm"]["length"]
    com_x = {p: joint_x[p] + presets.TABLE_I[p]["com"][0] for p in links}
    mass = {p: presets.TABLE_I[p]["mass"] for p in links}
    hand = [0.0] + [presets.GRAVITY * sum(mass[p] * (com_x[p] - joint_x[i]) for p in links[k:])
                    for k, i in enumerate(links)]

    model = backhoe.load_model("patel2014")
    zero = np.zeros(model.nq)
    tau = backhoe.inverse_dynamics(model, zero, zero, zero, method="lagrange_euler")
    np.testing.assert_allclose(tau, hand, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(le.gravity(model.chain, zero), hand, rtol=1e-12, atol=1e-9)
    assert all(t > 0 for t in tau[1:])


# --------------------------------------------------------------------------
# Independence


def test_module_imports_numpy_and_cos_sin_only():
    """Of backhoe, the neutral chain, geometry.cos_sin (trigonometry, shared on purpose: backhoe.geometry)
    and the pool that lends scratch arrays (no mathematics)."""
    imported = imported_modules(le)
    allowed = {"__future__", "functools", "numpy", "backhoe.model.chain", "backhoe.geometry", "backhoe.workspaces"}
    assert imported <= allowed, imported
    from_geometry = {n for n, x in vars(le).items() if getattr(x, "__module__", None) == "backhoe.geometry"}
    assert from_geometry <= {"cos_sin"}, from_geometry


@pytest.mark.slow  # a child process
def test_importing_does_not_load_pinocchio():
    code = ("import sys, numpy as np, backhoe; from backhoe.dynamics import lagrange_euler as le; "
            "m = backhoe.load_model('patel2014'); z = np.zeros(4); "
            "backhoe.inverse_dynamics(m, z, z, z, method='lagrange_euler'); "
            "assert 'pinocchio' not in sys.modules; "
            "assert 'backhoe.dynamics.newton_euler' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
