"""The actuation layer: kinematics against finite differences and hand calculations, the two force
formulations against each other, power balance, the inverse, ISO 6015 tool forces, the eXactMPC values."""

from __future__ import annotations

import math

import numpy as np
import pytest

import backhoe
from backhoe.actuation.cylinders import linkage
from backhoe.actuation.tool_forces import tool_forces_of
from backhoe.model import linkage as kinematics  # the linkage's pose kinematics
from backhoe.model import presets
from backhoe.sampling import random_states

PRESETS = ("patel2014", "patel2014-literal", "exactmpc")


@pytest.fixture(scope="module", params=PRESETS)
def model(request):
    return backhoe.load_model(request.param)


def _rel(x, y) -> float:
    return float(np.max(np.abs(x - y)) / max(np.max(np.abs(x)), np.max(np.abs(y))))


# --------------------------------------------------------------------------
# The two force formulations


@pytest.mark.parametrize("with_load", [False, True], ids=["no-load", "soil-load"])
@pytest.mark.parametrize("method", ["newton_euler", "lagrange_euler", "pinocchio"])
def test_virtual_work_and_force_balance_agree_with_the_swing_moving(model, method, with_load):
    q, v, a, force = random_states(model, 300, seed=14)
    assert np.all(np.abs(v[:, 0]) > 0) and np.all(np.abs(a[:, 0]) > 0)  # the swing moves
    force = force if with_load else None
    by_work = backhoe.cylinder_forces(model, q, v, a, tip_force=force, method=method)
    by_balance = backhoe.cylinder_forces(model, q, v, a, tip_force=force, method="force_balance")
    assert _rel(by_work, by_balance) <= 1e-9


def test_the_swing_motion_changes_the_cylinder_forces():
    """The inertial wrench of a moving swing reaches the cylinders (else the 3-D wrench would be untested)."""
    bh = backhoe.load_model("exactmpc")
    q, v, a, _ = random_states(bh, 50, seed=3)
    at_rest_v, at_rest_a = v.copy(), a.copy()
    at_rest_v[:, 0] = at_rest_a[:, 0] = 0.0
    moving = backhoe.cylinder_forces(bh, q, v, a, method="force_balance")
    resting = backhoe.cylinder_forces(bh, q, at_rest_v, at_rest_a, method="force_balance")
    assert np.max(np.abs(moving - resting)) > 10.0  # N


def test_batch_shapes_follow_numpy():
    bh = backhoe.load_model("patel2014")
    q, v, a, force = random_states(bh, 24, seed=5)
    shaped = [x.reshape(2, 3, 4, -1) for x in (q, v, a, force)]
    out = backhoe.cylinder_forces(bh, *shaped[:3], tip_force=shaped[3], method="force_balance")
    assert out.shape == (2, 3, 4, 3)
    np.testing.assert_allclose(out.reshape(24, 3), backhoe.cylinder_forces(bh, q, v, a, force, "force_balance"),
                               rtol=1e-13, atol=1e-9)
    assert backhoe.cylinder_lengths(bh, q[0]).shape == (3,)
    state = backhoe.actuator_state(bh, shaped[0], shaped[1], shaped[2], shaped[3])
    assert state.pins["boom_joint_B"].shape == (2, 3, 4, 3)
    assert state.cylinders["bucket"].pressure_head.shape == (2, 3, 4)


def test_pin_loads_balance_each_two_force_member():
    """A cylinder pushes its two pins with equal and opposite forces along its axis."""
    bh = backhoe.load_model("patel2014")
    q, v, a, force = random_states(bh, 20, seed=9)
    state = backhoe.actuator_state(bh, q, v, a, force)
    np.testing.assert_allclose(state.pins["boom_cylinder_base_C"], -state.pins["boom_cylinder_rod_D"])
    np.testing.assert_allclose(np.linalg.norm(state.pins["arm_cylinder_rod_F"], axis=-1),
                               np.abs(state.forces_balance[:, 1]), rtol=1e-12)
    # pin H is in equilibrium: cylinder + side link + H-link (the latter two seen from the arm/bucket side)
    np.testing.assert_allclose(state.pins["linkage_H"], state.pins["side_link_J"] + state.pins["h_link_K"],
                               atol=1e-7 * np.max(np.abs(state.pins["linkage_H"])))


