"""The fast paths against the plain ones (equivalence only; nothing here is timed).

* Lagrange-Euler: the regrouped sums (composite pseudo-inertias Ŵ_k, body
  accelerations A_p, the six numbers a trace with Δ reads) against eqs.
  (11)-(16) evaluated term by term (``literal_terms``), on every model.
* Chunks: Newton-Euler and Lagrange-Euler give the same numbers whatever
  ``CHUNK`` is, including 1 and sizes that do not divide the batch.
* Lagrange-Euler's pooled workspaces: a result is not overwritten by the
  next call, whatever chain of the same size ran in between; threads never
  share one.
* ``geometry.cos_sin`` (from the half-angle tangent) against ``np.cos``, ``np.sin``.
* ``aligning_rotation``: a rotation taking e_z to the joint axis, a signed
  permutation for a coordinate axis.
* The per-chain constants: built once per chain object, never mixed up
  between chains, still right after the cache has turned over.
* Newton-Euler's reused workspaces: the numbers of a first call whatever came
  between (sizes, gravity on or off, a tip force or none, another chain, other
  threads); no tip force is a zero tip force bit for bit; M exactly symmetric.
* Pinocchio backend: the reused ``fext`` holding the force moved with the
  joint rotation only, against the loop a user writes (frame kinematics,
  ``actInv`` of the world force at the world tip point, a fresh list).
* The printed closed form: the backend (coefficients read off the printed
  functions, applied by the compiled loop of ``_paper_kernel.c`` where it is
  built and by the numpy path always) against the printed functions
  evaluated directly, at random and at special angles, over chunk
  boundaries and empty batches; the two paths against each other; the
  loop's argument checks; a printed expression that is not affine in its
  trig terms is refused.
"""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODEL_NAMES, load_named, random_forces, random_states, rel_diff

from backhoe import geometry
from backhoe.dynamics import lagrange_euler as le
from backhoe.dynamics import newton_euler as ne
from backhoe.dynamics import paper, pinocchio_
from backhoe.dynamics.pinocchio_ import state_of
from backhoe.paper import closed_form, coefficients, printed
from backhoe.paper.parameters import paper_parameters
from backhoe.sampling import random_states as backhoe_states

MODULES = {"newton_euler": ne, "lagrange_euler": le}


# --------------------------------------------------------------------------
# Lagrange-Euler: regrouped sums = the printed sums


def test_regrouped_lagrange_euler_equals_literal_sums(any_model):
    chain = any_model.chain
    q, v, a = random_states(chain.nq, 7, seed=21)
    force = random_forces(7, seed=22)
    M, h, G, J = le.literal_terms(chain, q, v)
    assert rel_diff(le.mass_matrix(chain, q), M) < 1e-12
    assert rel_diff(le.velocity_term(chain, q, v), h) < 1e-12
    assert rel_diff(le.gravity(chain, q), G) < 1e-12
    assert rel_diff(le.tip_jacobian(chain, q), J) < 1e-12
    tau = np.einsum("nij,nj->ni", M, a) + h + G - np.einsum("naj,na->nj", J, force)
    assert rel_diff(le.inverse_dynamics(chain, q, v, a, force), tau) < 1e-12


def test_literal_mass_matrix_is_the_sum_over_bodies_of_eq_11():
    """literal_terms' M is sum_p Tr(d_pj J_p d_piᵀ), written out for one state with explicit loops."""
    chain = load_named("patel2014").chain
    q, v, _ = random_states(chain.nq, 1, seed=23)
    q_mats, pseudo, _, _ = le._literal_constants(chain)
    t = le.transforms(chain, q)[0]
    n = chain.nq
    M = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            for p in range(max(i, j), n):
                d_pj = t[j] @ q_mats[j] @ np.linalg.inv(t[j]) @ t[p]
                d_pi = t[i] @ q_mats[i] @ np.linalg.inv(t[i]) @ t[p]
                M[i, j] += np.trace(d_pj @ pseudo[p] @ d_pi.T)
    assert rel_diff(le.literal_terms(chain, q, v)[0][0], M) < 1e-12


