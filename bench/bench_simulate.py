"""Benchmark of the in-process simulator: its speed against real time.

    bash scripts/dev.sh python bench/bench_simulate.py [--repeat N] [--no-write]

Measures, in one run on this machine, the wall time of the 10 s ``stiff 0.1``
scenario (median of N runs after one warm-up that pays imports and JIT
compilation): without a bag, with the full bag, and with the pure-Python
kernel (``PNEU_NO_JIT=1``, in a subprocess); profiles the bag run to show
where the time goes; checks the accuracy of the integrator against a tight
LSODA reference (tests/pneu_sim/reference.py) at the same time.  Writes the figures into ``BENCHMARKS.md``
between the markers of its section.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks_md import markers, write_section

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = markers("bench_simulate")


RIG = {"gains": "exp", "plant": "rig", "hose_m": 10.0}
"""The rig model with 10 m hoses: friction, leakage, the valve's lag, sensors, 50 segments per hose."""


def _timed_runs(repeat: int, with_bag: bool, **scenario_kwargs) -> list[float]:
    from pneu_sim.config.loader import load_model
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import simulate

    model = load_model()
    scenario = Scenario("stiff", 0.1, **scenario_kwargs)
    times = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_sim_"))
    try:
        for i in range(repeat + 1):
            out = tmp / f"run{i}" if with_bag else None
            t0 = time.perf_counter()
            simulate(scenario, model, out)
            dt = time.perf_counter() - t0
            if i > 0:  # the first run pays imports and JIT compilation
                times.append(dt)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return times


def _profile() -> list[tuple[str, float]]:
    from pneu_sim.config.loader import load_model
    from pneu_sim.config.scenario import Scenario
    from pneu_sim.studies.simulate import simulate

    model = load_model()
    tmp = Path(tempfile.mkdtemp(prefix="bench_prof_"))
    prof = cProfile.Profile()
    try:
        simulate(Scenario("stiff", 0.1), model, tmp / "warm")
        prof.enable()
        simulate(Scenario("stiff", 0.1), model, tmp / "run")
        prof.disable()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    stats = pstats.Stats(prof)
    groups = {"plant kernel (numba)": 0.0, "bag writer (rosbags MCAP)": 0.0,
              "CDR serialization": 0.0, "delay line": 0.0, "controller": 0.0,
              "sensor read / driver glue": 0.0, "simulator loop and other": 0.0}
    total = 0.0
    for (filename, _line, func), (_cc, _nc, tt, _ct, _callers) in stats.stats.items():
        total += tt
        if "rosbags" in filename or "pneu_msgs_py/bag.py" in filename or func in ("write", "write_record"):
            key = "bag writer (rosbags MCAP)"
        elif "pneu_msgs_py/cdr.py" in filename:
            key = "CDR serialization"
        elif "pneu_sim/control/delay.py" in filename or "heapq" in filename or func in ("heappush", "heappop"):
            key = "delay line"
        elif "pneu_sim/control/four_channel.py" in filename:
            key = "controller"
        elif "pneu_sim/drivers/sim_plant.py" in filename or "pneu_sim/model/hand.py" in filename:
            key = "sensor read / driver glue"
        elif "pneu_sim/model/kernel.py" in filename or "numba" in filename or func in ("advance", "sensed_force"):
            key = "plant kernel (numba)"
        else:
            key = "simulator loop and other"
        groups[key] += tt
    return [(k, v / total) for k, v in sorted(groups.items(), key=lambda kv: -kv[1])]