# --------------------------------------------------------------------------
# Kinematics


def test_moment_arms_are_central_differences_of_the_lengths(model):
    q, _, _, _ = random_states(model, 200, seed=21)
    h = 1e-6
    arms = backhoe.cylinder_moment_arms(model, q)
    for k, joint in enumerate((1, 2, 3)):
        step = np.zeros(model.nq)
        step[joint] = h
        central = (backhoe.cylinder_lengths(model, q + step)[:, k]
                   - backhoe.cylinder_lengths(model, q - step)[:, k]) / (2 * h)
        np.testing.assert_allclose(arms[:, k], central, rtol=1e-7, atol=1e-9)


def test_lengths_do_not_depend_on_the_swing_or_other_joints():
    bh = backhoe.load_model("patel2014")
    q, _, _, _ = random_states(bh, 10, seed=2)
    base = backhoe.cylinder_lengths(bh, q)
    moved = q.copy()
    moved[:, 0] += 0.7
    np.testing.assert_allclose(backhoe.cylinder_lengths(bh, moved), base, rtol=1e-14)


def test_power_balance(model):
    """Sum of F_c l'_c equals sum of tau_j q'_j over the joints the cylinders drive (boom, arm, bucket)."""
    q, v, a, force = random_states(model, 200, seed=8)
    forces = backhoe.cylinder_forces(model, q, v, a, force, method="force_balance")
    rates = backhoe.cylinder_velocities(model, q, v)
    tau = backhoe.inverse_dynamics(model, q, v, a, method="pinocchio", tip_force=force)
    cylinder_power = np.sum(forces * rates, axis=-1)
    joint_power = np.sum(tau[:, 1:] * v[:, 1:], axis=-1)
    assert _rel(cylinder_power, joint_power) <= 1e-9


def test_inverse_kinematics_round_trip(model):
    q, _, _, _ = random_states(model, 500, seed=4)
    angles = backhoe.joint_angles_from_lengths(model, backhoe.cylinder_lengths(model, q))
    np.testing.assert_allclose(angles, q[:, 1:], atol=1e-9)


def test_exactmpc_lengths_match_the_sources_quartic_fits():
    """eXactMPC (Python/excavatorModel.py) fits the lengths with quartics; at alpha = 0.5, beta = -1.0,
    gamma = -0.5 the fits give boom 1.182 m, arm 1.1574 m, bucket 1.0305 m.  Our lengths are exact
    (triangles and the four-bar), so they agree only to the fits' accuracy: about 1 mm."""
    bh = backhoe.load_model("exactmpc")
    lengths = backhoe.cylinder_lengths(bh, [0.0, 0.5, -1.0, -0.5])
    np.testing.assert_allclose(lengths, [1.182, 1.1574, 1.0305], atol=1e-3)