def test_regrouped_mass_matrix_is_exactly_symmetric():
    chain = load_named("z1").chain
    q, _, _ = random_states(chain.nq, 5, seed=24)
    M = le.mass_matrix(chain, q)
    np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))


# --------------------------------------------------------------------------
# Chunk boundaries


@pytest.mark.parametrize("chunk", [1, 3, 7])
@pytest.mark.parametrize("method", list(MODULES))
@pytest.mark.parametrize("name", ["patel2014", "ur5", "skewed_chain"])
def test_chunk_size_does_not_change_results(monkeypatch, name, method, chunk):
    module = MODULES[method]
    chain = load_named(name).chain
    q, v, a = random_states(chain.nq, 17, seed=25)
    force = random_forces(17, seed=26)

    def outputs():
        return {"tau": module.inverse_dynamics(chain, q, v, a, force),
                "tau_unloaded": module.inverse_dynamics(chain, q, v, a, None),
                "M": module.mass_matrix(chain, q), "g": module.gravity(chain, q),
                "h": module.velocity_term(chain, q, v)}
    whole = outputs()
    monkeypatch.setattr(module, "CHUNK", chunk)
    for key, value in outputs().items():
        assert rel_diff(value, whole[key]) < 1e-14, key


@pytest.mark.parametrize("chunk", [1, 3, 7])
@pytest.mark.parametrize("name", ["patel2014", "ur5", "skewed_chain"])
def test_lagrange_euler_fused_chunk_size_does_not_change_results(monkeypatch, name, chunk):
    """M and K = 2 motions from one kinematics per chunk, chunks that do not divide the batch."""
    chain = load_named(name).chain
    q, v, a = random_states(chain.nq, 17, seed=30)
    _, v2, a2 = random_states(chain.nq, 17, seed=31)
    v, a = np.stack([v, v2]), np.stack([a, a2])
    force = np.stack([random_forces(17, seed=32), np.zeros((17, 3))])
    whole = le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force)
    monkeypatch.setattr(le, "CHUNK", chunk)
    for x, y in zip(le.mass_matrix_and_inverse_dynamics(chain, q, v, a, force), whole):
        assert rel_diff(x, y) < 1e-14


def _lagrange_euler_outputs(chain, q, v, a, force):
    two = (np.stack([v, v]), np.stack([a, 0 * a]), np.stack([force, 0 * force]))
    fused_M, fused_tau = le.mass_matrix_and_inverse_dynamics(chain, q, *two)
    return {"tau": le.inverse_dynamics(chain, q, v, a, force), "M": le.mass_matrix(chain, q),
            "h": le.velocity_term(chain, q, v), "g": le.gravity(chain, q), "J": le.tip_jacobian(chain, q),
            "fused_M": fused_M, "fused_tau": fused_tau}


def test_lagrange_euler_results_are_not_the_workspace_the_next_call_reuses():
    """Two chains of the same size share the pooled workspaces: a result is the caller's, and the same
    whatever ran before it."""
    first, second = load_named("patel2014").chain, load_named("patel2014-literal").chain
    assert first.nq == second.nq
    q, v, a = random_states(first.nq, 9, seed=40)
    force = random_forces(9, seed=41)
    kept = _lagrange_euler_outputs(first, q, v, a, force)
    copies = {key: np.copy(value) for key, value in kept.items()}
    other = _lagrange_euler_outputs(second, q[::-1], v, a, force)
    again = _lagrange_euler_outputs(first, q, v, a, force)
    for key in kept:
        np.testing.assert_array_equal(kept[key], copies[key])      # not overwritten
        np.testing.assert_array_equal(again[key], copies[key])     # not changed by the other chain
    assert rel_diff(other["M"], kept["M"]) > 1e-6                  # the other chain did run


