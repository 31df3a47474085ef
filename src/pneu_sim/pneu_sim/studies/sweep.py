"""Stability maps at scale: a sweep of held-contact runs over the axes a researcher asks about, on Dask.

``python -m pneu_sim.sweep [SPEC.yaml] [--env soft,stiff] [--delay 0:0.5:0.05] [--arch 4ch,tdpa,tdpa-er]
[--gains exp] [--force-gain -1] [--grip eq17,fingertip,0.5] [--hose-slave 0,5,10] [--hose-master 0] [--plant rig]
--out DIR [--scheduler ADDR | --workers N] [--plot FILE.png [--x delay_s] [--y grip] [--facet architecture]] [--json]``

Each axis is a comma list or ``start:stop:step`` (both ends included), on the command line or in a
specification file (:func:`read_spec`; a flag given overrides the file's axis).  ``--grip`` takes
``eq17``, ``fingertip`` or a firmness between them in [0, 1]; ``--force-gain`` a C_f (V/N) in place of the
gain set's (-1: the set's).  Each cell is a pure function of its
axes (:func:`run_cell`): the slave pressed on the obstacle and held there (the in-process simulator,
:func:`pneu_sim.studies.stability.contact_run`), its verdict by the one classifier
(:func:`pneu_sim.analysis.metrics.observation`), and the sampled-data linear model's prediction at the same
point (:func:`pneu_sim.studies.stability.dominant_mode`; for ``tdpa``/``tdpa-er`` the 4-channel law it adds
to).  The hoses: the slave's ``--hose-slave`` m and the master's ``--hose-master`` m (default 0: its valves
on its cylinder, as beside an MRI room).

The cells run on Dask (``distributed``): by default a local cluster, one single-threaded worker process per
core, its BLAS on one thread; ``--scheduler tcp://HOST:8786`` (or ``--scheduler-file F``) uses a running
cluster (``dask scheduler``, ``OPENBLAS_NUM_THREADS=1 dask worker --nthreads 1``, a dask-jobqueue
cluster).  A cell whose worker is lost is run again on another (the scheduler does it); a cell that raises
is an error of the sweep, named.  Progress and an ETA on stderr.

Results: ``DIR/results.parquet``, one row per cell: one column per axis, ``cell``
(the cell's id), ``observed``, ``verdict``, the dominant oscillation, ``predicted``,
``spectral_radius``, ``mode_Hz``, ``elapsed_s``, and the provenance (``commit``,
``params_sha256``; the package versions in the file's metadata).  Each finished cell is appended to
``DIR/cells.jsonl`` at once: a sweep stopped (or a cluster lost) is resumed by running the same command
again, which skips the cells already there and rewrites the parquet file.  Bad axes or an existing
``DIR`` of another sweep: exit code 2, one line, nothing run.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from pneu_sim.base.cli import integer_in, run_command
from pneu_sim.base.errors import ScenarioError

AXES = ("environment", "delay_s", "architecture", "gains", "grip", "hose_slave_m", "plant", "force_gain_V_per_N",
        "hose_master_m")
"""The sweep's axes, in the order of a cell's id and of the parquet file's columns."""
FLAGS = {"environment": "--env", "delay_s": "--delay", "architecture": "--arch", "gains": "--gains",
         "grip": "--grip", "hose_slave_m": "--hose-slave", "plant": "--plant", "force_gain_V_per_N": "--force-gain",
         "hose_master_m": "--hose-master"}
NUMERIC = ("delay_s", "hose_slave_m", "force_gain_V_per_N", "hose_master_m")
DEFAULTS = {"environment": "stiff", "delay_s": "0,0.1", "architecture": "4ch", "gains": "exp", "grip": "eq17",
            "hose_slave_m": "0", "plant": "rig", "force_gain_V_per_N": "-1", "hose_master_m": "0"}
