# The map of docs/figures/sweep_map.png: held on the stiff obstacle, the slave's 5 m hoses, rig model, exp gains.
#   python -m pneu_sim.sweep docs/sweeps/map_stiff_5m.yaml --out sweeps/map_stiff_5m --plot sweep_map.png
axes:
  environment: stiff
  delay_s: "0:0.5:0.05"
  architecture: [4ch, tdpa, tdpa-er]
  gains: exp
  grip: [eq17, fingertip]
  hose_slave_m: 5
  plant: rig
