"""Reports of ``backhoe actuators`` (one state) and ``backhoe toolforces`` (the ISO 6015 envelope).

JSON is SI (m, m/s, N, Pa, m³/s, W), its keys ending in their unit
(docs/DESIGN.md, "Bad input and outputs"); the bare keys of earlier versions
(``length``, ``force``, ``pins``, ...) are written beside them for one more
version, listed in ``deprecated_keys``.  Tables show kN, bar, L/min and kW,
labelled.  CSV is long: one row per (item, quantity) with its SI unit.
"""

from __future__ import annotations

import numpy as np

from backhoe.actuation import cylinders as actuation
from backhoe.actuation.force_balance import PIN_DOC, PIN_NAMES
from backhoe.actuation.tool_forces import tool_forces
from backhoe.fileio import OutputFile
from backhoe.model.actuators import CYLINDER_NAMES
from backhoe.reports.plot_toolforces import toolforces_figure_png
from backhoe.reports.report import Report, table
from backhoe.soil import PAPER_LOAD

CYLINDER_FIELDS = (("length", "m"), ("velocity", "m/s"), ("moment_arm", "m"), ("force", "N"),
                   ("pressure_head", "Pa"), ("pressure_rod", "Pa"), ("flow", "m^3/s"), ("power", "W"))
UNIT_SUFFIX = {"m": "m", "m/s": "m_s", "N": "N", "Pa": "Pa", "m^3/s": "m3_s", "W": "W"}  # unit -> JSON key suffix
CYLINDER_KEYS = {f: f"{f}_{UNIT_SUFFIX[unit]}" for f, unit in CYLINDER_FIELDS}  # bare (deprecated) -> with unit
# JSON: the deprecated keys (written for one more version) -> the keys that replace them
ACTUATORS_DEPRECATED_KEYS = {**{f"cylinders.<cylinder>.{old}": f"cylinders.<cylinder>.{new}"
                                for old, new in CYLINDER_KEYS.items()},
                             "tip_force": "tip_force_N", "force_balance": "force_balance_N", "pins": "pin_forces_N"}
TOOLFORCES_DEPRECATED_KEYS = {"working_pressure": "working_pressure_Pa", "arm_angles": "arm_angles_rad",
                              "bucket_angles": "bucket_angles_rad"}
BAR = 1e5  # Pa
LITRE_PER_MINUTE = 1e-3 / 60.0  # m³/s


def _number(x):
    return None if x is None else float(x)


def _fmt(x, scale: float = 1.0, digits: str = "{:.4g}") -> str:
    return "-" if x is None else digits.format(float(x) / scale + 0.0)


def _deg(angle: float) -> str:
    return f"{round(float(np.degrees(angle)), 1) + 0.0:.1f}"  # + 0.0: no "-0.0"


def actuators_report(model, q, v, a, tip_force, label: str, method: str = "newton_euler") -> Report:
    """Cylinders, pin loads and the agreement of the two force formulations at one state."""
    state = actuation.actuator_state(model, q, v, a, tip_force, method=method)
    cylinders = {name: {f: _number(getattr(state.cylinders[name], f)) for f, _ in CYLINDER_FIELDS}
                 for name in CYLINDER_NAMES}
    balance = {name: float(state.forces_balance[k]) for k, name in enumerate(CYLINDER_NAMES)}
    pins = {name: [float(x) for x in state.pins[name]] for name in PIN_NAMES}
    tip = None if tip_force is None else [float(x) for x in tip_force]
    data = {"model": model.name, "state": label, "joints": list(model.joint_names),
            "q": list(map(float, q)), "v": list(map(float, v)), "a": list(map(float, a)),
            "tip_force_N": tip, "method": method, "cylinders": _json_cylinders(cylinders),
            "force_balance_N": balance, "pin_forces_N": pins, "pin_meaning": dict(PIN_DOC),
            "max_rel_diff": state.max_rel_diff, "findings": state.findings,
            "tip_force": tip, "force_balance": balance, "pins": pins, "deprecated_keys": ACTUATORS_DEPRECATED_KEYS}
    rows: list[list[object]] = [["item", "quantity", "unit", "value"]]
    for name in CYLINDER_NAMES:
        rows += [[name, f, unit, cylinders[name][f]] for f, unit in CYLINDER_FIELDS]
        rows.append([name, "force_balance", "N", balance[name]])
    for name in PIN_NAMES:
        rows += [[name, f"force_{axis}", "N", pins[name][i]] for i, axis in enumerate("xyz")]
    rows.append(["comparison", "max_rel_diff", "1", state.max_rel_diff])
    return Report(data, _actuators_table(model, label, method, tip_force, state, cylinders, balance, pins), rows)


def _json_cylinders(cylinders) -> dict:
    """Per cylinder the keys with their unit, then the deprecated bare ones."""
    return {name: {**{CYLINDER_KEYS[f]: x for f, x in fields.items()}, **fields} for name, fields in cylinders.items()}