def test_lagrange_euler_threads_do_not_share_a_workspace():
    chain = load_named("ur5").chain
    q, v, a = random_states(chain.nq, 300, seed=42)
    force = random_forces(300, seed=43)
    expected = le.inverse_dynamics(chain, q, v, a, force)
    results = []

    def work():
        results.extend(le.inverse_dynamics(chain, q, v, a, force) for _ in range(20))
    threads = [threading.Thread(target=work) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(results) == 80
    for tau in results:
        np.testing.assert_array_equal(tau, expected)


# --------------------------------------------------------------------------
# Building blocks


SPECIAL_ANGLES = np.array([0.0, -0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 2 * np.pi, 3 * np.pi,
                           1e-300, 5.1569, 6.2832, np.nextafter(np.pi, 4.0), np.nextafter(np.pi, 0.0)])


@pytest.mark.parametrize("written", [False, True], ids=["returned", "into out"])
def test_cos_sin_from_half_angle_tangent(written):
    """geometry.cos_sin, which both kernels use: returned (the other callers) or written into out (the kernels)."""
    q = np.concatenate([SPECIAL_ANGLES, np.random.default_rng(27).uniform(-50.0, 50.0, 10_010)])
    out = (np.empty(q.shape), np.empty(q.shape)) if written else None
    c, s = geometry.cos_sin(q, out=out)
    assert np.max(np.abs(c - np.cos(q))) <= 4e-16
    assert np.max(np.abs(s - np.sin(q))) <= 4e-16
    c, s = geometry.cos_sin(q.reshape(-1, 13))  # any shape
    assert c.shape == s.shape == (q.size // 13, 13)


AXES = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1),
        (0.6, 0.8, 0.0), (0.0, -0.6, 0.8), (1 / 3, -2 / 3, 2 / 3)]


@pytest.mark.parametrize("method", list(MODULES))
@pytest.mark.parametrize("axis", AXES)
def test_aligning_rotation_takes_z_to_the_axis(method, axis):
    axis = np.asarray(axis, dtype=float)
    A = MODULES[method].aligning_rotation(axis)
    assert np.allclose(A @ [0.0, 0.0, 1.0], axis, rtol=0, atol=1e-15)
    assert np.allclose(A.T @ A, np.eye(3), rtol=0, atol=1e-15)
    assert np.isclose(np.linalg.det(A), 1.0, rtol=0, atol=1e-15)
    if np.count_nonzero(axis) == 1:  # a coordinate axis: a signed permutation, exactly
        assert set(np.unique(A)) <= {-1.0, 0.0, 1.0}


@pytest.mark.parametrize("method", list(MODULES))
def test_constants_are_per_chain_and_survive_the_cache_turning_over(method):
    module = MODULES[method]
    chain = load_named("patel2014").chain
    q, v, a = random_states(chain.nq, 4, seed=28)
    first = module.inverse_dynamics(chain, q, v, a, None)
    assert module._constants(chain) is module._constants(chain)
    others = [load_named(name).chain for name in MODEL_NAMES * 2]  # more chains than the cache holds
    for other in others:
        assert module._constants(other) is not module._constants(chain)
        qo, vo, ao = random_states(other.nq, 2, seed=29)
        module.inverse_dynamics(other, qo, vo, ao, None)
    np.testing.assert_array_equal(module.inverse_dynamics(chain, q, v, a, None), first)


def test_newton_euler_skips_an_identity_joint_rotation_and_keeps_others():
    """The backhoe's arm and bucket have R0 = 1 in the aligned frames; a skewed chain has none."""
    backhoe_joints = ne._constants(load_named("patel2014").chain).joints
    assert [j.R0T is None for j in backhoe_joints] == [True, False, True, True]
    skewed_joints = ne._constants(load_named("skewed_chain").chain).joints
    assert all(j.R0T is not None for j in skewed_joints)


def _newton_euler_outputs(chain, q, v, a, force):
    return (ne.inverse_dynamics(chain, q, v, a, force), ne.inverse_dynamics(chain, q, v, a, None),
            ne.gravity(chain, q), ne.velocity_term(chain, q, v), ne.mass_matrix(chain, q))


