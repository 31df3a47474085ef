# The margins of docs/figures/margins_map.png: the fingertip grip's failure (soft obstacle, 5 m hoses on both
# sides, rig model, exp gains, 4ch) over delay x grip firmness (0: the fingertip grip, 1: Eq. 17's hand).
#   python -m pneu_sim.sweep docs/sweeps/margins_fingertip_soft_5m.yaml --margins --out sweeps/margins \
#       --plot margins_map.png --x delay_s --y grip --facet architecture
axes:
  environment: soft
  delay_s: "0:0.2:0.01"
  architecture: 4ch
  gains: exp
  grip: "0:1:0.1"
  hose_slave_m: 5
  hose_master_m: 5
  plant: rig
