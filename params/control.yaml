# 4-channel controller: rate and gain sets (DESIGN.md section 6).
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
    passivity:                         # --arch tdpa: the passivity controller (pneu_sim/tdpa.py)
      min_speed_m_per_s: 1.0e-5        # the least v_min: a numerical floor where the velocity is exact (paper plant)
      velocity_noise_multiple: 10.0    # v_min = 10 x the velocity estimate's rms noise (rig.yaml sensors: 0.68 mm/s
                                       # after the 50 Hz filter, so 6.8 mm/s): there |v| is known to 10 %, and with
                                       # it the damper's force alpha v and the dissipation alpha v^2 T it books
      reflection_time_s: 0.1           # tau_r: own input energy is released to the other side with this time
                                       # constant; before, it covers output at the same port. Longer than a period
                                       # of the local force loops' hose ringing (28 Hz at 5 m, 15 Hz at 10 m:
                                       # 36-65 ms, linearized model) so that their back-and-forth is not booked as
                                       # channel output; any value keeps the network passive (sum of out <= in)
      damping_time_constant_s: 0.01    # tau_a: the damper follows what the observer asks with this lag. 5 periods:
                                       # short against the delayed loop's modes (1/(4 T_d) <= 2.5 Hz from 0.1 s
                                       # on); a one-period step (0) asks for a force step the chambers cannot make
                                       # and left 13 Hz limit cycles with a loose grip; 40 ms let a delayed
                                       # instability through (rig_study, docs/reproducing-the-paper.md, "Beyond the paper")