@pytest.mark.parametrize("name", ["patel2014", "skewed_chain"])
def test_newton_euler_reused_workspaces_give_the_first_call_numbers(name):
    """The per-chain, per-N workspaces keep nothing from one call to the next: any order of sizes,
    gravity on and off, a tip force or none, and another chain in between give the same numbers."""
    chain = load_named(name).chain
    other = load_named("ur5").chain
    batches = {}
    for n, seed in ((1, 40), (2, 41), (7, 42)):
        q, v, a = random_states(chain.nq, n, seed=seed)
        batches[n] = (q, v, a, random_forces(n, seed=seed + 10))
    ne._constants(chain).workspaces._free.clear()  # no workspace kept from an earlier test
    first = {n: _newton_euler_outputs(chain, *batch) for n, batch in batches.items()}
    for n in (7, 1, 2, 1, 7, 2):
        qo, vo, ao = random_states(other.nq, n, seed=43)
        ne.inverse_dynamics(other, qo, vo, ao, random_forces(n, seed=44))
        ne.mass_matrix(other, qo)
        for again, before in zip(_newton_euler_outputs(chain, *batches[n]), first[n]):
            np.testing.assert_array_equal(again, before)


def test_newton_euler_no_tip_force_is_a_zero_tip_force():
    """One code path: None is a zero force, bit for bit."""
    chain = load_named("patel2014").chain
    q, v, a = random_states(chain.nq, 5, seed=45)
    np.testing.assert_array_equal(ne.inverse_dynamics(chain, q, v, a, None),
                                  ne.inverse_dynamics(chain, q, v, a, np.zeros((5, 3))))


def test_newton_euler_mass_matrix_is_exactly_symmetric():
    chain = load_named("z1").chain
    q, _, _ = random_states(chain.nq, 6, seed=46)
    M = ne.mass_matrix(chain, q)
    np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))


def test_newton_euler_calls_in_threads_do_not_share_a_workspace():
    """A workspace is taken out of the chain's cache while a call uses it: threads get their own."""
    import threading

    chain = load_named("patel2014").chain
    q, v, a = random_states(chain.nq, 2, seed=47)
    force = random_forces(2, seed=48)
    expected = (ne.inverse_dynamics(chain, q, v, a, force), ne.mass_matrix(chain, q))
    mismatches = []

    def run(k):
        qk, vk, ak = q * (1 + k), v, a                      # each thread its own states
        want = (ne.inverse_dynamics(chain, qk, vk, ak, force), ne.mass_matrix(chain, qk))
        for _ in range(300):
            got = (ne.inverse_dynamics(chain, qk, vk, ak, force), ne.mass_matrix(chain, qk))
            if not all(np.array_equal(x, y) for x, y in zip(got, want)):
                mismatches.append(k)
                return

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not mismatches
    for x, y in zip((ne.inverse_dynamics(chain, q, v, a, force), ne.mass_matrix(chain, q)), expected):
        np.testing.assert_array_equal(x, y)


# --------------------------------------------------------------------------
# Pinocchio backend


def _user_loop(model, q, v, a, forces):
    """What a user writes: frame kinematics, a fresh fext list, actInv of (F, p × F) at the world tip point."""
    pm = state_of(model)
    data = pm.model.createData()
    out = []
    for qk, vk, ak, force in zip(q, v, a, forces):
        config = pm.config(qk)
        pin.framesForwardKinematics(pm.model, data, config)
        fext = [pin.Force.Zero() for _ in range(pm.model.njoints)]
        point = data.oMf[pm.tip_id].translation
        fext[pm.tip_joint] = data.oMi[pm.tip_joint].actInv(pin.Force(force, np.cross(point, force)))
        out.append(pin.rnea(pm.model, data, config, vk, ak, fext))
    return np.array(out)