def _pure_python_time() -> float:
    code = ("import time; from pneu_sim.config.scenario import Scenario; from pneu_sim.config.loader import load_model; "
            "from pneu_sim.studies.simulate import simulate; m = load_model(); "
            "simulate(Scenario('stiff', 0.1, duration_s=1.0), m, None); t = time.perf_counter(); "
            "simulate(Scenario('stiff', 0.1), m, None); print(time.perf_counter() - t)")
    env = dict(os.environ, PNEU_NO_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _cold_cli(repeat: int, with_bag: bool) -> list[float]:
    """Wall time of the whole command in a fresh process (imports and JIT cache load included)."""
    times = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_cli_"))
    try:
        for i in range(repeat):
            args = ["--out", str(tmp / f"b{i}")] if with_bag else ["--no-bag"]
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "pneu_sim.simulate", "stiff", "0.1", "--quiet", *args],
                           check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return times


def _load_times(repeat: int) -> tuple[list[float], list[float]]:
    """Fresh processes: ``load_model()`` after the imports, and the ``scipy.optimize`` import it used to need.

    Formerly the valve fit's balance pressures came from ``scipy.optimize.brentq``; importing
    it was most of the loading time.  :mod:`pneu_sim.base.roots` gives the same floats without it.
    """
    load = ("import time, pneu_sim.studies.simulate, pneu_sim.config.loader as s; t = time.perf_counter(); "
            "m = s.load_model(); m.force_gain_N_per_V; print(time.perf_counter() - t)")
    scipy = ("import time, pneu_sim.studies.simulate, pneu_sim.config.loader as s; t = time.perf_counter(); "
             "import scipy.optimize; print(time.perf_counter() - t)")
    out = []
    for code in (load, scipy):
        times = []
        for _ in range(repeat):
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
            times.append(float(r.stdout.strip()))
        out.append(times)
    return out[0], out[1]


