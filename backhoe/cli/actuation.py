"""The commands on the hydraulic actuation: ``actuators`` (one state) and ``toolforces`` (ISO 6015)."""

from __future__ import annotations

import argparse

from backhoe.actuation.tool_forces import DEFAULT_GRID, MAX_GRID, MIN_GRID, check_grid
from backhoe.cli import parser as options
from backhoe.cli.arguments import load_from_args, load_model_from_args, methods_from_args, state_from_args
from backhoe.cli.output import check_files_before_work
from backhoe.cli.parser import Command
from backhoe.exceptions import StateError
from backhoe.reports.actuators import actuators_report, toolforces_report
from backhoe.soil import soil_force_at


def add_actuators(sub):
    p = sub.add_parser("actuators", help="cylinder lengths, forces (two ways), pressures, flows, power, pin loads")
    options.add_model(p), options.add_state(p), options.add_load(p)
    p.add_argument("--method", default="newton_euler", metavar="M",
                   help="inverse-dynamics method for the virtual-work forces (default newton_euler)")
    options.add_format(p)


def run_actuators(args):
    model = load_model_from_args(args)
    q, v, a, label = state_from_args(args, model)
    load = load_from_args(args)
    force = None if load is None else soil_force_at(model.chain, q, load)
    methods_from_args(args.method, ())  # an unknown name lists the available ones
    return model, actuators_report(model, q, v, a, force, label, method=args.method)


def add_toolforces(sub):
    p = sub.add_parser("toolforces", help="ISO 6015 tool forces over the arm and bucket ranges")
    options.add_model(p)
    p.add_argument("--samples", type=_grid_option, default=DEFAULT_GRID, metavar="N",
                   help=f"angles per joint range, {MIN_GRID} to {MAX_GRID:,} (fewer step over the maxima; "
                        f"the grid has N² poses, one CSV row each) (default {DEFAULT_GRID})")
    options.add_plot(p, "write a PNG of the envelope (needs matplotlib)")
    options.add_format(p)


def _grid_option(text: str) -> int:
    """The type of toolforces --samples: the range of :func:`backhoe.actuation.tool_forces.check_grid`."""
    try:
        value: object = int(text)
    except ValueError:
        value = text
    try:
        return check_grid(value)
    except StateError as exc:
        raise argparse.ArgumentTypeError(f"got {exc.value}, expected {exc.expected}") from None


def run_toolforces(args):
    model = load_model_from_args(args)
    check_files_before_work(args.plot)
    return model, toolforces_report(model, args.samples, plot=args.plot)


COMMANDS = {"actuators": Command(add_actuators, run_actuators),
            "toolforces": Command(add_toolforces, run_toolforces)}
