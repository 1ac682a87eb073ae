"""The commands on the hydraulic actuation: ``actuators`` (one state) and ``toolforces`` (ISO 6015)."""

from __future__ import annotations

from backhoe.actuation.tool_forces import DEFAULT_GRID, MAX_GRID, MIN_GRID, check_grid
from backhoe.cli import parser as options
from backhoe.cli.arguments import load_from_args, load_model_from_args, methods_from_args, state_from_args
from backhoe.cli.output import check_files_before_work
from backhoe.cli.parser import Command
from backhoe.exceptions import BackhoeError
from backhoe.reports.actuators import actuators_report, toolforces_report
from backhoe.soil import soil_force_at

ACTUATORS_DEFAULT_METHOD = "newton_euler"


def add_actuators(sub):
    p = sub.add_parser("actuators", help="cylinder lengths, forces (two ways), pressures, flows, power, pin loads")
    options.add_model(p), options.add_state(p), options.add_load(p)
    options.add_methods(p, "the one inverse-dynamics method for the virtual-work forces (default newton_euler)")
    p.add_argument("--method", metavar="M", help="deprecated spelling of --methods with one method")
    options.add_format(p)


def actuators_method(args) -> tuple:
    """(the one method of --methods or of its deprecated spelling --method, the deprecation warnings)."""
    if args.method is not None and args.methods is not None:
        raise BackhoeError("give --methods, not both --methods and --method (its deprecated spelling)")
    option, text = ("--method", args.method) if args.method is not None else ("--methods", args.methods)
    methods = methods_from_args(text, (ACTUATORS_DEFAULT_METHOD,))
    if len(methods) != 1:
        raise BackhoeError(f"{option}: got {text!r}, expected one method (the forces are computed by one)")
    return methods[0], (("--method is deprecated; use --methods",) if option == "--method" else ())


def run_actuators(args):
    model = load_model_from_args(args)
    q, v, a, label = state_from_args(args, model)
    load = load_from_args(args)
    force = None if load is None else soil_force_at(model.chain, q, load)
    method, notes = actuators_method(args)
    report = actuators_report(model, q, v, a, force, label, method=method)
    report.warnings = notes + tuple(report.warnings)
    return model, report


def add_toolforces(sub):
    p = sub.add_parser("toolforces", help="ISO 6015 tool forces over the arm and bucket ranges")
    options.add_model(p)
    p.add_argument("--samples", type=options.checked_whole_number(check_grid), default=DEFAULT_GRID, metavar="N",
                   help=f"angles per joint range, {MIN_GRID} to {MAX_GRID:,} (fewer step over the maxima; "
                        f"the grid has N² poses, one CSV row each) (default {DEFAULT_GRID})")
    options.add_plot(p, "write a PNG of the envelope (needs matplotlib)")
    options.add_force(p)
    options.add_format(p)


def run_toolforces(args):
    model = load_model_from_args(args)
    check_files_before_work(args, "--plot")
    return model, toolforces_report(model, args.samples, plot=args.plot)


COMMANDS = {"actuators": Command(add_actuators, run_actuators),
            "toolforces": Command(add_toolforces, run_toolforces)}