GRIPS = ("eq17", "fingertip")
"""The operator's hand: Eq. (17)'s (``hand.yaml``), :data:`pneu_sim.studies.rig_study.FINGERTIP`, or a
firmness in [0, 1] between them (:func:`pneu_sim.studies.rig_study.grip_between`: 0 the fingertip, 1 Eq. 17's)."""
SET_GAIN = -1.0
"""``--force-gain``'s value for "the gain set's C_f"."""
MAX_FORCE_GAIN_V_PER_N = 100.0
MAX_CELLS = 100_000
SPEC_KEYS = ("axes", "params_dir")
"""The keys of a sweep's specification file (``SPEC.yaml``)."""


def parse_axis(flag: str, text: str, numeric: bool) -> list[Any]:
    """A comma list, or for a number ``start:stop:step`` (both ends, the step > 0); exit-2 error naming ``flag``."""
    text = text.strip()
    if not text:
        raise ScenarioError(flag, "empty")
    if numeric and ":" in text:
        parts = text.split(":")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise ScenarioError(flag, f"{text!r}: START:STOP:STEP, three numbers") from None
        if not (math.isfinite(start) and math.isfinite(stop) and step > 0 and stop >= start):
            raise ScenarioError(flag, f"{text!r}: needs STEP > 0 and STOP >= START")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_CELLS:
            raise ScenarioError(flag, f"{text!r}: {n} values")
        return [round(start + i * step, 12) for i in range(n)]
    values: list[Any] = [v.strip() for v in text.split(",")]
    if any(not v for v in values):
        raise ScenarioError(flag, f"{text!r}: an empty item")
    if numeric:
        try:
            values = [float(v) for v in values]
        except ValueError:
            raise ScenarioError(flag, f"{text!r}: not numbers") from None
        if not all(math.isfinite(v) for v in values):
            raise ScenarioError(flag, f"{text!r}: not finite")
    if len(set(values)) != len(values):
        raise ScenarioError(flag, f"{text!r}: a value twice")
    return values


def cell_id(cell: dict[str, Any]) -> str:
    """A cell's id: its axes' values, in :data:`AXES` order (``stiff|0.1|4ch|exp|eq17|5|rig|-1|0``)."""
    return "|".join(f"{cell[a]:g}" if a in NUMERIC else str(cell[a]) for a in AXES)


