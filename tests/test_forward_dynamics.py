"""forward_dynamics: the inverse of inverse_dynamics for every method, and the methods agree."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load_named, random_forces, random_states, rel_diff

import backhoe
from backhoe import dynamics

MODELS = ["patel2014", "patel2014-literal", "ur5", "double_pendulum", "skewed_chain"]
N_STATES = 50


def _methods(model):
    return [m for m in dynamics.available_methods() if dynamics.supports(m, model)]


def _states(model, seed, swing_at_rest=False):
    """Seeded states and tip forces; ``swing_at_rest``: the swing neither moves nor is pushed sideways."""
    q, v, a = random_states(model.nq, N_STATES, seed)
    force = random_forces(N_STATES, seed + 1)
    if swing_at_rest:  # the printed closed form has no swing equation
        v[:, 0] = a[:, 0] = 0.0
        sideways = np.stack([-np.sin(q[:, 0]), np.cos(q[:, 0]), 0.0 * q[:, 0]], axis=-1)
        force -= np.sum(force * sideways, axis=-1, keepdims=True) * sideways  # in the boom plane
    return q, v, a, force


@pytest.fixture(params=MODELS, scope="module")
def model(request):
    return load_named(request.param)


def test_forward_dynamics_inverts_inverse_dynamics(model):
    for k, method in enumerate(_methods(model)):
        q, v, a, force = _states(model, 10 + k, swing_at_rest=method == "paper")
        tau = backhoe.inverse_dynamics(model, q, v, a, method=method, tip_force=force)
        back = backhoe.forward_dynamics(model, q, v, tau, method=method, tip_force=force)
        assert rel_diff(back, a) < 1e-9, (model.name, method, rel_diff(back, a))


def test_methods_agree_on_the_accelerations(model):
    # the swing at rest and no swing torque: the closed form's zero swing row is then exact too
    # (the presets' links are symmetric about the boom plane, see backhoe/dynamics/paper.py)
    methods = _methods(model)
    q, v, _, force = _states(model, 3, swing_at_rest="paper" in methods)
    tau = 2000.0 * np.random.default_rng(4).normal(size=q.shape)
    if "paper" in methods:
        tau[:, 0] = 0.0
    reference = backhoe.forward_dynamics(model, q, v, tau, method="pinocchio", tip_force=force)
    for method in methods:
        a = backhoe.forward_dynamics(model, q, v, tau, method=method, tip_force=force)
        assert rel_diff(a, reference) < 1e-9, (model.name, method, rel_diff(a, reference))


def test_pinocchio_aba_equals_a_solve_with_pinocchios_own_terms():
    from conftest import pinocchio_reference
    model = load_named("ur5")
    q, v, _, _ = _states(model, 7)
    tau = np.random.default_rng(8).normal(size=q.shape) * 50.0
    for qk, vk, tk in zip(q[:5], v[:5], tau[:5]):
        terms = pinocchio_reference(model, qk, vk)
        expected = np.linalg.solve(terms["M"], tk - terms["h"] - terms["g"])
        assert rel_diff(backhoe.forward_dynamics(model, qk, vk, tk, method="pinocchio"), expected) < 1e-10


def test_paper_holds_the_swing_at_rest():
    model = load_named("patel2014")
    q, v, _, force = _states(model, 5, swing_at_rest=True)
    tau = np.random.default_rng(6).normal(size=q.shape) * 3000.0  # a swing torque too: ignored
    a = backhoe.forward_dynamics(model, q, v, tau, method="paper", tip_force=force)
    assert np.all(a[:, 0] == 0.0)
    tau[:, 0] = 0.0
    expected = backhoe.forward_dynamics(model, q, v, tau, method="newton_euler", tip_force=force)
    assert rel_diff(a, expected) < 1e-9


def test_shapes_follow_numpy():
    model = load_named("patel2014")
    q, v, _, force = _states(model, 9)
    tau = np.zeros_like(q)
    for method in _methods(model):
        one = backhoe.forward_dynamics(model, q[0], v[0], tau[0], method=method, tip_force=force[0])
        assert one.shape == (4,)
        grid = backhoe.forward_dynamics(model, q[:6].reshape(2, 3, 4), v[:6].reshape(2, 3, 4), 0.0 * tau[0],
                                        method=method, tip_force=force[0])
        assert grid.shape == (2, 3, 4)
        assert np.allclose(grid.reshape(6, 4)[2], backhoe.forward_dynamics(
            model, q[2], v[2], tau[0], method=method, tip_force=force[0]), rtol=1e-12, atol=1e-12)


def test_default_method_is_pinocchios_aba():
    model = load_named("patel2014")
    q, v, _, _ = _states(model, 11)
    assert np.array_equal(backhoe.forward_dynamics(model, q, v, 0.0 * q),
                          backhoe.forward_dynamics(model, q, v, 0.0 * q, method="pinocchio"))


@pytest.mark.parametrize("kwargs, match", [
    (dict(tau=[1.0, 2.0]), r"tau: got shape \(2,\), expected shape \(\.\.\., 4\)"),
    (dict(tau=[0.0, np.nan, 0.0, 0.0]), r"tau: got non-finite values"),
    (dict(q=[[0.0] * 4] * 2, v=[[0.0] * 4] * 3), r"state: got q \(2, 4\), v \(3, 4\)"),
    (dict(tip_force=[1.0, 2.0]), r"tip_force: got shape \(2,\)"),
    (dict(method="euler"), r"unknown method 'euler'; available: lagrange_euler"),
])
def test_bad_input_is_one_clear_error(kwargs, match):
    model = load_named("patel2014")
    args = dict(q=[0.0] * 4, v=[0.0] * 4, tau=[0.0] * 4, method="newton_euler", tip_force=None)
    args.update(kwargs)
    with pytest.raises(backhoe.BackhoeError, match=match):
        backhoe.forward_dynamics(model, args.pop("q"), args.pop("v"), args.pop("tau"), **args)


def test_a_singular_mass_matrix_is_an_error_not_nan(tmp_path):
    urdf = tmp_path / "massless.urdf"
    urdf.write_text("""<robot name="massless">
  <link name="base"/>
  <link name="l1"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>""")
    model = backhoe.load_model(urdf=str(urdf))
    with pytest.raises(backhoe.BackhoeError, match="mass matrix is singular"):
        backhoe.forward_dynamics(model, [0.1], [0.0], [1.0], method="newton_euler")


@pytest.mark.parametrize("motions", [1, 2, 3])
@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_mass_and_inverse_dynamics_of_several_motions_at_one_configuration(model, motions, batch):
    """What a closed-loop stage asks for: M(q) and K motions at q, equal to the separate public functions.

    Every method, whether its backend shares the configuration's work across the motions
    (``mass_matrix_and_inverse_dynamics``) or the evaluator stacks the motions for one call.
    """
    from backhoe import api
    rng = np.random.default_rng(motions * 7 + len(batch))
    q = rng.uniform(-np.pi, np.pi, batch + (model.nq,))
    v, a = rng.normal(size=(2, motions) + batch + (model.nq,))
    force = 3e3 * rng.normal(size=(motions,) + batch + (3,))
    force[0] = 0.0  # a motion without force beside ones with it
    for method in _methods(model):
        evaluator = api.evaluator(method, model)
        for tip_force in (None, force):
            mass, tau = evaluator.mass_and_inverse_dynamics(q, v, a, tip_force)
            assert mass.shape == batch + (model.nq, model.nq) and tau.shape == (motions,) + batch + (model.nq,)
            assert rel_diff(mass, backhoe.mass_matrix(model, q, method=method)) < 1e-12, (model.name, method)
            for k in range(motions):
                expected = backhoe.inverse_dynamics(model, q, v[k], a[k], method=method,
                                                    tip_force=None if tip_force is None else tip_force[k])
                assert rel_diff(tau[k], expected) < 1e-12, (model.name, method, k, rel_diff(tau[k], expected))
