"""Tuning the passivity controllers on a named tuning set, judging them on a held-out set.

``tdpa`` and ``tdpa-er`` have three parameters of their own (``params/control.yaml``, ``passivity``):
the damper's lag ``tau_a`` (``damping_time_constant_s``), the speed threshold as a multiple of the
velocity estimate's noise (``velocity_noise_multiple``), and, for ``tdpa-er`` only, the reflection time
``tau_r`` (``reflection_time_s``).  The 4-channel gains are the paper's (``sim``, ``exp``), not tuned here.

Tuning (:func:`tune`), on :data:`TUNING_SET` only: first ``tau_a`` x the multiple on ``tdpa``
(:data:`GRID_TDPA`), then ``tau_r`` on ``tdpa-er`` with those two fixed (:data:`GRID_REFLECTION`).  Each
candidate's cost (:func:`cost`) is, over the set's cases, the mean of its contact-force error and its
free-motion tracking error, each as a ratio to 4ch's in the same case (1 + 1 = 2: no cost at all), plus
:data:`UNSTABLE_PENALTY` for each case held in contact that is unstable and for each scenario in which it
sustains a slow periodic mode that 4ch's does not.  The least cost wins; a tie
(within :data:`TIE`) goes to the value in ``params/control.yaml``.

Judging (:func:`held_out`), on :data:`HELD_OUT_SET`: other delays, obstacles, hoses, jitter and loss,
none of its cases in the tuning set; 4ch, tdpa and tdpa-er with the chosen parameters, each case's
held-contact verdict, the scenario's verdict, its contact-force and free-motion errors.

``python -m pneu_sim.tuning [--json] [--jobs N]`` (about 4 min on 2 cores).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

import argparse
import dataclasses
import json
import sys
import time
from dataclasses import dataclass

from pneu_sim.base.cli import json_safe, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.control.tdpa import PARAMS_SECTION, passivity_params
from pneu_sim.studies.rig_study import FINGERTIP_FAILURE_DELAY_S


@dataclass(frozen=True)
class Case:
    """One teleoperation case: obstacle, grip (``hand``: Eq. 17's; ``fingertip``), one-way delay (s), hose
    length (m), delay jitter (s), loss probability; on the rig model with the experimental gains."""

    environment: str
    grip: str
    delay_s: float
    hose_m: float
    jitter_s: float = 0.0
    loss: float = 0.0

    @property
    def label(self) -> str:
        extra = (f", jitter {1e3 * self.jitter_s:g} ms" if self.jitter_s else "") + (
            f", loss {100 * self.loss:g} %" if self.loss else "")
        return f"{self.environment}, {self.grip}, {self.delay_s:g} s, {self.hose_m:g} m{extra}"


TUNING_SET = (Case("stiff", "hand", 0.0, 5.0), Case("stiff", "hand", 0.1, 5.0), Case("soft", "hand", 0.1, 5.0),
              Case("soft", "fingertip", FINGERTIP_FAILURE_DELAY_S, 5.0))
"""Eq. (17)'s hand on both obstacles at 0 and 0.1 s, and the fingertip grip on the soft obstacle past its margin
(:data:`pneu_sim.studies.rig_study.FINGERTIP_FAILURE_DELAY_S`, 0.13 s: the one grip found that makes 4ch unstable,
so the controller must act), 5 m hoses, no jitter, no loss."""
HELD_OUT_SET = (Case("soft", "fingertip", 0.1, 5.0), Case("soft", "fingertip", 0.2, 5.0),
                Case("stiff", "fingertip", 0.5, 10.0), Case("soft", "hand", 0.5, 10.0),
                Case("stiff", "hand", 0.2, 0.0, jitter_s=0.01, loss=0.1),
                Case("soft", "fingertip", 0.05, 0.0, jitter_s=0.005), Case("soft", "hand", 0.025, 5.0, loss=0.1),
                Case("stiff", "fingertip", 0.025, 10.0, jitter_s=0.002, loss=0.05))
"""None of them in the tuning set: the fingertip grip at other delays (0.025-0.2 s; tuned at 0.13 s only), on the
stiff obstacle and with 0 and 10 m hoses; Eq. (17)'s hand at 0.025-0.5 s with 0, 5 or 10 m hoses; jitter
and loss."""
GRID_TDPA = {"damping_time_constant_s": (0.002, 0.005, 0.01, 0.02, 0.05), "velocity_noise_multiple": (3.0, 10.0, 30.0)}
GRID_REFLECTION = {"reflection_time_s": (0.02, 0.05, 0.1, 0.2, 0.5)}
UNSTABLE_PENALTY = 10.0
DELAYED_MODE_MAX_HZ = 10.0
"""A sustained periodic oscillation below this, Hz, in a scenario's phase is a delayed-loop mode: penalized
like an unstable held contact (the chambers' hose ringing, 15-32 Hz, is the plant's own and is not)."""
TIE = 0.01
"""Costs within this of the least are a tie."""


def evaluate(model: Model, case: Case, architecture: str) -> dict:
    """One case, one architecture: held-contact verdict and the standard scenario's metrics."""
    from pneu_sim.studies.displayed import grip_model
    from pneu_sim.studies.rig_study import contact, scenario_run

    m = grip_model(model, case.grip)
    held = contact(m, case.environment, "exp", case.delay_s, architecture=architecture, hose_m=case.hose_m,
                   jitter_s=case.jitter_s, loss=case.loss)
    run = scenario_run(m, case.environment, case.delay_s, architecture=architecture, hose_m=case.hose_m,
                       jitter_s=case.jitter_s, loss=case.loss)
    return {"case": case.label, "architecture": architecture, "held": held["observed"], "verdict": run["verdict"],
            "delayed_mode": delayed_mode(run["phases"]),
            "contact_force_rms_N": run["contact_force_rms_N"], "free_tracking_rms_mm": run["free_tracking_rms_mm"]}


def delayed_mode(phases: dict) -> str | None:
    """The phase of a scenario that diverges, or sustains a periodic oscillation below
    :data:`DELAYED_MODE_MAX_HZ` (the delayed loop's modes; the hoses ring at 15-32 Hz), or None."""
    for name, p in phases.items():
        if p["verdict"] == "diverged" or (p["verdict"] == "oscillating" and p["kind"] == "periodic"
                                          and p.get("frequency_Hz") is not None
                                          and p["frequency_Hz"] < DELAYED_MODE_MAX_HZ):
            return name
    return None


def cost(rows: list[dict], reference: list[dict]) -> float:
    """Mean over cases of (force error + free-motion error), each relative to ``reference`` (4ch), plus
    :data:`UNSTABLE_PENALTY` per case unstable held in contact and per scenario with a delayed-loop mode
    (:func:`delayed_mode`) that 4ch's does not have.

    A metric the reference does not have either (a scenario that never reaches the obstacle has no contact
    force error) counts as 1, no cost; one the reference has and the candidate lacks costs the penalty."""
    total = 0.0
    for r, ref in zip(rows, reference, strict=True):
        for key in ("contact_force_rms_N", "free_tracking_rms_mm"):
            if ref[key] is None:
                total += 1.0 if r[key] is None else UNSTABLE_PENALTY
            else:
                total += UNSTABLE_PENALTY if r[key] is None else r[key] / ref[key]
        total += UNSTABLE_PENALTY * (r["held"] == "unstable")
        total += UNSTABLE_PENALTY * (r.get("delayed_mode") is not None and ref.get("delayed_mode") is None)
    return total / len(rows)


def _with(model: Model, **changes):
    return model.with_law_params(PARAMS_SECTION, **changes)


def _candidates(grid: dict) -> list[dict]:
    out: list[dict] = [{}]
    for key, values in grid.items():
        out = [{**c, key: v} for c in out for v in values]
    return out


def _choose(scored: list[tuple[dict, float]], current: dict) -> dict:
    """The least cost; among those within :data:`TIE` of it, the parameter file's value if there."""
    best = min(scored, key=lambda pc: pc[1])
    ties = [p for p, c in scored if c <= best[1] + TIE]
    return next((p for p in ties if all(current[k] == v for k, v in p.items())), best[0])


def tune(model: Model, cases=TUNING_SET, jobs: int | None = None, progress=lambda _m: None) -> dict:
    """Both stages on ``cases`` (module docstring): every candidate's cost and the chosen values."""
    from pneu_sim.base.parallel import executor

    current = dataclasses.asdict(passivity_params(model))
    with executor(jobs) as pool:
        ref_f = [pool.submit(evaluate, model, c, "4ch") for c in cases]
        stage1 = [(p, [pool.submit(evaluate, _with(model, **p), c, "tdpa") for c in cases])
                  for p in _candidates(GRID_TDPA)]
        reference = [f.result() for f in ref_f]
        scored1 = []
        for p, futs in stage1:
            scored1.append((p, cost([f.result() for f in futs], reference)))
            progress(f"tdpa {p}: cost {scored1[-1][1]:.3f}")
        chosen = _choose(scored1, current)
        stage2 = [(p, [pool.submit(evaluate, _with(model, **chosen, **p), c, "tdpa-er") for c in cases])
                  for p in _candidates(GRID_REFLECTION)]
        scored2 = []
        for p, futs in stage2:
            scored2.append((p, cost([f.result() for f in futs], reference)))
            progress(f"tdpa-er {p}: cost {scored2[-1][1]:.3f}")
        chosen = {**chosen, **_choose(scored2, current)}
    return {"tuning_set": [c.label for c in cases], "reference": reference,
            "tdpa": [{"params": p, "cost": c} for p, c in scored1],
            "tdpa-er": [{"params": p, "cost": c} for p, c in scored2],
            "chosen": chosen, "current": {k: current[k] for k in chosen},
            "chosen_is_current": all(current[k] == v for k, v in chosen.items())}


def held_out(model: Model, chosen: dict, cases=HELD_OUT_SET, jobs: int | None = None, progress=lambda _m: None) -> list[dict]:
    """4ch, tdpa and tdpa-er (with ``chosen``) on every held-out case."""
    from pneu_sim.base.parallel import executor

    m = _with(model, **chosen)
    with executor(jobs) as pool:
        futs = [(c, a, pool.submit(evaluate, m, c, a)) for c in cases for a in ("4ch", "tdpa", "tdpa-er")]
        rows = []
        for c, a, f in futs:
            rows.append(f.result())
            progress(f"held out {c.label}, {a}: held {rows[-1]['held']}, scenario {rows[-1]['verdict']}")
    return rows


def _f(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def markdown(result: dict) -> list[str]:
    """The tuning's costs, the choice, and the held-out table."""
    lines = ["Tuning set: " + "; ".join(result["tuning_set"]) + ".", "",
             "| stage | candidate | cost |", "|---|---|---|"]
    for stage in ("tdpa", "tdpa-er"):
        for row in result[stage]:
            p = ", ".join(f"{k} {v:g}" for k, v in row["params"].items())
            lines.append(f"| {stage} | {p} | {row['cost']:.3f} |")
    lines += ["", "A cost of 2 is 4ch's; each penalty adds 10 / (number of cases).", "",
              "Chosen: " + ", ".join(f"{k} {v:g}" for k, v in result["chosen"].items())
              + (" (the values of params/control.yaml)" if result["chosen_is_current"] else
                 " (params/control.yaml has " + ", ".join(f"{k} {v:g}" for k, v in result["current"].items()) + ")"),
              "", "| held-out case | arch | held in contact | scenario (slow mode in) | contact f_h-f_e RMS (N) | "
              "free RMS (mm) |", "|---|---|---|---|---|---|"]
    for r in result["held_out"]:
        mode = f" ({r['delayed_mode']})" if r.get("delayed_mode") else ""
        lines.append(f"| {r['case']} | {r['architecture']} | {r['held']} | {r['verdict']}{mode} | "
                     f"{_f(r['contact_force_rms_N'], '.3f')} | {_f(r['free_tracking_rms_mm'], '.4f')} |")
    return lines


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.tuning", description=__doc__.split("\n")[0])
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--jobs", type=int, default=None, metavar="N", help="worker processes (default: one per CPU)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    args = parser.parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        raise ScenarioError("--jobs", f"must be >= 1, got {args.jobs}")
    from pneu_sim.config.loader import load_model

    model = load_model(args.params_dir)
    def say(s: str) -> None:
        print(f"[tuning] {s}", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    result = tune(model, jobs=args.jobs, progress=say)
    result["held_out_set"] = [c.label for c in HELD_OUT_SET]
    result["held_out"] = held_out(model, result["chosen"], jobs=args.jobs, progress=say)
    result["elapsed_s"] = time.perf_counter() - t0
    print(json.dumps(json_safe(result), indent=1, allow_nan=False) if args.json else "\n".join(markdown(result)))
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