def cells(axes: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Every combination of the axes' values, in :data:`AXES` order (the last axis fastest)."""
    return [dict(zip(AXES, combo)) for combo in itertools.product(*(axes[a] for a in AXES))]


def check_axes(axes: dict[str, list[Any]], model: Any) -> None:
    """Refuse (exit 2, naming the flag) a value no cell can run with."""
    from pneu_sim.config.registry import ARCHITECTURES, PLANTS
    from pneu_sim.model.environment import ENVIRONMENTS
    from pneu_sim.model.rig import MAX_HOSE_M

    choices = {"environment": [e for e in ENVIRONMENTS if e != "free"], "architecture": list(ARCHITECTURES),
               "gains": sorted(model.gain_sets), "plant": list(PLANTS)}
    for axis, allowed in choices.items():
        for v in axes[axis]:
            if v not in allowed:
                raise ScenarioError(FLAGS[axis], f"{v!r}: choose from {', '.join(allowed)}")
    for v in axes["grip"]:
        if v not in GRIPS and grip_firmness(v) is None:
            raise ScenarioError("--grip", f"{v!r}: {', '.join(GRIPS)} or a firmness in [0, 1] (0: fingertip, 1: eq17)")
    for v in axes["force_gain_V_per_N"]:
        if v != SET_GAIN and not 0.0 < v <= MAX_FORCE_GAIN_V_PER_N:
            raise ScenarioError("--force-gain", f"{v:g}: -1 (the gain set's) or a C_f in (0, "
                                f"{MAX_FORCE_GAIN_V_PER_N:g}] V/N")
    for v in axes["delay_s"]:
        if not 0.0 <= v <= 10.0:
            raise ScenarioError("--delay", f"{v:g}: a delay in [0, 10] s")
        if abs(v * 1e9 / model.period_ns - round(v * 1e9 / model.period_ns)) > 1e-6:
            raise ScenarioError("--delay", f"{v:g}: not a whole number of {model.period_ns / 1e6:g} ms periods")
    for axis in ("hose_slave_m", "hose_master_m"):
        for v in axes[axis]:
            if not 0.0 <= v <= MAX_HOSE_M:
                raise ScenarioError(FLAGS[axis], f"{v:g}: a length in [0, {MAX_HOSE_M:g}] m")
    n = math.prod(len(axes[a]) for a in AXES)
    if n > MAX_CELLS:
        raise ScenarioError("--delay", f"{n} cells: at most {MAX_CELLS}")


def grip_firmness(text: str) -> float | None:
    """A ``--grip`` value as a firmness in [0, 1] (None: not a number in [0, 1])."""
    try:
        v = float(text)
    except ValueError:
        return None
    return v if 0.0 <= v <= 1.0 else None


def cell_model(model: Any, cell: dict[str, Any]) -> tuple[Any, str]:
    """The model of ``cell`` (its grip, its C_f) and the name of its gain set in it."""
    from pneu_sim.studies.rig_study import FINGERTIP, grip_between, with_grip
    from pneu_sim.studies.stability import with_force_gain

    grip = cell["grip"]
    if grip == "fingertip":
        model = with_grip(model, FINGERTIP)
    elif grip != "eq17":
        model = with_grip(model, grip_between(model.hand, float(grip)))
    gains = cell["gains"]
    cf = float(cell["force_gain_V_per_N"])
    if cf != SET_GAIN:  # the set's C_y with this C_f
        model, gains = with_force_gain(model, model.gain_sets[gains].position_gain_V_per_m, cf)
    return model, gains


_MODELS: dict[str | None, Any] = {}


def _model(params_dir: str | None) -> Any:
    """The model of ``params_dir``, loaded once per worker process."""
    if params_dir not in _MODELS:
        from pneu_sim.config.loader import load_model

        _MODELS[params_dir] = load_model(params_dir)
    return _MODELS[params_dir]


def cell_point(params_dir: str | None, cell: dict[str, Any]) -> dict[str, Any]:
    """One cell's point: :func:`pneu_sim.studies.stability.predicted_and_observed` on its model (its grip and
    C_f) with its hoses (``hose_slave_m``, ``hose_master_m``: exactly no line at 0).  The report's
    stability sweeps are these points."""
    from pneu_sim.model.rig import HoseLengths
    from pneu_sim.studies.stability import predicted_and_observed

    model, gains = cell_model(_model(params_dir), cell)
    hose: Any = HoseLengths(master_m=float(cell["hose_master_m"]), slave_m=float(cell["hose_slave_m"]))
    return predicted_and_observed(model, cell["environment"], gains, cell["architecture"], float(cell["delay_s"]),
                                  cell["plant"], hose)


ROW_FIELDS = ("observed", "verdict", "phase", "signal", "frequency_Hz", "amplitude", "growth_per_s",
              "contact_fraction_last_s", "predicted", "spectral_radius", "mode_Hz")
"""A cell's results in its row (:func:`run_cell`), beside its axes."""


def run_cell(params_dir: str | None, cell: dict[str, Any]) -> dict[str, Any]:
    """One cell: the held-contact run's verdict and the linear model's prediction (a flat row, no NaN)."""
    t = time.perf_counter()
    point = cell_point(params_dir, cell)
    row = {**cell, "cell": cell_id(cell), **{k: point[k] for k in ROW_FIELDS}, "elapsed_s": time.perf_counter() - t}
    for k in ("spectral_radius", "mode_Hz", "contact_fraction_last_s"):
        row[k] = float(row[k])
    for k, v in row.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"cell {row['cell']}: {k} is {v}")
    return row