def _import_time() -> float:
    code = ("import time; t = time.perf_counter(); import pneu_sim.studies.simulate, pneu_msgs_py.bag, "
            "pneu_sim.model.kernel as k; k.advance; print(time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def _accuracy() -> float:
    sys.path.insert(0, str(ROOT / "tests" / "pneu_sim"))
    from reference import integrator_error_m  # type: ignore

    return integrator_error_m()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-write", action="store_true", help="print only, do not update BENCHMARKS.md")
    args = parser.parse_args()
    print("timing without bag ...", file=sys.stderr)
    no_bag = _timed_runs(args.repeat, False)
    print("timing with bag ...", file=sys.stderr)
    with_bag = _timed_runs(args.repeat, True)
    print("rig model, 10 m hoses ...", file=sys.stderr)
    rig0 = _timed_runs(args.repeat, False, **RIG)
    rig1 = _timed_runs(args.repeat, True, **RIG)
    rig_tdpa = _timed_runs(args.repeat, False, architecture="tdpa", **RIG)
    print("model loading ...", file=sys.stderr)
    load_now, scipy_import = _load_times(3)
    print("pure-Python kernel ...", file=sys.stderr)
    pure = _pure_python_time()
    print("cold command ...", file=sys.stderr)
    cold0, cold1 = _cold_cli(3, False), _cold_cli(3, True)
    imports = _import_time()
    print("profiling ...", file=sys.stderr)
    profile = _profile()
    print("accuracy ...", file=sys.stderr)
    err = _accuracy()
    duration = 10.0
    m0, m1 = statistics.median(no_bag), statistics.median(with_bag)
    lines = [
        BEGIN,
        "## In-process simulator speed (`bench/bench_simulate.py`)",
        "",
        f"Measured {time.strftime('%Y-%m-%d')} on this machine ({os.cpu_count()} cores, "
        f"Python {platform.python_version()}), one run of "
        f"`bash scripts/dev.sh python bench/bench_simulate.py --repeat {args.repeat}`. "
        "Scenario `stiff 0.1`, 10 s simulated at 500 Hz (5 001 control periods, 4 RK4 substeps each, master and slave). "
        "Median of the runs after one warm-up (imports, JIT compilation and bag-writer set-up of the first run excluded; "
        "the whole command in a fresh process is in the last two rows).",
        "",
        "| configuration | wall time (median) | faster than real time | runs |",
        "| --- | --- | --- | --- |",
        f"| no bag, numba kernel | {m0:.3f} s | {duration / m0:.1f}x | " + ", ".join(f"{t:.3f}" for t in no_bag) + " |",
        f"| full bag (15 topics, {55_215} messages), numba kernel | {m1:.3f} s | {duration / m1:.1f}x | "
        + ", ".join(f"{t:.3f}" for t in with_bag) + " |",
        f"| no bag, pure-Python kernel (`PNEU_NO_JIT=1`) | {pure:.3f} s | {duration / pure:.1f}x | 1 |",
        f"| whole command `python -m pneu_sim.simulate stiff 0.1 --no-bag`, fresh process | "
        f"{statistics.median(cold0):.3f} s | {duration / statistics.median(cold0):.1f}x | "
        + ", ".join(f"{t:.3f}" for t in cold0) + " |",
        f"| whole command with the bag, fresh process | {statistics.median(cold1):.3f} s | "
        f"{duration / statistics.median(cold1):.1f}x | " + ", ".join(f"{t:.3f}" for t in cold1) + " |",
        f"| rig model (`--plant rig --hose 10 --gains exp`), no bag | {statistics.median(rig0):.3f} s | "
        f"{duration / statistics.median(rig0):.1f}x | " + ", ".join(f"{t:.3f}" for t in rig0) + " |",
        f"| rig model, 10 m hoses, full bag | {statistics.median(rig1):.3f} s | "
        f"{duration / statistics.median(rig1):.1f}x | " + ", ".join(f"{t:.3f}" for t in rig1) + " |",
        f"| rig model, 10 m hoses, `--arch tdpa`, no bag | {statistics.median(rig_tdpa):.3f} s | "
        f"{duration / statistics.median(rig_tdpa):.1f}x | " + ", ".join(f"{t:.3f}" for t in rig_tdpa) + " |",
        "",
        "The rig rows integrate 2 x 50 hose segments per cylinder (the largest number the 0.5 ms RK4 substep "
        "keeps stable with the capacitance correction, `lines.auto_segments`), each with its mass, flow, two "
        "wall-friction and one heat-exchange state (5 states a segment), LuGre friction, leakage, the valve's "
        "spool lag and the sensor chain.",
        "",
        f"Loading the model (`scenario.load_model()` and K_F, fresh process, after the imports): "
        f"{statistics.median(load_now) * 1e3:.0f} ms (" + ", ".join(f"{t * 1e3:.0f}" for t in load_now)
        + " ms). Formerly the valve fit's balance pressures were found with `scipy.optimize.brentq`, whose "
        f"import alone takes {statistics.median(scipy_import) * 1e3:.0f} ms here ("
        + ", ".join(f"{t * 1e3:.0f}" for t in scipy_import) + " ms; cProfile put 0.65 s of a 0.68 s loading, and "
        "1.7 s on a busier day, in it); `pneu_sim.base.roots.brentq`, a port of SciPy's C routine, gives the same "
        "floats without it (tested bit for bit).",
        "",
        f"A fresh process's time is mostly start-up: {imports:.2f} s of imports (numpy, scipy, numba, "
        "rosbags), then reading and checking the parameter files "
        "and loading the compiled kernel from numba's cache; the simulation itself is the "
        f"{m0:.2f} s (no bag) and {m1:.2f} s (bag) of the first rows.",
        "",
        f"Accuracy at these settings: the integrator's position error against LSODA (rtol 1e-10, tests/pneu_sim/reference.py) "
        f"on the 1 rad/s validation input over 10 s is {err:.2e} m (requirement 1e-6 m).",
        "",
        "Where the time of the bag run goes (cProfile, share of total self time):",
        "",
        "| part | share |",
        "| --- | --- |",
    ] + [f"| {k} | {100 * v:.0f} % |" for k, v in profile] + ["", END]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        path = write_section("bench_simulate", text)
        print(f"updated {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
