# 4-channel controller: rate and gain sets (docs/model-and-control.md, "Control").
/**:
  ros__parameters:
    control:
      rate_Hz: 500.0
      substeps: 4                      # RK4 substeps of the simulated plant per period
    gains:
      sim:                             # paper's simulation gains
        position_gain_V_per_m: 800.0   # C_y
        force_gain_V_per_N: 4.0        # C_f
      exp:                             # paper's experimental gains
        position_gain_V_per_m: 500.0
        force_gain_V_per_N: 0.5
    passivity:                         # --arch tdpa, tdpa-er: the passivity controller (pneu_sim/control/tdpa.py). The last
                                       # three values are chosen by `python -m pneu_sim.tuning` on its tuning set
                                       # (the least cost of its grid) and judged on its held-out set
                                       # (docs/reproducing-the-paper.md, "Tuning tdpa")
      min_speed_m_per_s: 1.0e-5        # the least v_min: a numerical floor where the velocity is exact (paper plant)
      velocity_noise_multiple: 10.0    # v_min = 10 x the velocity estimate's rms noise (rig.yaml sensors: 0.68 mm/s
                                       # after the 50 Hz filter, so 6.8 mm/s): there |v| is known to 10 %, and with
                                       # it the damper's force alpha v and the dissipation alpha v^2 T it books
                                       # (tuning grid 3, 10, 30)
      reflection_time_s: 0.2           # tau_r, tdpa-er only: own input energy is released to the other side with
                                       # this time constant; before, it covers output at the same port (the local
                                       # loops' ringing with the hoses: 28 Hz at 5 m, 15 Hz at 10 m); any value
                                       # keeps the network passive (sum of out <= in) (grid 0.02-0.5 s)
      damping_time_constant_s: 0.01    # tau_a: the damper follows what the observer asks with this lag; a
                                       # one-period step (0) asks for a force step the chambers cannot make
                                       # (grid 2-50 ms)
