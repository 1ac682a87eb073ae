"""``load_model``: a chain, its URDF and (lazily) its Pinocchio model in one call.

A :class:`Model` is immutable and may be shared by any number of callers and
threads: its arrays are read-only, what backends derive from it is built
once (:meth:`Model.derived`), and every backend keeps its scratch state per
call (:mod:`backhoe.workspaces`).  A changed model is a new model:
:meth:`Model.from_chain` or :func:`load_model` with a changed parameter set.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from typing import Any, TypeVar

from backhoe.exceptions import BackhoeError
from backhoe.model import chain as _chain
from backhoe.model import params as _params
from backhoe.model import presets, urdf_read
from backhoe.model.actuators import Actuators
from backhoe.model.consistency import chain_findings, massless_warnings
from backhoe.model.derived import DerivedData
from backhoe.model.pinocchio_model import pinocchio_model
from backhoe.model.presets import DEFAULT_PRESET
from backhoe.model.urdf import to_xml

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class Model:
    """A loaded model.

    Attributes
    ----------
    chain : Chain
        The neutral description read by Lagrange-Euler, Newton-Euler and the
        printed closed form.
    urdf_xml : str
        The URDF that Pinocchio parses with its own parser.
    params : ParameterSet or None
        The parameter set the model came from (None for a URDF).
    warnings : tuple of str
        Physical-consistency findings and massless-part warnings.

    Build one with :func:`load_model` or :meth:`from_chain`: the URDF must
    describe the chain (Pinocchio reads the one, L-E and N-E the other).
    """

    chain: _chain.Chain
    urdf_xml: str
    params: _params.ParameterSet | None = None
    warnings: tuple[str, ...] = field(default=())
    _derived: DerivedData = field(default_factory=DerivedData, init=False, repr=False, compare=False)

    @classmethod
    def from_chain(cls, chain: _chain.Chain, params: _params.ParameterSet | None = None) -> Model:
        """A new model of ``chain``, its URDF generated from it (the documented way to change a model).

        ``dataclasses.replace(model.chain, ...)`` gives the changed chain;
        this gives the model every method then evaluates with the change.
        ``params`` (its parameter set, for the actuators) must describe the
        same machine, or be None.
        """
        return cls(chain, to_xml(chain, allow_unphysical=True), params, _warnings(chain))

    def derived(self, build: Callable[..., T], *args: Hashable) -> T:
        """``build(self, *args)``, computed on first use and kept with this model (see DerivedData)."""
        return self._derived.get(self, build, args)

    @property
    def nq(self) -> int:
        """The number of joints (all revolute)."""
        return self.chain.nq

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints, root to tip (``swing, boom, arm, bucket`` for a preset)."""
        return self.chain.joint_names

    @property
    def tip_frame(self) -> str:
        """The frame at which a tip force acts (``bucket_teeth`` for a preset)."""
        return self.chain.tip_frame

    @property
    def name(self) -> str:
        """The model's name (the preset's, the parameter set's or the URDF robot's)."""
        return self.chain.name

    @property
    def actuators(self) -> Actuators | None:
        """The cylinders and bucket four-bar (backhoe.model.actuators.Actuators), None when none are declared."""
        return None if self.params is None else self.params.actuators

    @cached_property
    def pin_model(self) -> Any:  # pinocchio.Model (Pinocchio publishes no type information)
        """The ``pinocchio.Model`` that Pinocchio's own parser reads from :attr:`urdf_xml`.

        Built on first use (``import backhoe`` and the other methods never load
        Pinocchio), with the chain's gravity.  It is the user's own copy:
        changing it leaves what method ``pinocchio`` computes unchanged.
        """
        return pinocchio_model(self.chain, self.urdf_xml)

    @cached_property
    def pin_data(self) -> Any:  # pinocchio.Data
        """A ``pinocchio.Data`` of :attr:`pin_model`, built on first use.

        The work buffers of one caller: a thread of its own makes its own
        with ``model.pin_model.createData()`` (method ``pinocchio`` lends one
        per call and never touches this one).
        """
        return self.pin_model.createData()


def load_model(preset: str | None = None, *, params: _params.ParameterSet | str | os.PathLike[str] | None = None,
               urdf: str | os.PathLike[str] | None = None, tip_frame: str | None = None) -> Model:
    """Load a model from a preset name, a parameter set or file, or a URDF path.

    Give at most one of ``preset``, ``params`` and ``urdf``.

    Parameters
    ----------
    preset : str, optional
        A preset name (default ``patel2014`` when nothing else is given).
    params : ParameterSet or path, optional
        A parameter set, or the path of its JSON file (SI units: m, kg, kg·m²).
    urdf : path, optional
        Any URDF of a serial revolute chain.
    tip_frame : str, optional
        The tip frame of a URDF (default ``bucket_teeth``, else the last link).

    Returns
    -------
    Model
        Immutable; its arrays are read-only.

    Raises
    ------
    BackhoeError
        Several sources given, or ``tip_frame`` without ``urdf``.
    UnknownNameError
        An unknown preset name.
    ParameterFileError, ParameterError
        A parameter file that cannot be read, or a field out of range.
    URDFError
        A URDF that cannot be read or is not a serial revolute chain.
    """
    given = [x is not None for x in (preset, params, urdf)]
    if sum(given) > 1:
        raise BackhoeError("give one of preset, params or urdf, not several")
    if urdf is not None:
        return _from_urdf(str(urdf), tip_frame)
    if tip_frame is not None:
        raise BackhoeError("tip_frame goes with urdf=...; a parameter set's tip is bucket_teeth")
    if params is None:
        params = presets.preset(preset or DEFAULT_PRESET)
        xml = _shipped_urdf(params.name)
    else:
        if not isinstance(params, _params.ParameterSet):
            params = _params.load(params)
        xml = None
    chain = _chain.from_params(params)
    return Model(chain, xml or to_xml(chain, allow_unphysical=True), params, _warnings(chain))


def shipped_urdf_name(preset: str) -> str:
    return f"backhoe_{preset}.urdf"


def _shipped_urdf(preset: str) -> str | None:
    """The URDF shipped in the package for a preset, if there is one.

    Pinocchio then reads the very file a user gets, while L-E and N-E build
    their chain from the parameters: a mismatch between the two shows up in
    every comparison (and tests keep the file equal to the generator output).
    """
    resource = resources.files("backhoe") / "data" / shipped_urdf_name(preset)
    return resource.read_text(encoding="utf-8") if resource.is_file() else None


def _from_urdf(path: str, tip_frame: str | None) -> Model:
    xml = urdf_read.read_urdf_text(path)
    chain = urdf_read.from_urdf_string(xml, tip_frame=tip_frame, source=path)
    return Model(chain, urdf_read.with_limits_for_urdfdom(xml), None, _warnings(chain))


def _warnings(chain: _chain.Chain) -> tuple[str, ...]:
    return tuple(str(f) for f in chain_findings(chain)) + tuple(massless_warnings(chain))