def provenance(params_dir: str | None) -> dict[str, str]:
    """The project's commit (``git describe``; ``unknown`` outside a checkout), the parameter files' SHA-256,
    the versions of the packages that compute a cell."""
    from importlib.metadata import version

    from pneu_sim.model.params import params_dir as default_dir

    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                                text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    h = hashlib.sha256()
    base = Path(params_dir or default_dir())
    for f in sorted(base.iterdir()):
        if f.is_file():
            h.update(f.name.encode() + b"\0" + f.read_bytes())
    versions = {p: version(p) for p in ("numpy", "scipy", "numba", "dask", "distributed", "pyarrow")}
    return {"commit": commit, "params_sha256": h.hexdigest(), **{f"version_{k}": v for k, v in versions.items()}}


def _journal(out: Path) -> dict[str, dict[str, Any]]:
    path = out / "cells.jsonl"
    done: dict[str, dict[str, Any]] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            if line.strip():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a kill: that cell runs again
                    continue
                done[row["cell"]] = row
    return done


def write_parquet(out: Path, rows: list[dict[str, Any]], prov: dict[str, str]) -> Path:
    """``out/results.parquet``: the rows (in the sweep's order), the provenance as columns and metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = list(rows[0]) if rows else list(AXES)
    table = pa.Table.from_pylist([{**{c: r.get(c) for c in cols}, "commit": prov["commit"],
                                   "params_sha256": prov["params_sha256"]} for r in rows])
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           b"pneu_sweep": json.dumps(prov).encode()})
    tmp = out / "results.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / "results.parquet")  # never a half-written results file
    return out / "results.parquet"


def sweep(axes: dict[str, list[Any]], out: Path, *, params_dir: str | None = None, client: Any = None,
          progress: Any = None) -> dict[str, Any]:
    """Run every cell of ``axes`` not in ``out/cells.jsonl`` yet on ``client`` (a ``distributed.Client``),
    journal each as it finishes, write ``out/results.parquet``; a summary."""
    from distributed import as_completed

    out.mkdir(parents=True, exist_ok=True)
    spec = {a: axes[a] for a in AXES}
    spec_file = out / "sweep.json"
    if spec_file.exists() and json.loads(spec_file.read_text())["axes"] != spec:
        raise ScenarioError("--out", f"{out} holds another sweep (its sweep.json): choose a new directory")
    spec_file.write_text(json.dumps({"axes": spec, "params_dir": params_dir}, indent=1))
    todo = cells(spec)
    done = _journal(out)
    wanted = {cell_id(c) for c in todo}
    done = {k: v for k, v in done.items() if k in wanted}
    pending = [c for c in todo if cell_id(c) not in done]
    t0 = time.monotonic()
    computed = 0
    if pending:
        futures = [client.submit(run_cell, params_dir, c, key=f"pneu-cell-{cell_id(c)}", pure=False) for c in pending]
        with open(out / "cells.jsonl", "a") as journal:
            for fut in as_completed(futures):
                row = fut.result()  # a cell that raised: the sweep stops, naming it (its worker's traceback)
                fut.release()
                journal.write(json.dumps(row) + "\n")
                journal.flush()
                done[row["cell"]] = row
                computed += 1
                if progress is not None:
                    rate = computed / max(1e-9, time.monotonic() - t0)
                    progress(computed, len(pending), (len(pending) - computed) / rate)
    prov = provenance(params_dir)
    rows = [done[cell_id(c)] for c in todo]
    path = write_parquet(out, rows, prov)
    return {"cells": len(todo), "computed": computed, "resumed": len(todo) - computed, "results": str(path),
            "elapsed_s": time.monotonic() - t0, "provenance": prov,
            "verdicts": {v: sum(1 for r in rows if r["observed"] == v) for v in ("stable", "unstable", None)}}


def margin_task(params_dir: str | None, entry: dict) -> float:
    """One margin of :func:`pneu_sim.studies.margins.margin_series` located on its series' model (a task)."""
    from pneu_sim.studies.margins import locate

    cell = {**entry["series"], entry["along"]: "eq17" if entry["along"] == "grip" else entry["bracket"][1]}
    model, gains = cell_model(_model(params_dir), cell)  # along the grip: Eq. 17's hand, the series' C_f
    return locate(model, gains, entry)


