"""Property-based tests (hypothesis) over random physically consistent models and states.

Each example is a model and a state drawn at random:

* mostly a random backhoe: a parameter file (the dict form of
  :func:`backhoe.model.presets.patel2014`) with random lengths (0.2-2 m), masses
  (1-100 kg), COM offsets, boom foot, gravity, joint limits and inertias,
  written in a random one of the six readings, and loaded through
  :func:`backhoe.model.params.from_dict` and :func:`backhoe.load_model` like a
  user's file;
* sometimes a robot of the third-party corpus (example-robot-data, the
  skewed test chain), to keep general chains in the picture.

An inertia is built physically consistent by construction: with three
positive second moments ``s_i = integral of x_i^2 dm`` of the body about its
COM, the principal moments are ``I_x = s_y + s_z``, ``I_y = s_z + s_x``,
``I_z = s_x + s_y`` (positive definite, and ``I_x + I_y - I_z = 2 s_z > 0``:
the triangle inequalities hold strictly), then turned by a random rotation so
that the products of inertia are not zero.

The properties, for every method that exists of lagrange_euler, newton_euler
and pinocchio (and every pair of them):

1. every pair agrees on tau (with and without a tip force), M, g and h;
2. M is symmetric positive definite, and ``vᵀ M v`` is twice the kinetic
   energy of the bodies (velocities from our own forward kinematics);
3. ``tau(q, 0, 0) = g(q)``, and ``g = dV/dq`` with the potential
   ``V = -sum m_i gᵀ c_i`` of the COMs from our own forward kinematics;
4. ``tau = M a + h + g - J_tipᵀ F`` (J_tip by finite differences of our FK);
5. ``dM/dt - 2 C`` is skew-symmetric, C being the Christoffel matrix, which is
   exactly the symmetric bilinear form of the quadratic ``h(q, v)``
   (``C(q, v) w = (h(q, v + w) - h(q, v - w)) / 4``); in particular
   ``vᵀ dM/dt v = 2 vᵀ h``;
6. along a smooth trajectory q(t) (sums of sines within the joint limits)
   with a time-varying tip force, the power balance
   ``d/dt (T + V) = vᵀ (tau + J_tipᵀ F)`` holds to the accuracy of the
   finite-difference stencil.

Reproducibility: this module registers a hypothesis profile ``ci``
(derandomized: the same examples on every run and machine; no example
database) and loads it unless another profile was chosen with
``pytest --hypothesis-profile=NAME``.  ``BACKHOE_HYPOTHESIS_PROFILE=explore``
selects the profile ``explore`` instead: random examples, ten times as many
(``BACKHOE_PROPERTY_SCALE`` sets the factor), for hunting bugs.

Example counts: 1,550 in all (150-500 per property), each a new random
model.  The properties are identities that a wrong formulation breaks on
almost every model, not on rare ones (a sign, a frame or a missing term shows
at the first few examples); the counts were halved from 3,100 to keep the
suite within a minute, and ``explore`` runs ten times as many.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import os

import numpy as np
import pytest
from conftest import ERD_ROBOTS, TEST_URDFS, load_named
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import backhoe
from backhoe import geometry
from backhoe.model import params as bparams

pytestmark = pytest.mark.slow  # about 1,500 random models

# --------------------------------------------------------------------------
# Profiles and example counts

_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
               print_blob=True)
settings.register_profile("ci", derandomize=True, database=None, **_COMMON)
settings.register_profile("explore", derandomize=False, **_COMMON)
if settings.get_current_profile_name() == "default":  # not chosen with --hypothesis-profile
    settings.load_profile(os.environ.get("BACKHOE_HYPOTHESIS_PROFILE", "ci"))

# Examples per property; BACKHOE_PROPERTY_SCALE multiplies them (default 10 with the explore profile).
_EXPLORING = settings.get_current_profile_name() == "explore"
_SCALE = float(os.environ.get("BACKHOE_PROPERTY_SCALE", "10" if _EXPLORING else "1"))


def examples(n: int) -> settings:
    return settings(max_examples=max(1, int(n * _SCALE)))


INDEPENDENT = ("lagrange_euler", "newton_euler", "pinocchio")
METHODS = [m for m in INDEPENDENT if m in backhoe.available_methods()]
PAIRS = list(itertools.combinations(METHODS, 2))

# Agreement between methods: they are exact algorithms, so they must agree to
# round-off (worst measured over 500 ci examples: 2.4e-15 for tau, 6e-16
# for M); 1e-11 leaves a margin of 4000 and still catches any modelling
# mistake, which shows at 1e-3 or more.
RTOL_EXACT = 1e-11

# --------------------------------------------------------------------------
# Strategies


def _floats(lo: float, hi: float):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False,
                     allow_subnormal=False)


@st.composite
def rotations(draw) -> np.ndarray:
    """A random rotation matrix Rz(yaw) Ry(pitch) Rx(roll) (shrinks towards the identity)."""
    roll, pitch, yaw = draw(st.tuples(*[_floats(-math.pi, math.pi)] * 3))
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return (np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
            @ np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
            @ np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]]))


@st.composite
def consistent_inertias(draw, mass: float) -> dict:
    """Inertia about the COM (file form) of a body of ``mass``: consistent by construction."""
    radii = draw(st.tuples(*[_floats(0.02, 0.6)] * 3))  # m, "radii of gyration" per axis
    s = mass * np.square(radii)  # second moments, kg·m²
    principal = np.diag([s[1] + s[2], s[2] + s[0], s[0] + s[1]])
    rot = draw(rotations())
    tensor = rot @ principal @ rot.T
    return {"ixx": float(tensor[0, 0]), "iyy": float(tensor[1, 1]), "izz": float(tensor[2, 2]),
            "ixy": float(tensor[0, 1]), "ixz": float(tensor[0, 2]), "iyz": float(tensor[1, 2])}


@st.composite
def joint_limits(draw) -> dict:
    lower = draw(_floats(-3.0, 0.5))
    span = draw(_floats(0.5, 3.0))
    return {"lower": lower, "upper": lower + span, "velocity": draw(_floats(0.1, 2.0)),
            "effort": draw(_floats(100.0, 1e5))}


@st.composite
def link_dicts(draw, name: str) -> dict:
    mass = draw(_floats(1.0, 100.0))
    if name == "swing":
        length = None
        com = [draw(_floats(-0.5, 0.5)) for _ in range(3)]
    else:
        length = draw(_floats(0.2, 2.0))
        com = [draw(_floats(-0.2, 1.2)) * length, draw(_floats(-0.5, 0.5)), draw(_floats(-0.2, 0.2))]
    out = {"mass": mass, "com": com, "inertia": draw(consistent_inertias(mass)),
           "joint_limits": draw(joint_limits())}
    if length is not None:
        out["length"] = length
    return out


@st.composite
def neutral_parameter_dicts(draw) -> dict:
    """The file form of a random physically consistent set, COM from the joint, inertia about the COM."""
    return {"format": bparams.FILE_FORMAT, "name": "random", "description": "hypothesis example",
            "reading": {"com_from": "proximal_joint", "inertia_about": "com"},
            "gravity": draw(st.one_of(st.just(9.81), _floats(1.0, 25.0))),
            "boom_foot": [draw(_floats(-0.5, 0.5)), draw(_floats(0.0, 1.0))],
            "links": {name: draw(link_dicts(name)) for name in bparams.LINK_NAMES}}


readings = st.builds(bparams.Reading, st.sampled_from(bparams.COM_FROM), st.sampled_from(bparams.INERTIA_ABOUT))


def in_reading(data: dict, reading) -> dict:
    return bparams.to_dict(bparams.to_reading(bparams.from_dict(data), reading))


@st.composite
def parameter_dicts(draw) -> dict:
    """The file form of a random physically consistent parameter set, in a random reading."""
    return in_reading(draw(neutral_parameter_dicts()), draw(readings))


@functools.cache
def _corpus_model(name: str):
    return load_named(name)


CORPUS = [n for n in ERD_ROBOTS] + [n for n in TEST_URDFS]
_RANDOM = "random backhoe"


class Case:
    """A drawn model; its repr (what hypothesis prints for a failing example) is short and reproducible."""

    def __init__(self, model, label: str):
        self.model, self.label = model, label

    def __repr__(self) -> str:
        return self.label


@st.composite
def models(draw) -> Case:
    """A loaded model: three times in four a random backhoe, else a corpus robot."""
    kind = draw(st.sampled_from([_RANDOM] * 3 + CORPUS))
    if kind != _RANDOM:
        return Case(_corpus_model(kind), f"corpus model {kind!r}")
    data = draw(parameter_dicts())
    model = backhoe.load_model(params=bparams.from_dict(data))
    # The construction is consistent: the library's consistency check must agree.
    assert model.warnings == (), model.warnings
    return Case(model, f"backhoe.model.params.from_dict({data!r})")


def _limits(model):
    lower, upper = [], []
    for joint in model.chain.joints:
        lim = joint.limits
        bounded = lim is not None and lim.upper > lim.lower  # some URDFs write 0, 0 for "none"
        lower.append(lim.lower if bounded else -math.pi)
        upper.append(lim.upper if bounded else math.pi)
    return np.array(lower), np.array(upper)


@st.composite
def states(draw, model):
    """(q, v, a, F): q within the joint limits, v, a bounded, a tip force in N."""
    nq = model.nq
    lower, upper = _limits(model)
    fractions = np.array(draw(st.lists(_floats(0.0, 1.0), min_size=nq, max_size=nq)))
    q = lower + fractions * (upper - lower)
    v = np.array(draw(st.lists(_floats(-2.0, 2.0), min_size=nq, max_size=nq)))
    a = np.array(draw(st.lists(_floats(-5.0, 5.0), min_size=nq, max_size=nq)))
    force = np.array(draw(st.lists(_floats(-1e4, 1e4), min_size=3, max_size=3)))
    return q, v, a, force


@st.composite
def models_and_states(draw):
    case = draw(models())
    return case, draw(states(case.model))


# --------------------------------------------------------------------------
# Our own kinematics of the neutral chain (independent of every backend)


def body_poses(chain, q: np.ndarray) -> list:
    """World poses of the body frames, one (..., 4, 4) array per body (backhoe.geometry's kinematics)."""
    out = []
    for rot, origin in geometry.body_frames(chain, q):
        pose = np.zeros(rot.shape[:-2] + (4, 4))
        pose[..., :3, :3], pose[..., :3, 3], pose[..., 3, 3] = rot, origin, 1.0
        out.append(pose)
    return out


def _apply(pose: np.ndarray, point: np.ndarray) -> np.ndarray:
    return pose[..., :3, :3] @ point + pose[..., :3, 3]


def potential_energy(chain, q) -> np.ndarray:
    """V(q) = -sum m_i gᵀ c_i, J, shape (...,)."""
    total = 0.0
    for body, pose in zip(chain.bodies, body_poses(chain, q)):
        total = total - body.mass * (_apply(pose, body.com) @ chain.gravity)
    return np.asarray(total)


def tip_position(chain, q) -> np.ndarray:
    return _apply(body_poses(chain, q)[chain.tip_body] @ chain.tip_origin, np.zeros(3))


def tip_jacobian(chain, q, eps: float = 1e-6) -> np.ndarray:
    """d p_tip / dq by central differences, shape (..., 3, nq); error ~ eps² |p'''|."""
    q = np.asarray(q, dtype=float)
    columns = []
    for j in range(q.shape[-1]):
        step = np.zeros(q.shape[-1])
        step[j] = eps
        columns.append((tip_position(chain, q + step) - tip_position(chain, q - step)) / (2 * eps))
    return np.stack(columns, axis=-1)


def bodies_kinetic_energy(chain, q, v, eps: float = 1e-6) -> float:
    """Sum of ½ m |c_dot|² + ½ ωᵀ I ω over the bodies, velocities by central differences along v."""
    plus, minus, here = body_poses(chain, q + eps * v), body_poses(chain, q - eps * v), body_poses(chain, q)
    energy = 0.0
    for body, p, m, h in zip(chain.bodies, plus, minus, here):
        com_velocity = (_apply(p, body.com) - _apply(m, body.com)) / (2 * eps)
        spin = ((p[:3, :3] - m[:3, :3]) / (2 * eps)) @ h[:3, :3].T  # [ω]×, world axes
        omega = 0.5 * np.array([spin[2, 1] - spin[1, 2], spin[0, 2] - spin[2, 0], spin[1, 0] - spin[0, 1]])
        inertia = h[:3, :3] @ body.inertia @ h[:3, :3].T
        energy += 0.5 * body.mass * com_velocity @ com_velocity + 0.5 * omega @ inertia @ omega
    return float(energy)


# --------------------------------------------------------------------------
# Helpers


def assert_close(x, y, rtol: float, floor: float, what: str, atol: float = 0.0):
    """max|x - y| <= rtol * max(max|x|, max|y|, floor) + atol."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    scale = max(float(np.max(np.abs(x))), float(np.max(np.abs(y))), floor)
    err = float(np.max(np.abs(x - y)))
    assert err <= rtol * scale + atol, \
        f"{what}: max abs diff {err:.3e}, scale {scale:.3e}, rel {err / scale:.3e} > {rtol:g} (+ atol {atol:.3e})"


def jacobian_error_bound(chain, q) -> float:
    """Bound of the error of :func:`tip_jacobian` entries, m/rad.

    Round-off of central differences with eps = 1e-6 on coordinates of size R
    (the tip's distance from the base, at least 1 m) is ~1e-16 R / 1e-6 = 1e-10 R,
    truncation ~eps² R = 1e-12 R; a hundred times the sum is allowed.
    """
    return 1e-8 * (1.0 + float(np.linalg.norm(tip_position(chain, q))))


def potential_scale(chain) -> float:
    """Size of the terms of V (J): sum m_i |g| (|c_i| + reach), reach the sum of the joint offsets + 1 m."""
    reach = 1.0 + sum(float(np.linalg.norm(j.origin[:3, 3])) for j in chain.joints)
    gravity = float(np.linalg.norm(chain.gravity))
    return sum(b.mass * gravity * (float(np.linalg.norm(b.com)) + reach) for b in chain.bodies)


def torque_floor(model, q) -> float:
    """A natural size of torques at q, so that 0 = 0 comparisons do not divide by round-off."""
    mass = backhoe.mass_matrix(model, q, method=METHODS[0])
    grav = backhoe.gravity(model, q, method=METHODS[0])
    return float(np.max(np.abs(mass)) + np.max(np.abs(grav)))


# --------------------------------------------------------------------------
# 0. The parameter side: any reading of a consistent set is the same consistent body


@examples(150)
@given(neutral_parameter_dicts(), readings)
def test_every_reading_of_a_consistent_set_describes_the_same_bodies(data, reading):
    from backhoe.model.chain import from_params
    from backhoe.model.consistency import chain_findings

    reference = from_params(bparams.from_dict(data))
    converted = in_reading(data, reading)
    assert converted["reading"] == {"com_from": reading.com_from, "inertia_about": reading.inertia_about}
    # through the file's text, as a user would pass it
    reread = bparams.from_dict(json.loads(bparams.dumps(bparams.from_dict(converted))))
    chain = from_params(reread)
    assert chain_findings(chain) == [] and chain_findings(reference) == []
    for ours, ref in zip(chain.bodies, reference.bodies):
        assert ours.mass == ref.mass
        scale = float(np.max(np.abs(ref.inertia))) + ref.mass * float(ref.com @ ref.com)
        np.testing.assert_allclose(ours.com, ref.com, rtol=0, atol=1e-12 * (1 + float(np.max(np.abs(ref.com)))))
        np.testing.assert_allclose(ours.inertia, ref.inertia, rtol=0, atol=1e-12 * scale)


# --------------------------------------------------------------------------
# 1. Every pair of methods agrees


@examples(500)
@given(models_and_states())
def test_every_pair_of_methods_agrees(example):
    case, (q, v, a, force) = example
    model = case.model
    floor = torque_floor(model, q)
    results = {m: {"tau": backhoe.inverse_dynamics(model, q, v, a, method=m),
                   "tau_load": backhoe.inverse_dynamics(model, q, v, a, method=m, tip_force=force),
                   "M": backhoe.mass_matrix(model, q, method=m),
                   "g": backhoe.gravity(model, q, method=m),
                   "h": backhoe.velocity_term(model, q, v, method=m)} for m in METHODS}
    for x, y in PAIRS:
        for quantity in results[x]:
            assert_close(results[x][quantity], results[y][quantity], RTOL_EXACT, floor,
                         f"{model.name}: {quantity} of {x} vs {y}")


# --------------------------------------------------------------------------
# 2. M is symmetric positive definite and is the kinetic energy's matrix


@examples(200)
@given(models_and_states())
def test_mass_matrix_is_spd_and_gives_the_kinetic_energy(example):
    case, (q, v, _, _) = example
    model = case.model
    speed = float(np.linalg.norm(v))
    assume(speed > 0.0)
    u = v / speed  # kinetic energy is quadratic in v: differentiate along a unit direction
    kinetic = bodies_kinetic_energy(model.chain, q, u) * speed ** 2
    for method in METHODS:
        mass = backhoe.mass_matrix(model, q, method=method)
        scale = float(np.max(np.abs(mass)))
        assert np.max(np.abs(mass - mass.T)) <= 1e-12 * scale, f"{method}: M not symmetric"
        np.linalg.cholesky(mass)  # raises LinAlgError unless positive definite
        assert np.linalg.eigvalsh(mass)[0] > 0.0
        # Central differences with eps = 1e-6 rad: relative error ~1e-12 (truncation) and
        # ~1e-10 (round-off of 1e-16 / eps); 1e-7 is far above both.
        assert_close(0.5 * v @ mass @ v, kinetic, 1e-7, 1e-12 * scale * speed ** 2,
                     f"{model.name}: ½ vᵀMv of {method} vs the bodies' kinetic energy")


# --------------------------------------------------------------------------
# 3. tau(q, 0, 0) = g(q) = dV/dq


@examples(200)
@given(models_and_states())
def test_static_torque_is_gravity_and_gravity_is_the_potential_gradient(example):
    case, (q, _, _, _) = example
    model = case.model
    zero = np.zeros(model.nq)
    eps = 1e-6
    gradient = np.array([(potential_energy(model.chain, q + eps * e) - potential_energy(model.chain, q - eps * e))
                         / (2 * eps) for e in np.eye(model.nq)])
    floor = torque_floor(model, q)
    for method in METHODS:
        grav = backhoe.gravity(model, q, method=method)
        assert_close(backhoe.inverse_dynamics(model, q, zero, zero, method=method), grav, 1e-12, floor,
                     f"{model.name}: tau(q, 0, 0) of {method} vs its gravity")
        # Central differences of V: round-off ~1e-16 V_terms / eps = 1e-10 V_terms, truncation
        # eps² |d³V| ~ 1e-12 V_terms: allowed 1e-8 V_terms on top of 1e-7 relative.
        assert_close(grav, gradient, 1e-7, floor, f"{model.name}: g of {method} vs dV/dq",
                     atol=1e-8 * potential_scale(model.chain))


# --------------------------------------------------------------------------
# 4. tau = M a + h + g - J_tipᵀ F


@examples(200)
@given(models_and_states())
def test_inverse_dynamics_is_the_sum_of_its_terms(example):
    case, (q, v, a, force) = example
    model = case.model
    jac = tip_jacobian(model.chain, q)
    floor = torque_floor(model, q)
    for method in METHODS:
        tau = backhoe.inverse_dynamics(model, q, v, a, method=method, tip_force=force)
        parts = (backhoe.mass_matrix(model, q, method=method) @ a + backhoe.velocity_term(model, q, v, method=method)
                 + backhoe.gravity(model, q, method=method) - jac.T @ force)
        # J by central differences (eps 1e-6 m·rad): relative error ~1e-10.
        assert_close(tau, parts, 1e-7, floor, f"{model.name}: tau of {method} vs M a + h + g - Jᵀ F",
                     atol=jacobian_error_bound(model.chain, q) * float(np.sum(np.abs(force))))


# --------------------------------------------------------------------------
# 5. dM/dt - 2 C is skew-symmetric


@examples(200)
@given(models_and_states())
def test_mass_matrix_derivative_minus_twice_coriolis_is_skew(example):
    case, (q, v, _, _) = example
    model = case.model
    assume(np.max(np.abs(v)) > 1e-3)
    nq = model.nq
    eps = 1e-5 / max(1.0, float(np.max(np.abs(v))))
    for method in METHODS:
        mass_dot = (backhoe.mass_matrix(model, q + eps * v, method=method)
                    - backhoe.mass_matrix(model, q - eps * v, method=method)) / (2 * eps)
        # h is quadratic in v: its polarisation is exact and gives the Christoffel matrix.
        coriolis = np.stack([(backhoe.velocity_term(model, q, v + e, method=method)
                              - backhoe.velocity_term(model, q, v - e, method=method)) / 4.0
                             for e in np.eye(nq)], axis=-1)
        h = backhoe.velocity_term(model, q, v, method=method)
        assert_close(coriolis @ v, h, 1e-9, torque_floor(model, q) * float(v @ v),
                     f"{model.name}: C(q, v) v of {method} vs h(q, v)")
        skew = mass_dot - 2.0 * coriolis
        # M(q ± eps v) differences: truncation ~eps² |v|³ |d³M| (relative 1e-10), round-off
        # ~1e-16 |M| / eps = 1e-11 |M| max(1, |v|): tolerance 1e-6 relative plus 1e-9 |M| max(1, |v|).
        size = max(float(np.max(np.abs(mass_dot))), float(np.max(np.abs(2 * coriolis))))
        tol = 1e-6 * size + 1e-9 * float(np.max(np.abs(backhoe.mass_matrix(model, q, method=method)))) \
            * max(1.0, float(np.max(np.abs(v))))
        assert np.max(np.abs(skew + skew.T)) <= tol, \
            f"{model.name}: {method}: dM/dt - 2C not skew: {np.max(np.abs(skew + skew.T)):.3e} > {tol:.3e}"
        assert abs(v @ mass_dot @ v - 2.0 * v @ h) <= tol * float(np.sum(np.abs(v))) ** 2, \
            f"{model.name}: {method}: vᵀ dM/dt v != 2 vᵀ h"


# --------------------------------------------------------------------------
# 6. Power balance along a trajectory: d/dt (T + V) = vᵀ (tau + J_tipᵀ F)


@st.composite
def trajectories(draw, model):
    """q(t) = centre + sum of two sines per joint, inside the joint limits; a sinusoidal tip force."""
    nq = model.nq
    lower, upper = _limits(model)
    centre = 0.5 * (lower + upper)
    half = 0.5 * (upper - lower)
    terms = []
    for _ in range(2):
        amp = np.array(draw(st.lists(_floats(0.0, 0.5), min_size=nq, max_size=nq))) * half
        omega = np.array(draw(st.lists(_floats(0.2, 3.0), min_size=nq, max_size=nq)))
        phase = np.array(draw(st.lists(_floats(0.0, 2 * math.pi), min_size=nq, max_size=nq)))
        terms.append((amp, omega, phase))
    f0 = np.array(draw(st.lists(_floats(-5e3, 5e3), min_size=3, max_size=3)))
    f1 = np.array(draw(st.lists(_floats(-5e3, 5e3), min_size=3, max_size=3)))
    f_omega = draw(_floats(0.2, 3.0))

    def state(t):
        t = np.asarray(t, dtype=float)[..., None]
        q = centre + sum(A * np.sin(w * t + p) for A, w, p in terms)
        v = sum(A * w * np.cos(w * t + p) for A, w, p in terms)
        a = sum(-A * w * w * np.sin(w * t + p) for A, w, p in terms)
        force = f0 + f1 * np.sin(f_omega * t)
        return q, v, a, force
    return state


@st.composite
def models_and_trajectories(draw):
    case = draw(models())
    return case, draw(trajectories(case.model))


DT = 5e-3  # s
STEPS = 80  # 0.4 s of motion


@examples(100)
@given(models_and_trajectories())
def test_power_balance_along_a_trajectory(example):
    case, trajectory = example
    model = case.model
    chain = model.chain
    t = DT * np.arange(-2, STEPS + 3)  # two extra samples at each end for the stencil
    q, v, a, force = trajectory(t)
    potential = potential_energy(chain, q)
    jac = tip_jacobian(chain, q)
    j_bound = 1e-8 * (1.0 + np.linalg.norm(tip_position(chain, q), axis=-1))  # as jacobian_error_bound
    inner = slice(2, -2)
    for method in METHODS:
        mass = backhoe.mass_matrix(model, q, method=method)
        energy = 0.5 * np.einsum("ki,kij,kj->k", v, mass, v) + potential
        # Five-point central difference: error (DT⁴ / 30) |E'''''|.  With frequencies <= 3 rad/s
        # and amplitudes of order 1 rad, |E'''''| ~ 3⁵ |E|, so the error is of order
        # 2e-11 * 250 |E| / s ~ 1e-8 of the power scale (worst measured on the ci examples: 4e-8,
        # UR5 at 7 rad/s); 1e-6 is allowed, while a wrong term shows at 1e-3 or more.
        d_energy = (energy[:-4] - 8 * energy[1:-3] + 8 * energy[3:-1] - energy[4:]) / (12 * DT)
        tau = backhoe.inverse_dynamics(model, q, v, a, method=method, tip_force=force)
        load_power = np.einsum("ki,kji,kj->k", v, jac, force)  # vᵀ Jᵀ F = F · (tip velocity)
        power = np.einsum("ki,ki->k", v, tau) + load_power
        # Scale: the largest power flowing through any joint or the tip, or the energy's own rate.
        scale = max(float(np.max(np.abs(v * tau))), float(np.max(np.abs(load_power))),
                    float(np.max(np.abs(d_energy))))
        # Round-off of the stencil: about (18 / 12) 1e-16 |E_terms| / DT, the potential being a sum
        # of terms larger than E itself (see potential_scale); a hundred times that is allowed.
        # And the tip force's power uses J by finite differences (see jacobian_error_bound).
        tol = (1e-6 * scale + 1e-14 * (potential_scale(chain) + float(np.max(np.abs(energy)))) / DT
               + float(np.max(j_bound * np.sum(np.abs(force), axis=-1) * np.sum(np.abs(v), axis=-1))))
        err = float(np.max(np.abs(d_energy - power[inner])))
        assert err <= tol, (f"{model.name}: {method}: d(T+V)/dt vs vᵀ(tau + JᵀF): "
                            f"max diff {err:.3e} W, scale {scale:.3e} W, tolerance {tol:.3e} W")
        # The integral form over the whole interval, by Simpson's rule (error DT⁴ too).
        simpson = DT / 3 * (power[inner][0] + power[inner][-1] + 4 * power[inner][1:-1:2].sum()
                            + 2 * power[inner][2:-1:2].sum())
        work = energy[inner][-1] - energy[inner][0]
        assert abs(simpson - work) <= tol * DT * STEPS, \
            f"{model.name}: {method}: energy gained {work:.6e} J vs work done {simpson:.6e} J"
