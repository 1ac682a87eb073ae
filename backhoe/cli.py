"""Command line: ``backhoe compare | check | audit | cycle | urdf | params``.

Thin by design: parse, call the library, render a :class:`~backhoe.reports.report.Report`.
Bad input gives one line on stderr and exit code 2, never a traceback;
model findings (physical inconsistency, massless parts) give one
``warning:`` line each on stderr and a ``warnings`` list in JSON.
``main(argv=None)`` makes it testable.
"""

from __future__ import annotations

import argparse
import math
import sys

from backhoe import soil
from backhoe.exceptions import BackhoeError
from backhoe.model.presets import DEFAULT_PRESET

FORMATS = ("table", "json", "csv")


class _Parser(argparse.ArgumentParser):
    """argparse, with usage errors as one line on stderr and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# --------------------------------------------------------------------------
# Argument groups shared by several commands


MAX_SAMPLES = 10_000_000  # about 3 GB of states and results: far beyond any CI suite


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a whole number > 0") from None
    if not 0 < value <= MAX_SAMPLES:
        raise argparse.ArgumentTypeError(f"got {value}, expected a whole number from 1 to {MAX_SAMPLES:,}")
    return value


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a finite number")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a number > 0")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a whole number >= 0") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"got {value}, expected a whole number >= 0")
    return value


def _number_in(low: float, high: float, unit: str):
    """An option type: a finite number from ``low`` to ``high`` (inclusive; ``high`` may be inf)."""
    def parse(text: str) -> float:
        value = _finite_float(text)
        if not low <= value <= high:
            span = f">= {low:g}" if high == math.inf else f"from {low:g} to {high:g}"
            raise argparse.ArgumentTypeError(f"got {text!r}, expected a number {span} ({unit})")
        return value
    return parse


def _file_name(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a file name")
    return text


def _name(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a name")
    return text


PLOT_SUFFIX = ".png"  # plots are PNG only: matplotlib's PNG is byte-stable, its PDF/SVG carry dates


def _png_name(text: str) -> str:
    from pathlib import Path
    if Path(_file_name(text)).suffix.lower() != PLOT_SUFFIX:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a file name ending in {PLOT_SUFFIX} "
                                         "(the plot is written as PNG)")
    return text


def _preset_names() -> str:
    from backhoe.model.presets import DEFAULT_PRESET, PRESETS
    return ", ".join(f"{name} (default)" if name == DEFAULT_PRESET else name for name in PRESETS)


def _preset_descriptions() -> str:
    """One paragraph per preset, from the registry: the epilog of ``backhoe params --help``."""
    import textwrap

    from backhoe.model.presets import PRESETS
    lines = ["presets:"]
    for name, build in PRESETS.items():
        lines.append(f"  {name}")
        lines += textwrap.wrap(build()["description"], 76, initial_indent="    ", subsequent_indent="    ")
    return "\n".join(lines)


def _add_model(parser):
    group = parser.add_argument_group(f"model (default: --preset {DEFAULT_PRESET})")
    exclusive = group.add_mutually_exclusive_group()
    exclusive.add_argument("--preset", type=_name, metavar="NAME",
                           help=f"a built-in parameter set: {_preset_names()} (described in `backhoe params --help`)")
    exclusive.add_argument("--params", type=_file_name, metavar="FILE", help="a JSON parameter file")
    exclusive.add_argument("--urdf", type=_file_name, metavar="FILE", help="any URDF of a serial revolute chain")
    group.add_argument("--tip-frame", type=_name, metavar="NAME",
                       help="tip frame of a URDF (default bucket_teeth, else the last link)")


def _add_state(parser):
    group = parser.add_argument_group("state (default: the paper's state for a backhoe, else zero)")
    group.add_argument("--state", choices=("paper", "zero"), help="a named state")
    group.add_argument("--q", metavar="Q", help="joint angles, rad, comma-separated, one per joint")
    group.add_argument("--v", metavar="V", help="joint velocities, rad/s (default 0)")
    group.add_argument("--a", metavar="A", help="joint accelerations, rad/s² (default 0)")


def _add_load(parser):
    group = parser.add_argument_group("soil load at the bucket teeth (default: none)")
    group.add_argument("--load", choices=("none", "paper"),
                       help="none, or the paper's Fr = 7626 N, rho = 75.82 deg, eta = 0.1 rad")
    group.add_argument("--soil-force", type=_number_in(soil.RESISTIVE_FORCE_MIN, math.inf, "N, a magnitude"),
                       metavar="FR", help="resistive force Fr, N, >= 0")
    rho_low, rho_high = (math.degrees(x) for x in soil.DIGGING_ANGLE_RANGE)
    group.add_argument("--digging-angle", type=_number_in(rho_low, rho_high, "degrees"), metavar="DEG",
                       help=f"digging angle rho, degrees, {rho_low:g} to {rho_high:g} (default 75.82)")
    eta_low, eta_high = soil.ETA_RANGE
    group.add_argument("--eta", type=_number_in(eta_low, eta_high, "rad"), metavar="RAD",
                       help=f"eta, rad, {eta_low:g} to {eta_high:.6g} (pi/2): Ft = Fr cos(eta), Fn = Fr sin(eta) "
                            "(default 0.1)")


def _add_format(parser):
    parser.add_argument("--format", choices=FORMATS, default="table", help="output format (default table)")


def _add_methods(parser, help_text: str):
    parser.add_argument("--methods", metavar="M1,M2", help=help_text)


def _version_text() -> str:
    """The version, and which path method ``paper`` runs on (its compiled loop is optional)."""
    from backhoe import __version__
    from backhoe.dynamics import paper
    path = "compiled loop" if paper.PATH == "compiled" else "numpy path (compiled loop not built)"
    return f"backhoe {__version__}; method paper: {path}"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="backhoe", description="Excavator inverse dynamics, three independent ways, cross-checked.")
    parser.add_argument("--version", action="version", version=_version_text())
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    p = sub.add_parser("compare", help="torques of every method at one state, side by side")
    _add_model(p), _add_state(p), _add_load(p)
    _add_methods(p, "comma-separated methods (default: every available one that fits the model)")
    _add_format(p)

    p = sub.add_parser("check", help="all methods on seeded random states; exit 1 on disagreement")
    _add_model(p)
    p.add_argument("--samples", type=_positive_int, default=200, metavar="N",
                   help="number of random states (default 200)")
    p.add_argument("--seed", type=_seed, default=0, metavar="S", help="random seed, a whole number >= 0 (default 0)")
    p.add_argument("--rtol", type=_positive_float, default=1e-9, metavar="R",
                   help="largest accepted relative difference (default 1e-9)")
    _add_methods(p, "comma-separated methods (default: lagrange_euler, newton_euler, pinocchio)")
    _add_format(p)

    p = sub.add_parser("audit", help="reproduction report on the published model")
    _add_format(p)

    p = sub.add_parser("cycle", help="torques along the paper's digging cycle")
    _add_model(p)
    p.add_argument("--samples", type=_positive_int, default=200, metavar="N", help="time samples (default 200)")
    p.add_argument("--plot", type=_png_name, metavar="FILE.png",
                   help="write a PNG of torques and poses (needs matplotlib)")
    p.add_argument("--csv", type=_file_name, metavar="FILE", help="write the time series as CSV")
    _add_methods(p, "comma-separated methods (default: every available one)")
    _add_format(p)

    _add_actuation_commands(sub)
    _add_simulate_parser(sub)

    p = sub.add_parser("urdf", help="write the URDF of a model")
    _add_model(p)
    p.add_argument("-o", "--output", type=_file_name, metavar="FILE", help="output file (default: stdout)")
    p.add_argument("--allow-unphysical", action="store_true", help="write even if an inertia is physically impossible")

    p = sub.add_parser("params", help="write a parameter file to start from", epilog=_preset_descriptions(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", type=_name, default=DEFAULT_PRESET, metavar="NAME",
                   help=f"the preset to copy: {_preset_names()}")
    p.add_argument("-o", "--output", type=_file_name, metavar="FILE", help="output file (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    return parser


def _add_simulate_parser(sub):
    from backhoe.simulation.controllers import CONTROLLERS
    p = sub.add_parser("simulate", help="the machine in closed loop along the digging cycle (forward dynamics, RK4)")
    _add_model(p)
    p.add_argument("--controller", choices=tuple(CONTROLLERS), default="pd",
                   help="PD with gravity compensation, or computed torque (default pd)")
    p.add_argument("--dt", type=_positive_float, default=1e-3, metavar="S", help="RK4 step, s (default 0.001)")
    p.add_argument("--frequency", type=_positive_float, metavar="W",
                   help="natural frequency of the controller's gains, rad/s (default 100, lowered where RK4 "
                        "at --dt would be unstable)")
    _add_methods(p, "comma-separated methods: the first runs the reported loop, the others the same loop "
                    "for comparison (default pinocchio)")
    p.add_argument("--reference", metavar="FILE.csv",
                   help="track q(t) from a CSV with the columns of `backhoe cycle --csv` (default: the digging cycle)")
    p.add_argument("--soil", choices=("auto", "cycle", "none"), default="auto",
                   help="soil force: the cycle's profile at the simulated teeth (auto: with the digging cycle)")
    p.add_argument("--torque-limits", choices=("cylinders", "none"), default="cylinders",
                   help="clip each joint's torque to what its cylinder delivers, where the model has cylinders "
                        "(default), or none")
    p.add_argument("--payload", type=_finite_float, default=0.0, metavar="KG",
                   help="mass added at the bucket's COM, kg (default 0)")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG: reference vs simulated, torques, saturations")
    p.add_argument("--csv", metavar="FILE", help="write the time series as CSV")
    _add_format(p)


# --------------------------------------------------------------------------
# Turning arguments into library objects


def load_model_from_args(args):
    from backhoe.model.load import load_model
    if args.tip_frame is not None and args.urdf is None:
        raise BackhoeError("--tip-frame goes with --urdf")
    if args.urdf is not None:
        return load_model(urdf=args.urdf, tip_frame=args.tip_frame)
    if args.params is not None:
        return load_model(params=args.params)
    return load_model(args.preset if args.preset is not None else DEFAULT_PRESET)


def _vector(text: str, name: str, nq: int):
    items = [t.strip() for t in text.split(",")]
    values = []
    for item in items:
        try:
            value = float(item)
        except ValueError:
            raise BackhoeError(f"{name}: got {item!r} in {text!r}, expected {nq} comma-separated numbers") from None
        if not math.isfinite(value):
            raise BackhoeError(f"{name}: got {item!r}, expected finite numbers")
        values.append(value)
    if len(values) != nq:
        raise BackhoeError(f"{name}: got {len(values)} values ({text!r}), expected {nq}, one per joint")
    return values


def state_from_args(args, model):
    """(q, v, a, label) from --state or --q/--v/--a."""
    from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V
    if args.state and args.q is not None:
        raise BackhoeError("give --state or --q/--v/--a, not both")
    if args.q is None and (args.v is not None or args.a is not None):
        raise BackhoeError("--v and --a need --q")
    nq = model.nq
    if args.q is not None:
        zero = ",".join(["0"] * nq)
        return (_vector(args.q, "--q", nq), _vector(args.v or zero, "--v", nq),
                _vector(args.a or zero, "--a", nq), "given")
    state = args.state or ("paper" if model.chain.is_backhoe else "zero")
    if state == "paper":
        if not model.chain.is_backhoe:
            raise BackhoeError(f"--state paper needs the backhoe's joints swing, boom, arm, bucket; "
                               f"model {model.name!r} has {', '.join(model.joint_names)}")
        return list(PAPER_Q), list(PAPER_V), list(PAPER_A), "paper (Table I)"
    return [0.0] * nq, [0.0] * nq, [0.0] * nq, "zero"


def load_from_args(args):
    """A SoilLoad or None from --load / --soil-force."""
    from backhoe.soil import KOIVO_ETA, PAPER_LOAD, SoilLoad
    if args.load and args.soil_force is not None:
        raise BackhoeError("give --load or --soil-force, not both")
    if args.soil_force is None:
        if args.digging_angle is not None or args.eta is not None:
            raise BackhoeError("--digging-angle and --eta need --soil-force")
        return PAPER_LOAD if args.load == "paper" else None
    rho = math.radians(args.digging_angle if args.digging_angle is not None else 75.82)
    return SoilLoad(args.soil_force, rho, args.eta if args.eta is not None else KOIVO_ETA)


def methods_from_args(text, default):
    from backhoe import dynamics
    if text is None:
        return tuple(default)
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    if not names:
        raise BackhoeError(f"--methods: got {text!r}, expected comma-separated names of "
                           f"{', '.join(dynamics.available_methods())}")
    for name in names:
        dynamics.backend(name)  # UnknownNameError lists the available ones
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise BackhoeError(f"--methods: got {', '.join(twice)} more than once in {text!r}, expected each method once")
    return names


# --------------------------------------------------------------------------
# Commands


def _cmd_compare(args):
    from backhoe.reports.compare import compare_report, default_methods
    model = load_model_from_args(args)
    q, v, a, label = state_from_args(args, model)
    methods = methods_from_args(args.methods, default_methods(model))
    return model, compare_report(model, q, v, a, methods, load_from_args(args), label)


def _progress(args):
    """A status line on stderr when it is a terminal, none with --format json."""
    from backhoe.progress import Progress
    return Progress(enabled=False) if args.format == "json" else Progress()


def _cmd_check(args):
    from backhoe.reports.check import INDEPENDENT, check_report
    model = load_model_from_args(args)
    from backhoe import dynamics
    default = [m for m in INDEPENDENT if m in dynamics.available_methods()]
    methods = methods_from_args(args.methods, default)
    return model, check_report(model, methods, args.samples, args.seed, args.rtol, progress=_progress(args))


def _cmd_audit(args):
    from backhoe.reports.audit import audit_report
    return None, audit_report()


def _cmd_cycle(args):
    from backhoe.reports.compare import default_methods
    from backhoe.reports.cycle import cycle_report
    model = load_model_from_args(args)
    methods = methods_from_args(args.methods, default_methods(model))
    return model, cycle_report(model, methods, args.samples, plot=args.plot, csv_path=args.csv,
                               progress=_progress(args))


def _cmd_simulate(args):
    from backhoe.api import FORWARD_DEFAULT_METHOD
    from backhoe.reports.simulate import simulate_report
    model = load_model_from_args(args)
    methods = methods_from_args(args.methods, (FORWARD_DEFAULT_METHOD,))
    return model, simulate_report(model, methods, args.controller, args.dt, reference=args.reference,
                                  soil=args.soil, payload=args.payload, plot=args.plot, csv_path=args.csv,
                                  torque_limits=None if args.torque_limits == "none" else "cylinders",
                                  frequency=args.frequency)


def _write_or_print(text: str, path, force: bool = True):
    from pathlib import Path

    from backhoe.fileio import write_text_atomic
    if path is None:
        sys.stdout.write(text)
        return
    if not force and Path(path).is_file():
        raise BackhoeError(f"{path} exists; pass --force to overwrite it")
    write_text_atomic(path, text)
    print(f"wrote {path}", file=sys.stderr)


def _cmd_urdf(args):
    from backhoe.exceptions import UnphysicalModelError
    from backhoe.model.urdf import to_xml
    model = load_model_from_args(args)
    try:
        xml = to_xml(model.chain, allow_unphysical=args.allow_unphysical)
    except UnphysicalModelError as exc:  # the findings are in the one line: no warning lines before it
        raise BackhoeError(exc.advice("--allow-unphysical")) from None
    _emit_warnings(model.warnings)
    _write_or_print(xml, args.output)
    return 0


def _cmd_params(args):
    from backhoe.model import params
    _write_or_print(params.dumps(params.preset(args.preset)), args.output, force=args.force)
    return 0


def _add_actuation_commands(sub):
    p = sub.add_parser("actuators", help="cylinder lengths, forces (two ways), pressures, flows, power, pin loads")
    _add_model(p), _add_state(p), _add_load(p)
    p.add_argument("--method", default="newton_euler", metavar="M",
                   help="inverse-dynamics method for the virtual-work forces (default newton_euler)")
    _add_format(p)
    p = sub.add_parser("toolforces", help="ISO 6015 tool forces over the arm and bucket ranges")
    _add_model(p)
    p.add_argument("--samples", type=_positive_int, default=181, metavar="N",
                   help="angles per joint range (default 181)")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG of the envelope (needs matplotlib)")
    _add_format(p)


def _cmd_actuators(args):
    from backhoe.reports.actuators import actuators_report
    from backhoe.soil import soil_force_at
    model = load_model_from_args(args)
    q, v, a, label = state_from_args(args, model)
    load = load_from_args(args)
    force = None if load is None else soil_force_at(model.chain, q, load)
    methods_from_args(args.method, ())  # an unknown name lists the available ones
    return model, actuators_report(model, q, v, a, force, label, method=args.method)


def _cmd_toolforces(args):
    from backhoe.reports.actuators import toolforces_report
    model = load_model_from_args(args)
    return model, toolforces_report(model, args.samples, plot=args.plot)


_REPORT_COMMANDS = {"compare": _cmd_compare, "check": _cmd_check, "audit": _cmd_audit, "cycle": _cmd_cycle,
                    "actuators": _cmd_actuators, "toolforces": _cmd_toolforces}
_REPORT_COMMANDS["simulate"] = _cmd_simulate
_FILE_COMMANDS = {"urdf": _cmd_urdf, "params": _cmd_params}


def _emit_warnings(warnings):
    for line in warnings:
        print(f"warning: {line}", file=sys.stderr)


def _run(args) -> int:
    from backhoe.reports.report import render
    if args.command in _FILE_COMMANDS:
        return _FILE_COMMANDS[args.command](args)
    model, report = _REPORT_COMMANDS[args.command](args)
    warnings = (tuple(model.warnings) if model is not None else ()) + tuple(report.warnings)
    _emit_warnings(warnings)
    report.data.setdefault("warnings", list(warnings))
    sys.stdout.write(render(report, args.format))
    return 1 if report.failed else 0


_VECTOR_OPTIONS = ("--q", "--v", "--a")


def _attach_vectors(argv):
    """``--q -0.1,0.2`` -> ``--q=-0.1,0.2``: argparse would take the value for an option."""
    out, argv = [], list(argv)
    for k, token in enumerate(argv):
        if k > 0 and argv[k - 1] in _VECTOR_OPTIONS and out and out[-1] == argv[k - 1] \
                and token.startswith("-") and not token.startswith("--"):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def main(argv=None) -> int:
    """Entry point of the ``backhoe`` command; returns the exit code."""
    args = build_parser().parse_args(_attach_vectors(sys.argv[1:] if argv is None else argv))
    try:
        return _run(args)
    except BackhoeError as exc:
        print(f"backhoe {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"backhoe {args.command}: error: out of memory; use fewer --samples", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