@pytest.mark.parametrize("name", ["patel2014", "ur5", "kinova", "skewed_chain"])
def test_pinocchio_backend_equals_the_user_loop(name):
    model = load_named(name)
    q, v, a = random_states(model.nq, 9, seed=30)
    forces = random_forces(9, seed=31)
    ours = pinocchio_.inverse_dynamics(model, q, v, a, forces)
    assert rel_diff(ours, _user_loop(model, q, v, a, forces)) < 1e-13


def test_pinocchio_configs_equal_config_row_by_row():
    model = load_named("skewed_chain")  # has a continuous joint: (cos, sin) in Pinocchio
    pm = state_of(model)
    assert any(pm.is_unbounded)
    q, _, _ = random_states(model.nq, 6, seed=32)
    np.testing.assert_array_equal(pm.configs(q), np.stack([pm.config(x) for x in q]))


# --------------------------------------------------------------------------
# The printed closed form: both paths (compiled loop when built, numpy always)

PAPER_PATHS = ["numpy"] + (["compiled"] if paper.PATH == "compiled" else [])


@pytest.fixture(params=PAPER_PATHS)
def paper_path(request, monkeypatch):
    """Method paper on one of its paths: "numpy" with the compiled loop taken away."""
    if request.param == "numpy":
        monkeypatch.setattr(paper, "_paper_kernel", None)
    return request.param


def printed_tau(chain, q, v, a, forces):
    """M a + H θ̇ + G - Jᵀ F of joints 2-4 from the printed functions (np.cos, np.sin), shape (N, 3)."""
    pp = paper_parameters(chain)
    theta = q[:, 1:]
    load = printed.load_torque_3(pp, theta, printed.boom_plane_force(q, forces))
    return (np.einsum("nij,nj->ni", printed.mass_matrix_3(pp, theta), a[:, 1:])
            + printed.velocity_term_3(pp, theta, v[:, 1:]) + printed.gravity_3(pp, theta) + load)


@pytest.mark.parametrize("name", ["patel2014", "patel2014-literal"])
def test_paper_backend_equals_the_printed_functions(name, paper_path):
    chain = load_named(name).chain
    q, v, a, forces = backhoe_states(load_named(name), 40, seed=33, swing_at_rest=True)
    q[:, 0] = np.random.default_rng(34).uniform(-2.0, 2.0, 40)  # a turned boom plane
    pp = paper_parameters(chain)
    theta = q[:, 1:]
    M = printed.mass_matrix_3(pp, theta)
    h = printed.velocity_term_3(pp, theta, v[:, 1:])
    g = printed.gravity_3(pp, theta)
    load = printed.load_torque_3(pp, theta, printed.boom_plane_force(q, forces))
    tau = np.einsum("nij,nj->ni", M, a[:, 1:]) + h + g + load
    assert rel_diff(paper.inverse_dynamics(chain, q, v, a, forces)[:, 1:], tau) < 1e-13
    assert rel_diff(paper.inverse_dynamics(chain, q, v, a)[:, 1:], tau - load) < 1e-13
    assert rel_diff(paper.mass_matrix(chain, q)[:, 1:, 1:], M) < 1e-13
    assert rel_diff(paper.velocity_term(chain, q, v)[:, 1:], h) < 1e-13
    assert rel_diff(paper.gravity(chain, q)[:, 1:], g) < 1e-13
    for result in (paper.inverse_dynamics(chain, q, v, a, forces), paper.gravity(chain, q)):
        np.testing.assert_array_equal(result[:, 0], 0.0)
    np.testing.assert_array_equal(paper.mass_matrix(chain, q)[:, 0], 0.0)
    np.testing.assert_array_equal(paper.mass_matrix(chain, q)[:, :, 0], 0.0)


