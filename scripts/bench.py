"""Benchmark: microseconds per state of each method, as ratios to Pinocchio loops in the same run.

    python scripts/bench.py                 # table
    python scripts/bench.py --json          # one JSON object
    python scripts/bench.py --sizes 1 1000 --robots patel2014

For each robot and N (default 1, 1,000 and 100,000 seeded random states) it
times, per method, ``inverse_dynamics`` with a tip force (the soil load on the
backhoe, a random force elsewhere) and ``mass_matrix``; and two Pinocchio
Python loops over the same states: the *bare* loop (``rnea`` per state, no
external force: the cheapest thing Pinocchio offers from Python, the baseline
of the targets) and the *user* loop with the tip force (frame kinematics, the
force moved into the joint frame as ``fext``, ``rnea``).  Each figure is the
best of ``--repeat`` runs.  Robots of 2, 6 and 7 joints from
example-robot-data beside the 4-joint backhoe show how each method grows with
the number of joints.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import backhoe  # noqa: E402
from backhoe import dynamics  # noqa: E402
from backhoe.compare import default_methods, random_states  # noqa: E402

ERD = {"double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
       "ur5": "ur_description/urdf/ur5_robot.urdf",
       "z1": "z1_description/urdf/z1.urdf"}
ROBOTS = ("patel2014", "double_pendulum", "ur5", "z1")


def load(name: str):
    if name in ERD:
        robots = importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")
        return backhoe.load_model(urdf=Path(str(robots)) / ERD[name])
    return backhoe.load_model(name)


def best_time(function, repeat: int) -> float:
    """Best wall time of ``repeat`` calls, s."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def pinocchio_loops(model, q, v, a, forces):
    """The two baseline loops a user writes in Python, as closures over the states."""
    import pinocchio as pin
    from backhoe.dynamics.pinocchio_ import tip_external_forces
    pm = model.pin_model
    configs = [pm.config(x) for x in q]

    def bare():
        for k in range(len(configs)):
            pin.rnea(pm.model, pm.data, configs[k], v[k], a[k])

    def with_force():
        for k in range(len(configs)):
            pin.framesForwardKinematics(pm.model, pm.data, configs[k])
            pin.rnea(pm.model, pm.data, configs[k], v[k], a[k], tip_external_forces(pm, forces[k]))
    return bare, with_force


def bench_robot(name: str, sizes, repeat: int) -> list:
    model = load(name)
    methods = default_methods(model)
    rows = []
    for n in sizes:
        q, v, a, forces = random_states(model, n, seed=1, swing_at_rest="paper" in methods)
        reps = repeat if n < 100_000 else max(1, repeat // 2)
        reps_small = max(reps, 200) if n == 1 else reps
        bare, with_force = pinocchio_loops(model, q, v, a, forces)
        t_bare = best_time(bare, reps_small) / n
        t_user = best_time(with_force, reps_small) / n
        for method in methods:
            t_tau = best_time(lambda: backhoe.inverse_dynamics(model, q, v, a, method=method, tip_force=forces),
                              reps_small) / n
            t_mass = best_time(lambda: backhoe.mass_matrix(model, q, method=method), reps_small) / n
            rows.append({"robot": name, "nq": model.nq, "N": n, "method": method,
                         "tau_us": 1e6 * t_tau, "mass_us": 1e6 * t_mass,
                         "pin_bare_us": 1e6 * t_bare, "pin_user_us": 1e6 * t_user,
                         "tau_vs_bare": t_tau / t_bare, "tau_vs_user": t_tau / t_user,
                         "mass_vs_bare": t_mass / t_bare})
            print(f"  {name} N={n} {method}: tau {1e6 * t_tau:.3f} us/state", file=sys.stderr)
    return rows


def machine() -> dict:
    return {"python": platform.python_version(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "numpy": np.__version__, "pin": importlib.metadata.version("pin")}


def table(rows) -> str:
    from backhoe.report import table as render
    header = ["robot", "nq", "N", "method", "tau µs/state", "M µs/state", "pin bare µs", "pin+F µs",
              "tau/bare", "tau/pin+F", "M/bare"]
    body = [[r["robot"], str(r["nq"]), str(r["N"]), r["method"], r["tau_us"], r["mass_us"], r["pin_bare_us"],
             r["pin_user_us"], r["tau_vs_bare"], r["tau_vs_user"], r["mass_vs_bare"]] for r in rows]
    return render(header, body, "{:.3g}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 1000, 100_000])
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=ROBOTS)
    parser.add_argument("--repeat", type=int, default=5, help="runs per figure, best kept (default 5)")
    args = parser.parse_args(argv)
    rows = [row for name in args.robots for row in bench_robot(name, args.sizes, args.repeat)]
    if args.json:
        print(json.dumps({"machine": machine(), "methods": list(dynamics.available_methods()),
                          "results": rows}, indent=2))
    else:
        print(f"machine: {machine()}")
        print(table(rows), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