def margins(rows: list[dict[str, Any]], out: Path, *, params_dir: str | None = None, client: Any = None) -> list[dict]:
    """The linear model's margins along the sweep's delay and grip axes beside the simulator's verdicts
    (:func:`pneu_sim.studies.margins.margin_series`), each bracketed margin located on ``client``; written to
    ``out/margins.json``."""
    from pneu_sim.studies.margins import margin_series

    entries = margin_series(rows, AXES)
    futures = [(e, client.submit(margin_task, params_dir, e, pure=False)) for e in entries if e["bracket"]]
    for e, fut in futures:
        e["linear"] = float(fut.result())
    tmp = out / "margins.json.tmp"
    tmp.write_text(json.dumps(entries, indent=1))
    os.replace(tmp, out / "margins.json")
    return entries


def margins_text(entries: list[dict]) -> list[str]:
    """One line per margin: the series, the linear margin, the simulator's first unstable grid value."""
    lines = []
    for e in entries:
        delay = e["along"] == "delay_s"

        def show(v: float | None, fmt: str, delay: bool = delay) -> str:
            if v is None:
                return "none on the grid"
            return f"{v:{fmt}} s" if delay else f"firmness {v:{fmt}}"

        key = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in e["series"].values())
        lines.append(f"{'delay margin' if delay else 'critical grip'} [{key}]: linear {show(e['linear'], '.3f')}, "
                     f"simulator first unstable {show(e['simulator'], 'g')}: "
                     + ("agree" if e["agree"] else "DISAGREE") + " (within one grid step)")
    return lines


ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""A worker's BLAS on one thread (for workers started by hand: ``dask worker`` with these in its environment);
a local cluster sets them itself (:func:`pneu_sim.base.parallel.one_blas_thread`)."""


def local_cluster(workers: int | None = None) -> Any:
    """The sweep's local cluster: :func:`pneu_sim.base.parallel.local_cluster` (one worker per core)."""
    from pneu_sim.base.parallel import local_cluster as cluster

    return cluster(workers)


def read_spec(path: Path) -> tuple[dict[str, str], str | None]:
    """The axes (as the command line's texts) and the parameter directory of a specification file.

    ``SPEC.yaml`` holds ``axes:`` (a mapping from axis names, :data:`AXES`, to a list of values, one value,
    or a text as the flags take it: ``0:0.5:0.05``, ``soft,stiff``) and optionally ``params_dir:`` (relative
    to the file's directory).  Axes it does not give take the command line's or the defaults.

    Raises
    ------
    ParameterError
        The file cannot be read or is not such a mapping (naming the file and the key).
    """
    import yaml

    from pneu_sim.base.errors import ParameterError

    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ParameterError(str(path), "", f"cannot be read ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        raise ParameterError(str(path), "", f"not YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("axes"), dict):
        raise ParameterError(str(path), "axes", "a mapping from axis names to values is needed")
    for key in doc:
        if key not in SPEC_KEYS:
            raise ParameterError(str(path), str(key), f"unknown key; the keys are {', '.join(SPEC_KEYS)}")
    texts: dict[str, str] = {}
    for axis, value in doc["axes"].items():
        if axis not in AXES:
            raise ParameterError(str(path), f"axes.{axis}", f"unknown axis; the axes are {', '.join(AXES)}")
        items = value if isinstance(value, list) else [value]
        if not items or not all(isinstance(v, (str, int, float)) and not isinstance(v, bool) for v in items):
            raise ParameterError(str(path), f"axes.{axis}", "a value, a list of values or a text like 0:0.5:0.05")
        texts[axis] = ",".join(str(v) for v in items)
    params = doc.get("params_dir")
    if params is not None and not isinstance(params, str):
        raise ParameterError(str(path), "params_dir", "a directory name")
    return texts, None if params is None else str((path.parent / params).resolve())