def test_exactmpc_boom_and_arm_lengths_by_the_sources_own_triangle_formulas():
    """The source's comments give the exact triangles:
    lenBoom² = lenBD² + lenBC² - 2 lenBC lenBD cos(alpha - theta + angABD) with theta = atan2(iBC),
    and lenArm² = lenAF² + lenAE² - 2 lenAE lenAF sin(beta + theta' + angFAL), theta' = atan2(bAE_x, bAE_y)."""
    bd, bc, ba = (1.025, 0.278), (0.135, -0.264), (2.050, 0.0)
    len_bd, len_bc = math.hypot(*bd), math.hypot(*bc)
    len_da = math.hypot(ba[0] - bd[0], ba[1] - bd[1])
    ang_abd = math.acos((2.05 ** 2 + len_bd ** 2 - len_da ** 2) / (2 * 2.05 * len_bd))
    alpha, beta = 0.5, -1.0
    boom = math.sqrt(len_bd ** 2 + len_bc ** 2
                     - 2 * len_bc * len_bd * math.cos(alpha - math.atan2(bc[1], bc[0]) + ang_abd))
    af, al, ae = (-0.251, 0.158), (1.050, 0.0), (0.977 - 2.050, 0.737)
    len_af, len_ae = math.hypot(*af), math.hypot(*ae)
    len_fl = math.hypot(al[0] - af[0], al[1] - af[1])
    ang_fal = math.acos((1.05 ** 2 + len_af ** 2 - len_fl ** 2) / (2 * len_af * 1.05))
    arm = math.sqrt(len_af ** 2 + len_ae ** 2
                    - 2 * len_ae * len_af * math.sin(beta + math.atan2(ae[0], ae[1]) + ang_fal))
    lengths = backhoe.cylinder_lengths(backhoe.load_model("exactmpc"), [0.0, alpha, beta, -0.5])
    np.testing.assert_allclose(lengths[:2], [boom, arm], rtol=1e-13)


def test_four_bar_by_hand_at_one_pose():
    """H from two circles written out here: |H - J| = J-H and |H - K| = H-K, on the left of J -> K."""
    bh = backhoe.load_model("exactmpc")
    gamma = -0.5
    kx = 1.050 + math.cos(gamma) * -0.014 - math.sin(gamma) * 0.164   # K in the arm frame
    kz = 0.0 + math.sin(gamma) * -0.014 + math.cos(gamma) * 0.164
    jx, jz = 0.880, 0.0
    d = math.hypot(kx - jx, kz - jz)
    along = d / 2  # equal links of 0.240 m: H sits over the middle of J-K
    across = math.sqrt(0.240 ** 2 - along ** 2)
    ux, uz = (kx - jx) / d, (kz - jz) / d
    hx, hz = jx + along * ux - across * uz, jz + along * uz + across * ux
    expected = math.hypot(hx + 0.134, hz - 0.320)  # from G (-0.134, 0.320)
    assert backhoe.cylinder_lengths(bh, [0.0, 0.5, -1.0, gamma])[2] == pytest.approx(expected, rel=1e-13)


def test_static_boom_cylinder_holds_the_gravity_torque_by_hand():
    """exactmpc at q = 0 (everything horizontal), at rest: the boom joint carries
    g (m_boom x_boom + m_arm x_arm + m_bucket x_bucket) with the COMs' horizontal distances from B,
    and the boom cylinder C -> D pushes with that torque over its moment arm."""
    g = 9.81
    torque = g * (227.343 * 1.025 + 130.123 * (2.050 + 0.225) + 53.000 * (2.050 + 1.050 + 0.289))
    cd = (1.025 - 0.135, 0.278 + 0.264)  # C (0.135, -0.264) from B to D (1.025, 0.278) on the boom
    length = math.hypot(*cd)
    moment_arm = (cd[0] * -0.278 + cd[1] * 1.025) / length  # u . (d/dalpha of R(alpha) D) at alpha = 0
    bh = backhoe.load_model("exactmpc")
    zero = np.zeros(4)
    for method in ("newton_euler", "force_balance"):
        force = backhoe.cylinder_forces(bh, zero, zero, zero, method=method)
        assert force[0] == pytest.approx(torque / moment_arm, rel=1e-12)
    assert backhoe.cylinder_lengths(bh, zero)[0] == pytest.approx(length, rel=1e-14)


# --------------------------------------------------------------------------
# Hydraulics, limits, tool forces


