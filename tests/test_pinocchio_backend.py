"""The Pinocchio backend against quantities assembled separately in the test."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import load_named, pinocchio_reference, random_forces, random_states, rel_diff

import backhoe
from backhoe.model.presets import GRAVITY, TABLE_I
from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V
from backhoe.soil import PAPER_LOAD, soil_force_at


@pytest.mark.parametrize("name", ["patel2014", "ur5", "kinova"])
def test_soil_torque_equals_m_a_plus_nle_minus_jt_f(name):
    bh = load_named(name)
    q, v, a = random_states(bh.nq, 10, seed=11)
    forces = random_forces(10, seed=12)
    tau = backhoe.inverse_dynamics(bh, q, v, a, method="pinocchio", tip_force=forces)
    for k in range(10):
        expected = pinocchio_reference(bh, q[k], v[k], a[k], forces[k])["tau"]  # crba, nle, frame Jacobian
        assert rel_diff(tau[k], expected) < 1e-12


def test_stretched_out_arm_at_rest_holds_the_gravity_moment():
    # Hand calculation from Table I (physical reading: COM from the proximal joint):
    # with the arm horizontal, joint i holds sum over links beyond it of m g (horizontal lever arm).
    bh = backhoe.load_model("patel2014")
    boom, arm, bucket = (TABLE_I[n] for n in ("boom", "arm", "bucket"))
    a2, a3 = boom["length"], arm["length"]
    lever = {  # horizontal distance from each joint to each COM, m
        "bucket": [bucket["com"][0]],
        "arm": [arm["com"][0], a3 + bucket["com"][0]],
        "boom": [boom["com"][0], a2 + arm["com"][0], a2 + a3 + bucket["com"][0]],
    }
    masses = {"bucket": [bucket["mass"]], "arm": [arm["mass"], bucket["mass"]],
              "boom": [boom["mass"], arm["mass"], bucket["mass"]]}
    expected = [0.0] + [GRAVITY * float(np.dot(masses[j], lever[j])) for j in ("boom", "arm", "bucket")]
    tau = backhoe.inverse_dynamics(bh, np.zeros(4), np.zeros(4), np.zeros(4), method="pinocchio")
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(backhoe.gravity(bh, np.zeros(4), method="pinocchio"), expected, rtol=1e-12, atol=1e-9)


def test_soil_force_follows_the_design_convention():
    # Hand calculation of docs/DESIGN.md's formula with the swing turned by 0.5 rad.
    bh = backhoe.load_model("patel2014")
    q = np.array([0.5, 0.2, -1.0, 0.1])
    fr, rho, eta = PAPER_LOAD.resistive_force, PAPER_LOAD.digging_angle, PAPER_LOAD.eta
    e_f, e_u = np.array([np.cos(0.5), np.sin(0.5), 0.0]), np.array([0.0, 0.0, 1.0])
    t = np.cos(rho) * e_f + np.sin(rho) * e_u
    n = -np.sin(rho) * e_f + np.cos(rho) * e_u
    expected = fr * np.cos(eta) * t + fr * np.sin(eta) * n
    np.testing.assert_allclose(soil_force_at(bh.chain, q, PAPER_LOAD), expected, rtol=1e-15)


def test_batch_shapes():
    bh = backhoe.load_model("patel2014")
    q, v, a = random_states(4, 6, seed=1)
    batch = [x.reshape(2, 3, 4) for x in (q, v, a)]
    tau = backhoe.inverse_dynamics(bh, *batch, method="pinocchio")
    assert tau.shape == (2, 3, 4)
    np.testing.assert_array_equal(tau.reshape(6, 4)[4],
                                  backhoe.inverse_dynamics(bh, q[4], v[4], a[4], method="pinocchio"))
    assert backhoe.mass_matrix(bh, batch[0], method="pinocchio").shape == (2, 3, 4, 4)
    assert backhoe.inverse_dynamics(bh, PAPER_Q, PAPER_V, PAPER_A, method="pinocchio").shape == (4,)


def test_mass_matrix_is_symmetric_positive_definite():
    bh = backhoe.load_model("patel2014")
    q, _, _ = random_states(4, 20, seed=5)
    mass = backhoe.mass_matrix(bh, q, method="pinocchio")
    np.testing.assert_array_equal(mass, np.swapaxes(mass, -1, -2))
    assert np.all(np.linalg.eigvalsh(mass) > 0)


# --------------------------------------------------------------------------
# The loader gives Pinocchio objects


def test_loader_gives_a_pinocchio_model_and_data_whose_rnea_gives_the_toolkit_torques():
    bh = load_named("patel2014")
    assert isinstance(bh.pin_model, pin.Model) and isinstance(bh.pin_data, pin.Data)
    assert bh.pin_model is bh.pin_model and bh.pin_data is bh.pin_data  # built once
    assert tuple(bh.pin_model.names[1:]) == bh.joint_names
    q, v, a = random_states(bh.nq, 5, seed=40)
    forces = random_forces(5, seed=41)
    model, data = bh.pin_model, bh.pin_data
    tip_frame = model.getFrameId(bh.tip_frame)
    tip_joint = model.frames[tip_frame].parentJoint
    for k in range(5):
        # what a user writes: rnea, and rnea with the soil force moved into the tip joint's frame
        plain = pin.rnea(model, data, q[k], v[k], a[k])
        pin.framesForwardKinematics(model, data, q[k])
        point = data.oMf[tip_frame].translation
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[tip_joint] = data.oMi[tip_joint].actInv(pin.Force(forces[k], np.cross(point, forces[k])))
        loaded = pin.rnea(model, data, q[k], v[k], a[k], fext)
        for method in ("pinocchio", "newton_euler"):  # the toolkit's own Pinocchio backend, and an independent one
            assert rel_diff(plain, backhoe.inverse_dynamics(bh, q[k], v[k], a[k], method=method)) < 1e-12
            ours = backhoe.inverse_dynamics(bh, q[k], v[k], a[k], method=method, tip_force=forces[k])
            assert rel_diff(loaded, ours) < 1e-12


def test_changing_the_users_pinocchio_model_leaves_the_backend_alone():
    bh = backhoe.load_model("patel2014")
    q = np.array([0.3, 0.4, -1.2, 0.5])
    before = backhoe.gravity(bh, q, method="pinocchio")
    bh.pin_model.gravity.linear = 2.0 * bh.pin_model.gravity.linear
    doubled = pin.computeGeneralizedGravity(bh.pin_model, bh.pin_data, q)
    assert rel_diff(doubled, 2.0 * before) < 1e-14  # the user's copy took the change...
    np.testing.assert_array_equal(backhoe.gravity(bh, q, method="pinocchio"), before)  # ...the backend did not


@pytest.mark.slow  # a child process
def test_pinocchio_is_loaded_only_when_its_objects_or_method_are_asked_for():
    import subprocess
    import sys
    script = (
        "import sys\n"
        "import numpy as np\n"
        "import backhoe\n"
        "bh = backhoe.load_model('patel2014')\n"
        "q = np.zeros(4)\n"
        "for method in ('newton_euler', 'lagrange_euler'):\n"
        "    backhoe.inverse_dynamics(bh, q, q, q, method=method); backhoe.mass_matrix(bh, q, method=method)\n"
        "assert 'pinocchio' not in sys.modules, 'pinocchio was imported'\n"
        "bh.pin_data\n"
        "assert 'pinocchio' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", script], check=True)