def parse_axes(texts: dict[str, str], source: str | None = None) -> dict[str, list[Any]]:
    """Every axis's values from its text (:func:`parse_axis`); an error names the flag, or ``source``'s key."""
    from pneu_sim.base.errors import ParameterError

    axes: dict[str, list[Any]] = {}
    for a in AXES:
        try:  # a grip's firmness range too: 0:1:0.25
            axes[a] = parse_axis(FLAGS[a], texts[a], a in NUMERIC or (a == "grip" and ":" in texts[a]))
        except ScenarioError as exc:
            if source is None:
                raise
            raise ParameterError(source, f"axes.{a}", exc.reason) from None
        if a == "grip":  # a firmness in its shortest form: 0.50 and 0.5 are one grip
            axes[a] = [v if v in GRIPS or grip_firmness(str(v)) is None else f"{float(v):g}" for v in axes[a]]
            if len(set(axes[a])) != len(axes[a]):
                raise ScenarioError(FLAGS[a], f"{texts[a]!r}: a grip twice")
    return axes


def _show_progress(done: int, total: int, eta_s: float) -> None:
    print(f"cells {done} of {total}, ETA {eta_s:.0f} s", file=sys.stderr, flush=True)


def build_parser() -> argparse.ArgumentParser:
    """The command line: a specification file, a flag per axis, where it runs and what it draws."""
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("spec", nargs="?", type=Path, default=None, metavar="SPEC.yaml",
                        help="a specification file: axes: {axis: values}, params_dir:; a flag given overrides its axis")
    for axis in AXES:
        parser.add_argument(FLAGS[axis], default=None, metavar="LIST",
                            help=f"{axis}: a comma list" + (" or START:STOP:STEP" if axis in NUMERIC else "")
                                 + f" (default {DEFAULTS[axis]})")
    parser.add_argument("--out", type=Path, required=True, help="the sweep's directory (results.parquet; resumable)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR", help="a running Dask scheduler (tcp://HOST:8786)")
    parser.add_argument("--scheduler-file", default=None, metavar="FILE", help="or its scheduler file")
    parser.add_argument("--workers", default=None, metavar="N", help="local cluster: worker processes (default: "
                                                                     "one per core)")
    parser.add_argument("--params-dir", default=None, metavar="DIR", help="parameter directory")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                        help="draw the map: the cells over --x and --y, a panel per --facet value")
    parser.add_argument("--x", default="delay_s", choices=NUMERIC, help="the map's horizontal axis")
    parser.add_argument("--y", default="grip", choices=AXES, help="the map's vertical axis (categories)")
    parser.add_argument("--facet", default="architecture", choices=AXES, help="one panel per value of this axis")
    parser.add_argument("--margins", action="store_true",
                        help="also the linear model's delay margins and critical grips along the delay and grip "
                             "axes, located by bisection, beside the simulator's verdicts (DIR/margins.json)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    return parser


def checked_axes(args: argparse.Namespace) -> tuple[dict[str, list[Any]], int | None]:
    """The sweep's axes (the file's, then the flags given over them) and the local cluster's worker count, every
    option checked against the model before any cell is computed (exit 2 naming the flag or the file's key)."""
    given = {a: getattr(args, FLAGS[a][2:].replace("-", "_")) for a in AXES}
    spec_texts: dict[str, str] = {}
    spec_axes = None
    if args.spec is not None:
        spec_texts, spec_params = read_spec(args.spec)
        if args.params_dir is None and spec_params is not None:
            args.params_dir = spec_params
        # the file's axes first, checked as its keys; then the flags given, checked as flags
        spec_axes = parse_axes({a: spec_texts.get(a, DEFAULTS[a]) for a in AXES}, str(args.spec))
    axes = parse_axes({a: given[a] if given[a] is not None else spec_texts.get(a, DEFAULTS[a]) for a in AXES})
    from pneu_sim.config.loader import load_model

    model = load_model(args.params_dir)
    if spec_axes is not None:
        from pneu_sim.base.errors import ParameterError

        try:
            check_axes(spec_axes, model)
        except ScenarioError as exc:
            bad = next((a for a, f in FLAGS.items() if f == exc.argument), None)
            raise ParameterError(str(args.spec), "axes" if bad is None else f"axes.{bad}", exc.reason) from None
    check_axes(axes, model)
    if args.out.exists() and not args.out.is_dir():
        raise ScenarioError("--out", f"{args.out} is not a directory")
    if args.scheduler and args.scheduler_file:
        raise ScenarioError("--scheduler", "give --scheduler or --scheduler-file, not both")
    workers = None if args.workers is None else integer_in("--workers", args.workers, 1, 512)
    if args.plot is not None:
        from pneu_sim.base.cli import check_writable

        check_writable("--plot", args.plot, ".png")
        if len({args.x, args.y, args.facet}) != 3:
            raise ScenarioError("--facet", "--x, --y and --facet must be three different axes")
    if args.scheduler_file and not Path(args.scheduler_file).is_file():
        raise ScenarioError("--scheduler-file", f"{args.scheduler_file}: no such file")
    return axes, workers


def run_sweep(args: argparse.Namespace, axes: dict[str, list[Any]], workers: int | None) -> dict:
    """The cells on the cluster (a running scheduler, or a local one of ``workers``), the margins if asked, the
    map if asked: the sweep's summary."""
    from distributed import Client

    cluster = None
    if args.scheduler or args.scheduler_file:
        client = Client(args.scheduler, scheduler_file=args.scheduler_file, timeout="30s")
    else:
        cluster = local_cluster(workers)
        client = Client(cluster)
    try:
        n = len(cells(axes))
        print(f"sweep of {n} cells on {len(client.scheduler_info()['workers'])} workers ({client.scheduler.address})",
              file=sys.stderr, flush=True)
        res = sweep(axes, args.out, params_dir=args.params_dir, client=client, progress=_show_progress)
        if args.margins:
            import pyarrow.parquet as pq

            print("margins: locating the linear model's boundaries", file=sys.stderr, flush=True)
            res["margins"] = margins(pq.read_table(res["results"]).to_pylist(), args.out,
                                     params_dir=args.params_dir, client=client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if args.plot is not None:
        import pyarrow.parquet as pq

        from pneu_sim.analysis.plots import plot_sweep_map

        plot_sweep_map(pq.read_table(res["results"]).to_pylist(), args.plot, x=args.x, y=args.y, facet=args.facet,
                       title=f"held contact, {res['cells']} cells:\nsimulator (fill), sampled-data model (rings, line)")
        res["plot"] = str(args.plot)
    return res


def print_summary(res: dict, args: argparse.Namespace) -> None:
    """The sweep's summary on stdout: the verdicts, where the results are, the margins, the map."""
    v = res["verdicts"]
    print(f"{res['cells']} cells ({res['computed']} computed, {res['resumed']} from an earlier run) in "
          f"{res['elapsed_s']:.0f} s: {v['stable']} stable, {v['unstable']} unstable"
          + (f", {v[None]} too short to judge" if v[None] else ""))
    print(f"results {res['results']}")
    if args.margins:
        print("\n".join(margins_text(res["margins"])))
        print(f"margins {args.out / 'margins.json'}")
    if args.plot is not None:
        print(f"plot {args.plot}")


def command(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    axes, workers = checked_axes(args)
    res = run_sweep(args, axes, workers)
    if args.json:
        print(json.dumps({**res, "verdicts": {str(k): v for k, v in res["verdicts"].items()}}, sort_keys=True))
        return 0
    print_summary(res, args)
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))

