"""Print the paper's scenario table as Markdown, from `python -m pneu_sim.simulate ... --json`.

    bash scripts/dev.sh python bench/paper_table.py [--params-dir DIR] [--arch A] [--gains G]

Every figure is what the simulator prints for that scenario (10 s, seed 0).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys


def main() -> int:
    from pneu_sim.analysis.metrics import observation, oscillation_text

    parser = argparse.ArgumentParser()
    parser.add_argument("--params-dir", default=None)
    parser.add_argument("--arch", default="4ch")
    parser.add_argument("--gains", default="sim")
    parser.add_argument("--delays", default="0,0.01,0.1")
    args = parser.parse_args()
    print("| env | delay (s) | verdict | free tracking RMS (mm) | free-motion peak f_h (N) | contact f_h - f_e RMS (N) "
          "| peak f_e (N) | contact tracking RMS (mm) | worst phase: oscillation | HF content y_s RMS (mm) | HF peak (Hz) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for env in ("stiff", "soft"):
        for delay in args.delays.split(","):
            cmd = [sys.executable, "-m", "pneu_sim.simulate", env, delay, "--no-bag", "--json",
                   "--arch", args.arch, "--gains", args.gains]
            if args.params_dir:
                cmd += ["--params-dir", args.params_dir]
            r = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
            st = r["stability"]
            print(f"| {env} | {delay} | {st['verdict']} | {r['free_tracking_rms_mm']:.3f} | "
                  f"{r['free_force_peak_N']:.2f} | {r['contact_force_rms_N']:.2f} | {r['contact_force_peak_N']:.1f} | "
                  f"{r['contact_tracking_rms_mm']:.2f} | "
                  f"{'-' if st['verdict'] == 'stable' else st['phase'] + ': ' + oscillation_text(observation(st))} | "
                  f"{st['hf_position_rms_mm']:.3f} | "
                  f"{st['hf_peak_Hz']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