def test_pressures_flows_and_power_follow_the_sign_conventions():
    bh = backhoe.load_model("patel2014")
    q, v, a, force = random_states(bh, 400, seed=6)
    state = backhoe.actuator_state(bh, q, v, a, force)
    boom = bh.actuators.cylinder("boom")
    c = state.cylinders["boom"]
    pushing = c.force > 0
    np.testing.assert_allclose(c.pressure_head[pushing], c.force[pushing] / (math.pi * 0.075 ** 2 / 4))
    np.testing.assert_allclose(c.pressure_rod[~pushing],
                               -c.force[~pushing] / (math.pi * (0.075 ** 2 - 0.040 ** 2) / 4))
    assert np.all(c.pressure_rod[pushing] == 0.0) and np.all(c.pressure_head[~pushing] == 0.0)
    extending = c.velocity > 0
    np.testing.assert_allclose(c.flow[extending], boom.area_head * c.velocity[extending])
    np.testing.assert_allclose(c.flow[~extending], -boom.area_rod * c.velocity[~extending])
    np.testing.assert_allclose(c.power, c.force * c.velocity)


def test_exactmpc_has_forces_but_no_pressures():
    bh = backhoe.load_model("exactmpc")
    q, v, a, force = random_states(bh, 5, seed=1)
    state = backhoe.actuator_state(bh, q, v, a, force)
    assert all(state.cylinders[n].pressure_head is None and state.cylinders[n].flow is None
               for n in ("boom", "arm", "bucket"))
    assert np.all(np.isfinite(state.forces))
    lower, upper = backhoe.joint_torque_limits(bh, q)
    assert np.all(np.isinf(lower)) and np.all(np.isinf(upper))


def test_joint_torque_limits_by_hand():
    bh = backhoe.load_model("patel2014")
    q, _, _, _ = random_states(bh, 50, seed=12)
    lower, upper = backhoe.joint_torque_limits(bh, q)
    assert lower.shape == upper.shape == (50, 4)
    assert np.all(lower[:, 0] == -np.inf) and np.all(upper[:, 0] == np.inf)
    arms = backhoe.cylinder_moment_arms(bh, q)
    p = 20e6
    push = p * math.pi * 0.055 ** 2 / 4  # arm cylinder, no back pressure
    pull = p * math.pi * (0.055 ** 2 - 0.035 ** 2) / 4
    ends = np.stack([push * arms[:, 1], -pull * arms[:, 1]])
    np.testing.assert_allclose(upper[:, 2], ends.max(axis=0))
    np.testing.assert_allclose(lower[:, 2], ends.min(axis=0))
    assert np.all(lower[:, 1:] < upper[:, 1:])


def test_back_pressure_lowers_the_torque_range():
    from backhoe.model import params
    data = params.to_dict(presets.preset("patel2014"))
    data["actuators"]["cylinders"]["bucket"]["back_pressure"] = 1.0e6
    bh = backhoe.load_model(params=params.from_dict(data))
    q = np.array([0.0, 0.3, -1.5, -0.5])
    lower, upper = backhoe.joint_torque_limits(bh, q)
    arm = backhoe.cylinder_moment_arms(bh, q)[2]
    head, rod = math.pi * 0.05 ** 2 / 4, math.pi * (0.05 ** 2 - 0.03 ** 2) / 4
    push, pull = 20e6 * head - 1e6 * rod, 20e6 * rod - 1e6 * head
    assert sorted([lower[3], upper[3]]) == pytest.approx(sorted([push * arm, -pull * arm]), rel=1e-14)


def _bucket_length_by_hand(gamma: float) -> float:
    """patel2014's bucket cylinder G -> H, with H from the two circles about J and K (written out)."""
    jx, jz, a, b = 0.637, -0.009, 0.224, 0.216
    kx = 0.72296 + math.cos(gamma) * 0.075 - math.sin(gamma) * 0.058
    kz = math.sin(gamma) * 0.075 + math.cos(gamma) * 0.058
    d = math.hypot(kx - jx, kz - jz)
    along = (a * a - b * b + d * d) / (2 * d)
    across = math.sqrt(a * a - along * along)
    ux, uz = (kx - jx) / d, (kz - jz) / d
    hx, hz = jx + along * ux - across * uz, jz + along * uz + across * ux
    return math.hypot(hx - 0.05, hz - 0.20)