def _actuators_table(model, label, method, tip_force, state, cylinders, balance, pins) -> str:
    load = "none" if tip_force is None else f"{np.round(tip_force, 1).tolist()} N at the teeth"
    text = f"model {model.name}, state {label}, soil load {load}\n\n"
    header = ["cylinder", "length [m]", "rate [m/s]", "dl/dq [m]", f"force [kN] ({method})",
              "force [kN] (force balance)", "p_head [bar]", "p_rod [bar]", "flow [L/min]", "power [kW]"]
    text += table(header, [[n, _fmt(c["length"]), _fmt(c["velocity"]), _fmt(c["moment_arm"]),
                            _fmt(c["force"], 1e3), _fmt(balance[n], 1e3), _fmt(c["pressure_head"], BAR),
                            _fmt(c["pressure_rod"], BAR), _fmt(c["flow"], LITRE_PER_MINUTE),
                            _fmt(c["power"], 1e3)] for n, c in cylinders.items()])
    text += "\npin loads (force balance, in the boom plane, world frame) [N]\n"
    text += table(["pin", "Fx", "Fy", "Fz", "|F|"],
                  [[n, *(f"{x:.1f}" for x in f), f"{np.linalg.norm(f):.1f}"] for n, f in pins.items()])
    text += (f"\ncylinder forces, virtual work ({method}) vs force balance: max rel diff "
             f"{state.max_rel_diff:.3e}\n")
    text += "".join(f"note: {line}\n" for line in state.findings)
    return text


def toolforces_report(model, samples: int, plot=None) -> Report:
    """The ISO 6015 tool forces over the arm and bucket ranges; its file is the PNG for ``plot`` if given.

    The caller checks ``plot`` before and writes the file after
    (:func:`backhoe.fileio.write_outputs`).
    """
    result = tool_forces(model, samples)
    paper = model.name.startswith("patel2014")
    working_pressure = {"bucket": result.bucket_working_pressure, "arm": result.arm_working_pressure}
    data = {"model": model.name, "samples": samples,
            "working_pressure_Pa": working_pressure,
            "bucket_cylinder": {"max_N": result.bucket_max, "at_bucket_angle_rad": result.bucket_max_angle},
            "arm_cylinder": {"max_N": result.arm_max, "at_arm_angle_rad": result.arm_max_angles[0],
                             "at_bucket_angle_rad": result.arm_max_angles[1],
                             "max_at_largest_tip_radius_N": result.arm_max_full_radius,
                             "largest_tip_radius_pose_rad": list(result.arm_max_full_radius_angles)},
            "arm_angles_rad": result.arm_angles, "bucket_angles_rad": result.bucket_angles,
            "bucket_force_N": result.bucket_force,
            "working_pressure": working_pressure, "arm_angles": result.arm_angles,
            "bucket_angles": result.bucket_angles, "deprecated_keys": TOOLFORCES_DEPRECATED_KEYS}
    text = (f"model {model.name}: ISO 6015 tool forces at the teeth, each cylinder alone at its working "
            f"pressure ({result.bucket_working_pressure / BAR:g} bar bucket, {result.arm_working_pressure / BAR:g} bar "
            f"arm), over the joint limits ({samples} angles per joint)\n\n")
    text += table(["tool force", "max [kN]", "at arm [deg]", "at bucket [deg]"],
                  [["bucket cylinder (breakout)", f"{result.bucket_max / 1e3:.3f}", "any",
                    _deg(result.bucket_max_angle)],
                   ["arm cylinder", f"{result.arm_max / 1e3:.3f}", _deg(result.arm_max_angles[0]),
                    _deg(result.arm_max_angles[1])],
                   ["arm cylinder, largest tip radius", f"{result.arm_max_full_radius / 1e3:.3f}",
                    _deg(result.arm_max_full_radius_angles[0]), _deg(result.arm_max_full_radius_angles[1])]])
    if paper:
        ratio = result.bucket_max / PAPER_LOAD.resistive_force
        data["paper_breakout_force_N"] = PAPER_LOAD.resistive_force
        data["bucket_max_over_paper"] = ratio
        text += (f"\nthe paper's breakout force is {PAPER_LOAD.resistive_force:g} N (the soil force of Table I, from "
                 f"the authors' digging-force calculation); the cylinder layout we chose for its machine gives a "
                 f"bucket-cylinder tool force of at most {result.bucket_max:.0f} N, {ratio:.2f} times that\n")
    files: tuple[OutputFile, ...] = ()
    if plot is not None:
        files = (OutputFile(str(plot), toolforces_figure_png(result, model.name,
                                                             PAPER_LOAD.resistive_force if paper else None)),)
        data["files"] = {"plot": files[0].path}
    return Report(data, text, _toolforces_rows(result), files=files)


def _toolforces_rows(result) -> list:
    """The CSV: a header, then one row per pose of the grid (arm angle outer, bucket angle inner)."""
    rows: list[list[object]] = [["arm_angle_rad", "bucket_angle_rad", "bucket_cylinder_tool_force_N",
                                 "arm_cylinder_tool_force_N"]]
    bucket_angles, bucket_force = result.bucket_angles.tolist(), result.bucket_force.tolist()
    for beta, arm_row in zip(result.arm_angles.tolist(), result.arm_force.tolist()):
        rows += [[beta, gamma, bucket, arm] for gamma, bucket, arm in zip(bucket_angles, bucket_force, arm_row)]
    return rows