def test_paper_numpy_path_called_directly_equals_the_printed_functions():
    model = load_named("patel2014")
    q, v, a, forces = backhoe_states(model, 30, seed=39, swing_at_rest=True)
    q[:, 0] = np.random.default_rng(40).uniform(-2.0, 2.0, 30)
    tables = coefficients.coefficients(model.chain)
    tau = coefficients.tau_numpy(tables, q, v, a, forces)
    assert rel_diff(tau[:, 1:], printed_tau(model.chain, q, v, a, forces)) < 1e-13
    np.testing.assert_array_equal(tau[:, 0], 0.0)
    no_gravity = coefficients.tau_numpy(tables, q, v, None, None, gravity=False)
    pp = paper_parameters(model.chain)
    assert rel_diff(no_gravity[:, 1:], printed.velocity_term_3(pp, q[:, 1:], v[:, 1:])) < 1e-13
    mass = coefficients.mass_matrix_numpy(tables, q)
    assert rel_diff(mass[:, 1:, 1:], printed.mass_matrix_3(pp, q[:, 1:])) < 1e-13


@pytest.mark.skipif(paper.PATH != "compiled", reason="the compiled loop is not built here")
def test_paper_paths_agree_to_rounding():
    model = load_named("patel2014")
    q, v, a, forces = backhoe_states(model, 5000, seed=41, swing_at_rest=True)
    tables = coefficients.coefficients(model.chain)
    numpy_tau = coefficients.tau_numpy(tables, q, v, a, forces)
    assert rel_diff(paper.inverse_dynamics(model.chain, q, v, a, forces), numpy_tau) < 1e-13
    assert rel_diff(paper.mass_matrix(model.chain, q), coefficients.mass_matrix_numpy(tables, q)) < 1e-13


@pytest.mark.parametrize("chunk", [1, 3])
def test_paper_chunk_size_does_not_change_results(monkeypatch, chunk, paper_path):
    model = load_named("patel2014")
    q, v, a, forces = backhoe_states(model, 11, seed=35, swing_at_rest=True)
    whole = (paper.inverse_dynamics(model.chain, q, v, a, forces), paper.mass_matrix(model.chain, q))
    monkeypatch.setattr(coefficients, "CHUNK", chunk)
    chunked = (paper.inverse_dynamics(model.chain, q, v, a, forces), paper.mass_matrix(model.chain, q))
    for x, y in zip(chunked, whole):
        assert rel_diff(x, y) < 1e-14


def test_paper_backend_at_special_angles(paper_path):
    """cos and sin at 0, ±π/2, ±π (the loop's tan(π/2) is 1.6e16), multiples of 2π, 1e-300."""
    model = load_named("patel2014")
    rng = np.random.default_rng(36)
    q = rng.choice(SPECIAL_ANGLES, size=(200, 4))
    _, v, a, forces = backhoe_states(model, 200, seed=37, swing_at_rest=True)
    tau = paper.inverse_dynamics(model.chain, q, v, a, forces)
    assert np.all(np.isfinite(tau))
    assert rel_diff(tau[:, 1:], printed_tau(model.chain, q, v, a, forces)) < 1e-13


def test_paper_backend_on_empty_and_odd_batches(monkeypatch, paper_path):
    model = load_named("patel2014")
    q, v, a, forces = backhoe_states(model, 10, seed=38, swing_at_rest=True)
    assert paper.inverse_dynamics(model.chain, q[:0], v[:0], a[:0], forces[:0]).shape == (0, 4)
    assert paper.mass_matrix(model.chain, q[:0]).shape == (0, 4, 4)
    monkeypatch.setattr(coefficients, "CHUNK", 4)     # chunks of 4, 4, 2 states, inputs not C-contiguous
    q_f, v_f, a_f = (np.asfortranarray(x) for x in (q, v, a))
    forces_strided = np.hstack([forces, forces])[:, :3]
    assert not forces_strided.flags.c_contiguous
    tau = paper.inverse_dynamics(model.chain, q_f, v_f, a_f, forces_strided)
    assert rel_diff(tau[:, 1:], printed_tau(model.chain, q, v, a, forces)) < 1e-13