def test_iso6015_tool_forces_by_hand_at_one_pose():
    """Bucket: p A_head |dl/dgamma| / |L M|; arm: p A_head |dl/dbeta| / |A M| (dl/dq by central differences
    of lengths computed here; |L M| = 0.547 m, |A M| by the cosine rule)."""
    bh = backhoe.load_model("patel2014")
    geometry, actuators = linkage(bh)
    beta, gamma, h = -1.4, -0.6, 1e-6
    bucket_arm = (_bucket_length_by_hand(gamma + h) - _bucket_length_by_hand(gamma - h)) / (2 * h)
    bucket = 20e6 * math.pi * 0.05 ** 2 / 4 * abs(bucket_arm) / 0.547

    def arm_length(b):  # E (0.35, 0.45) on the boom to F (-0.30, 0.075) on the arm, A = (1.34658, 0)
        fx = 1.34658 + math.cos(b) * -0.30 - math.sin(b) * 0.075
        fz = math.sin(b) * -0.30 + math.cos(b) * 0.075
        return math.hypot(fx - 0.35, fz - 0.45)
    arm_arm = (arm_length(beta + h) - arm_length(beta - h)) / (2 * h)
    radius = math.sqrt(0.72296 ** 2 + 0.547 ** 2 + 2 * 0.72296 * 0.547 * math.cos(gamma))
    arm = 20e6 * math.pi * 0.055 ** 2 / 4 * abs(arm_arm) / radius
    result = tool_forces_of(geometry, actuators, (beta, beta), (gamma, gamma), samples=1)
    assert result.bucket_max == pytest.approx(bucket, rel=1e-7)
    assert result.arm_max == pytest.approx(arm, rel=1e-7)


def test_tool_force_envelope_maxima_are_the_grid_maxima():
    bh = backhoe.load_model("patel2014")
    result = backhoe.tool_forces(bh, samples=61)
    assert result.bucket_max == result.bucket_force.max() and result.arm_max == result.arm_force.max()
    assert result.arm_max_full_radius <= result.arm_max
    assert result.bucket_angles[0] == bh.chain.joints[3].limits.lower


# --------------------------------------------------------------------------
# The presets' layouts


def test_patel2014_cylinders_stay_in_stroke_along_the_digging_cycle():
    from backhoe.motion.trajectory import paper_cycle
    bh = backhoe.load_model("patel2014")
    _, q, _, _ = paper_cycle().trajectory.sample(2001)
    assert backhoe.stroke_findings(bh, q) == []
    lengths = backhoe.cylinder_lengths(bh, q)
    for k, c in enumerate(bh.actuators.ordered):
        assert c.retracted_length <= lengths[:, k].min() and lengths[:, k].max() <= c.extended_length


def test_extension_curls_the_bucket_and_crowds_the_arm(model):
    """The digging direction the tool forces assume: dl/dq < 0 for arm and bucket over their ranges."""
    q, _, _, _ = random_states(model, 300, seed=30)
    arms = backhoe.cylinder_moment_arms(model, q)
    assert np.all(arms[:, 1] < 0) and np.all(arms[:, 2] < 0)


def test_four_bar_closure_rule_matches_the_triangle_inequality():
    bh = backhoe.load_model("exactmpc")
    geometry, actuators = linkage(bh)
    gamma = np.linspace(-np.pi, np.pi, 721)
    closes = kinematics.four_bar_closes(geometry, actuators.four_bar, gamma)
    kx = 1.05 + np.cos(gamma) * -0.014 - np.sin(gamma) * 0.164
    kz = np.sin(gamma) * -0.014 + np.cos(gamma) * 0.164
    assert np.array_equal(closes, np.hypot(kx - 0.88, kz) <= 0.48)


