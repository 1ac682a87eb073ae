"""Shared test helpers: the example-robot-data corpus and seeded random states."""

from __future__ import annotations

import importlib.metadata
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import backhoe
from backhoe.dynamics.pinocchio_ import state_of

# pytest caches its assertion-rewritten test modules as .pyc files (tests/__pycache__, ignored by git), but
# only where bytecode may be written; with PYTHONDONTWRITEBYTECODE set (as in some containers) every xdist
# worker would rewrite and compile every test module again on every run, about 4 s of each run.
sys.dont_write_bytecode = False


@pytest.fixture(scope="session", autouse=True)
def _start_outside_the_source_tree(tmp_path_factory):
    """Tests, and the processes they start, work in an empty folder.

    ``python -m backhoe.cli`` and ``python -c`` put the working folder first on
    sys.path: started in a checkout, they would import its source tree instead
    of the installed package these tests import.  (PYTHONSAFEPATH would do it
    from Python 3.11 on; a neutral folder does it on every supported Python.)
    """
    previous = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(previous)

# Third-party URDFs of serial revolute chains in example-robot-data
# (robot name -> path below its robots/ folder).
ERD_ROBOTS = {
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "z1": "z1_description/urdf/z1.urdf",
}


def erd_urdf(name: str) -> Path:
    """Path of an example-robot-data URDF, located through the installed distribution."""
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return Path(str(robots)) / ERD_ROBOTS[name]


def pinocchio_reference(bh, q, v=None, a=None, force=None) -> dict:
    """The reference quantities of one state straight from Pinocchio's API.

    Keys ``M`` (crba, symmetrised), ``g`` (generalized gravity), ``h``
    (nonLinearEffects - g), ``J`` (the tip frame's translation Jacobian,
    world-aligned, (3, nq)) and ``tau`` = M a + h + g - Jᵀ F; v, a, the world
    force F at the tip default to zero.
    """
    import pinocchio as pin
    pm = state_of(bh)  # the backend's model, tip frame and configuration map
    model, data = pm.model, pm.model.createData()
    v, a = (np.zeros(bh.nq) if x is None else np.asarray(x, dtype=float) for x in (v, a))
    config = pm.config(q)  # (cos, sin) for continuous joints
    mass = pin.crba(model, data, config)
    mass = np.triu(mass) + np.triu(mass, 1).T
    grav = pin.computeGeneralizedGravity(model, data, config).copy()
    h = pin.nonLinearEffects(model, data, config, v) - grav
    pin.computeJointJacobians(model, data, config)
    pin.updateFramePlacements(model, data)
    jac = pin.getFrameJacobian(model, data, pm.tip_id, pin.LOCAL_WORLD_ALIGNED)[:3].copy()
    tau = mass @ a + h + grav - (0.0 if force is None else jac.T @ np.asarray(force, dtype=float))
    return {"tau": tau, "M": mass, "h": h, "g": grav, "J": jac}


def run(capsys, *argv):
    """(exit code, stdout, stderr) of ``backhoe ARGV`` in this process (argparse errors: their exit code)."""
    from backhoe.cli import main
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse usage errors exit from parse_args
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def imported_modules(module) -> set:
    """Names a module imports, read from its source (``from ..chain`` gives ``..chain``)."""
    import ast
    import inspect
    imported = set()
    for node in ast.walk(ast.parse(inspect.getsource(module))):
        if isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            imported.add("." * node.level + (node.module or ""))
    return imported


DELETE = object()  # with set_field: remove the field


def set_field(data: dict, path: str, value) -> dict:
    """Set (or with value DELETE, remove) the dotted field ``path`` of a nested dict."""
    *parents, last = path.split(".")
    node = data
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return data


def random_states(nq: int, n: int, seed: int, scale: float = 1.0):
    """Seeded q, v, a of shape (n, nq): q uniform in [-pi, pi], v and a normal."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, nq))
    v = scale * rng.normal(size=(n, nq))
    a = scale * rng.normal(size=(n, nq))
    return q, v, a


def random_forces(n: int, seed: int, magnitude: float = 5000.0):
    """Seeded world forces of shape (n, 3), N."""
    return magnitude * np.random.default_rng(seed).normal(size=(n, 3))


def rel_diff(x, y) -> float:
    """max |x - y| / max(max |y|, 1): the relative difference used throughout the tests."""
    x, y = np.asarray(x), np.asarray(y)
    return float(np.max(np.abs(x - y)) / max(float(np.max(np.abs(y))), 1.0))


# tests/data/skewed_chain.urdf: skewed axes, rpy offsets, masses on fixed links,
# a continuous joint, a massless link; its tip "tool" has mass (folded into l3).
TEST_URDFS = {"skewed_chain": Path(__file__).parent / "data" / "skewed_chain.urdf"}

MODEL_NAMES = ["patel2014", "patel2014-literal", "double_pendulum", "ur5", "kinova", "z1", "skewed_chain"]


def load_named(name: str):
    """A model by test name: a preset, an example-robot-data robot, or a test URDF."""
    if name in ERD_ROBOTS:
        return backhoe.load_model(urdf=erd_urdf(name))
    if name in TEST_URDFS:
        return backhoe.load_model(urdf=TEST_URDFS[name], tip_frame="tool")
    return backhoe.load_model(name)


@pytest.fixture(params=MODEL_NAMES)
def any_model(request):
    """Every model of :data:`MODEL_NAMES`: both presets, the example-robot-data robots, the test URDF."""
    return load_named(request.param)