@pytest.mark.skipif(paper.PATH != "compiled", reason="the compiled loop is not built here")
def test_paper_kernel_checks_its_arrays():
    from backhoe.dynamics import _paper_kernel
    tables = coefficients.coefficients(load_named("patel2014").chain)
    n = 5
    states = [np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 3))]
    constants = [tables.relative, tables.load, tables.velocity]
    tau = np.full((n, 4), np.nan)
    _paper_kernel.tau(*states, *constants, tau)
    np.testing.assert_array_equal(tau[:, 0], 0.0)                          # the swing is written too
    with pytest.raises(ValueError, match="v: expected 20 contiguous float64 values, got 24 bytes"):
        _paper_kernel.tau(states[0], np.zeros(3), *states[2:], *constants, tau)
    with pytest.raises(ValueError, match="relative: expected 84 contiguous float64 values"):
        _paper_kernel.tau(*states, tables.relative.astype(np.float32), *constants[1:], tau)
    with pytest.raises(ValueError, match="not C-contiguous"):
        _paper_kernel.tau(*states, tables.relative.T, *constants[1:], tau)
    with pytest.raises(TypeError, match=r"tau\(\) takes 8 arguments \(4 given\)"):
        _paper_kernel.tau(*states)
    with pytest.raises((TypeError, BufferError)):                             # tau must be writable
        _paper_kernel.tau(*states, *constants, bytes(8 * 4 * n))
    m = np.full((n, 4, 4), np.nan)
    _paper_kernel.mass_matrix(states[0], tables.relative, m)
    np.testing.assert_array_equal(m[:, 0], 0.0)                            # swing row and column
    np.testing.assert_array_equal(m[:, :, 0], 0.0)
    with pytest.raises(ValueError, match="half_tan: expected 20 contiguous float64 values, got 24 bytes"):
        _paper_kernel.mass_matrix(np.zeros(3), tables.relative, m)
    with pytest.raises(TypeError, match=r"mass_matrix\(\) takes 3 arguments \(2 given\)"):
        _paper_kernel.mass_matrix(states[0], tables.relative)


def test_paper_coefficients_refuse_an_expression_that_is_not_affine(monkeypatch):
    entries = closed_form.mass_matrix_entries

    def with_a_square(pp, trig):
        m22, *rest = entries(pp, trig)
        return (m22 + trig["3"][0] ** 2, *rest)
    monkeypatch.setattr(closed_form, "mass_matrix_entries", with_a_square)
    chain = load_named("patel2014").chain
    with pytest.raises(ValueError, match="not affine"):
        coefficients.Coefficients(chain)


# --------------------------------------------------------------------------
# The single-state path


@pytest.mark.parametrize("method", ["newton_euler", "lagrange_euler", "pinocchio", "paper"])
def test_one_state_equals_its_row_of_a_batch_and_leaves_the_inputs_alone(method):
    """A (nq,) state gives the row a batch gives (one code path; BLAS may round a batch of one and of
    six differently, by an ulp), and the caller's arrays, passed through without a copy when they
    are float64 already, are never written to."""
    import backhoe
    model = load_named("patel2014")
    q, v, a, forces = backhoe_states(model, 6, seed=39, swing_at_rest=True)
    inputs = [x.copy() for x in (q, v, a, forces)]
    batch = {"tau": backhoe.inverse_dynamics(model, q, v, a, method=method, tip_force=forces),
             "M": backhoe.mass_matrix(model, q, method=method), "g": backhoe.gravity(model, q, method=method),
             "h": backhoe.velocity_term(model, q, v, method=method)}
    for k in range(6):
        one = {"tau": backhoe.inverse_dynamics(model, q[k], v[k], a[k], method=method, tip_force=forces[k]),
               "M": backhoe.mass_matrix(model, q[k], method=method), "g": backhoe.gravity(model, q[k], method=method),
               "h": backhoe.velocity_term(model, q[k], v[k], method=method)}
        for key, value in one.items():
            assert value.shape == batch[key].shape[1:], key
            assert rel_diff(value, batch[key][k]) < 1e-14, key
    for given, kept in zip((q, v, a, forces), inputs):
        np.testing.assert_array_equal(given, kept)