# --------------------------------------------------------------------------
# Other machines: perturbed layouts and links, and the pin loads against Pinocchio


def _other_machine(seed: int):
    """patel2014 with its links, boom foot and every pin moved by up to a few cm, strokes opened wide."""
    from backhoe.model import params
    rng = np.random.default_rng(seed)
    data = params.to_dict(presets.preset("patel2014"))
    data["boom_foot"] = [x + rng.uniform(-0.05, 0.05) for x in data["boom_foot"]]
    for name in ("boom", "arm", "bucket"):
        data["links"][name]["length"] *= rng.uniform(0.95, 1.05)
    act = data["actuators"]
    for cylinder in act["cylinders"].values():
        for key in ("base_pin", "rod_pin"):
            if key in cylinder:
                cylinder[key] = [x + rng.uniform(-0.02, 0.02) for x in cylinder[key]]
        cylinder.update(retracted_length=0.05, extended_length=5.0)
    act["four_bar"]["J"] = [act["four_bar"]["J"][0] + data["links"]["arm"]["length"] - 0.72296,
                            act["four_bar"]["J"][1]]
    return backhoe.load_model(params=params.from_dict(data))


@pytest.mark.parametrize("seed", range(4))
def test_other_machines_agree_both_ways_and_with_finite_differences(seed):
    bh = _other_machine(seed)
    q, v, a, force = random_states(bh, 200, seed=seed)
    by_work = backhoe.cylinder_forces(bh, q, v, a, force, method="newton_euler")
    by_balance = backhoe.cylinder_forces(bh, q, v, a, force, method="force_balance")
    assert _rel(by_work, by_balance) <= 1e-9
    h, arms = 1e-6, backhoe.cylinder_moment_arms(bh, q)
    for k in range(3):
        step = np.zeros(4)
        step[k + 1] = h
        central = (backhoe.cylinder_lengths(bh, q + step)[:, k]
                   - backhoe.cylinder_lengths(bh, q - step)[:, k]) / (2 * h)
        np.testing.assert_allclose(arms[:, k], central, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(backhoe.joint_angles_from_lengths(bh, backhoe.cylinder_lengths(bh, q)), q[:, 1:],
                               atol=1e-9)


def test_pin_loads_at_the_boom_balance_pinocchios_subtree_momentum():
    """The boom foot B and the boom cylinder's rod pin D carry everything above them: in the boom plane,
    R_B + F_D = M a_com - M g - F_soil of the subtree boom + arm + bucket, with M and a_com from
    Pinocchio's centerOfMass (subtree masses and COM accelerations), which shares nothing with the balance
    (the boom's own equations decide R_B alone, so the agreement of the cylinder forces does not test them)."""
    import pinocchio as pin
    bh = backhoe.load_model("patel2014")
    q, v, a, force = random_states(bh, 30, seed=17)
    state = backhoe.actuator_state(bh, q, v, a, force)
    model = pin.buildModelFromXML(bh.urdf_xml)
    data = model.createData()
    boom = model.getJointId("boom")
    for k in range(len(q)):
        pin.centerOfMass(model, data, q[k], v[k], a[k], True)
        mass = data.mass[boom]
        acom = data.oMi[boom].rotation @ data.acom[boom]  # a subtree's acom is in its joint's frame
        net = mass * acom - mass * np.array([0.0, 0.0, -9.81]) - force[k]
        swing = pin.exp3(np.array([0.0, 0.0, q[k, 0]]))  # world <- swing frame
        planar = swing.T @ net
        carried = swing.T @ (state.pins["boom_joint_B"][k] + state.pins["boom_cylinder_rod_D"][k])
        scale = np.max(np.abs(planar))
        assert abs(carried[0] - planar[0]) <= 1e-9 * scale and abs(carried[2] - planar[2]) <= 1e-9 * scale
        # the out-of-plane part is left to the pins' bending (stated approximation)
        assert abs(carried[1]) <= 1e-12 * scale
