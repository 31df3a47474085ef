#!/usr/bin/env bash
# Regenerates the figures of docs/ with the project's own commands:
#
#   bash scripts/docs_figures.sh
#
#   docs/figures/run_stiff_0.1.png     python -m pneu_sim.simulate stiff 0.1 --no-bag --plot ...
#   docs/figures/hybrid_matrix.png     python -m pneu_sim.transparency --plot ...
#   docs/figures/stability.png         python -m pneu_sim.report (its stability.png)
#   docs/figures/tdpa_vs_4ch.png       python -m pneu_sim.report (its beyond_controllers.png)
#   docs/figures/displayed.png         python -m pneu_sim.report (its displayed.png; also python -m pneu_sim.displayed --plot)
#   docs/figures/sweep_map.png         python -m pneu_sim.sweep docs/sweeps/map_stiff_5m.yaml --plot (66 cells on Dask)
#   docs/figures/margins_map.png       python -m pneu_sim.sweep docs/sweeps/margins_fingertip_soft_5m.yaml --margins --plot (231 cells)
#
# The report takes about 4 minutes on 2 cores; everything runs in the venv of scripts/dev.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/docs/figures"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
dev() { bash "$root/scripts/dev.sh" python "$@"; }
dev -m pneu_sim.simulate stiff 0.1 --no-bag --quiet --plot "$tmp/run_stiff_0.1.png" >/dev/null
dev -m pneu_sim.transparency --plot "$tmp/hybrid_matrix.png" >/dev/null
dev -m pneu_sim.report --out "$tmp/report" >/dev/null
cp "$tmp/report/stability.png" "$tmp/stability.png"
cp "$tmp/report/beyond_controllers.png" "$tmp/tdpa_vs_4ch.png"
cp "$tmp/report/displayed.png" "$tmp/displayed.png"
dev -m pneu_sim.sweep "$root/docs/sweeps/map_stiff_5m.yaml" --out "$tmp/sweep" --plot "$tmp/sweep_map.png" >/dev/null
dev -m pneu_sim.sweep "$root/docs/sweeps/margins_fingertip_soft_5m.yaml" --margins --out "$tmp/margins" \
    --plot "$tmp/margins_map.png" --x delay_s --y grip --facet architecture >/dev/null
for f in run_stiff_0.1 hybrid_matrix stability tdpa_vs_4ch displayed sweep_map margins_map; do
  mv "$tmp/$f.png" "$out/$f.png"
  echo "wrote docs/figures/$f.png"
done
