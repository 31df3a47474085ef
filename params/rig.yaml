# What the real rig adds to the paper's model: friction with pre-sliding and
# stiction (pneu_sim/model/friction.py), leakage of the seal-less cylinder (pneu_sim/model/leakage.py)
# and the sensors the controller reads (pneu_sim/model/rig_sensors.py). Master and
# slave are identical (Airpel M16D100D: 16 mm bore, 5 mm rod, 100 mm stroke,
# graphite piston in a glass bore, no seals; low-friction LVDT; end-effector
# force sensor; dSPACE DS1104 at 500 Hz). None of these values was tuned to
# make anything unstable; each is the estimate stated next to it.
# ROS 2 parameter-file form.
/**:
  ros__parameters:
    friction:
      # Estimates. Airpot (Airpel's maker) brochure "We make what you make run smoother"
      # (dokumen.tips/documents/we-make-what-you-make-run-smoother-airpot.html): graphite/glass
      # units "respond to forces as low as only a few grams" and "starting and running friction
      # are almost identical". Under 2-4 bar, with the rod bushing, the LVDT core and the load's
      # guide the rig's moving assembly sees more: taken as about 1 % of the rig's full force
      # S (P_s - P_e) = 1.814e-4 m^2 x 2e5 Pa = 36 N.
      coulomb_N: 0.3                      # F_C, ~1 % of 36 N
      breakaway_N: 0.33                   # F_S = 1.1 F_C: starting ~ running friction (graphite/glass, Airpot)
      stribeck_velocity_m_per_s: 5.0e-3   # v_S: within the 1e-4..1e-2 m/s of dry/boundary contacts surveyed by
                                          # Armstrong-Helouvry, Dupont, Canudas de Wit (Automatica 30(7), 1994)
      stribeck_exponent: 2.0              # delta: Gaussian Stribeck curve (Armstrong-Helouvry 1994; LuGre paper, 1995)
      viscous_Ns_per_m: 0.0               # sigma_2: the plant's b = 50 N s/m (plant.yaml) already carries the viscous
                                          # part; wiring must not count it twice
      model: lugre                        # pre-sliding bristles (Canudas de Wit et al., IEEE TAC 40(3), 1995): a stuck
                                          # rod is a spring, a pressure change still reaches the force sensor.
                                          # karnopp: Karnopp's stick band (a stuck rod rigid, its sensed force frozen);
                                          # with the quasi-steady hose model it held the 5 m hoses' ring for that
                                          # wrong reason. With frequency-dependent hose losses both give the same runs
      bristle_stiffness_N_per_m: 3.3e+4   # sigma_0 = F_S / x_ps with a pre-sliding displacement x_ps = 10 um: dry
                                          # junctions break away after 1-50 um of micro-displacement (Armstrong-Helouvry
                                          # et al., Automatica 30(7), 1994, "presliding displacement"); the graphite
                                          # piston has no elastomer seal, whose lip would deflect far more. Estimate
                                          # within the 1e4-1e5 N/m of a cylinder's pre-sliding compliance
      bristle_damping_Ns_per_m: 128.0     # sigma_1 = sqrt(sigma_0 M) with M = 0.5 kg: bristle damping ratio 0.5 on the
                                          # piston, as the 1995 paper's example (sigma_1 = sqrt(sigma_0) on 1 kg)
      stick_velocity_m_per_s: 1.0e-3      # karnopp only: the band dv >= (F_S + F_C) h / M = 0.63 N x 0.5 ms / 0.5 kg
                                          # = 0.63 mm/s, so a sticking piston is caught within one 0.5 ms RK4
                                          # substep (M >= 0.32 kg)
    leakage:
      # Clearance seals (laminar, q = g (p_up^2 - p_down^2), g = pi D h^3 / (24 mu l r T)).
      # The radial clearances are an order-of-magnitude estimate, not a datasheet value: a lapped
      # graphite piston in a glass bore runs on a few micrometres (hydraulic gap seals use
      # 10-25 um radial, 0.02-0.05 mm diametral, zhonggaoseals.com "gap seal"; a dry air fit must
      # be tighter). Leakage grows as h^3: replace h by a measured pressure-decay time constant
      # (see tests/pneu_sim/test_sim_leakage.py for the relation). With h = 5 um:
      #   piston: g = 1.72e-17 kg/(s Pa^2), 1.4e-6 kg/s (69 sccm) from 3 to 1 bar abs;
      #           two chambers at mid-stroke (1.0e-5 m^3) equalize with tau = 7 s around 2 bar;
      #   rod:    g = 5.4e-18 kg/(s Pa^2), 0.43e-6 kg/s (21 sccm) from 3 bar abs to atmosphere;
      #           a closed mid-stroke chamber drains with tau = 93 s.
      piston_diameter_m: 0.016            # Airpel M16 bore
      piston_radial_clearance_m: 5.0e-6   # h of the graphite piston (estimate, see above)
      piston_seal_length_m: 0.010         # sealing length of the piston (estimate: ~0.6 bore)
      rod_diameter_m: 0.005               # Airpel M16 rod
      rod_radial_clearance_p_m: 5.0e-6    # symmetric cylinder (the paper uses one area S for both chambers):
      rod_radial_clearance_n_m: 5.0e-6    #   a rod bushing on each side, same fit as the piston (estimate)
      rod_seal_length_m: 0.010            # bushing length (estimate)
      dynamic_viscosity_Pa_s: 1.81e-5     # air at 293 K
    sensors:
      position_center_m: 0.05             # mid-stroke: a +-50 mm LVDT over the 100 mm stroke
      position_full_scale_m: 0.05         # +-50 mm onto the ADC's +-10 V
      position_adc_bits: 16               # DS1104 16-bit ADC: 0.1 m / 65536 = 1.53 um per code
      position_noise_m: 2.5e-6            # SNR 83 dB of a dSPACE 16-bit ADC (DS1103 manual, "Analog inputs",
                                          # >80-83 dB): 7.07 V rms full-scale sine x 10^(-83/20) = 0.50 mV rms
                                          # = 2.5 um rms at 5 mm/V (the LVDT conditioner's own noise is of this order)
      velocity_cutoff_Hz: 50.0            # first-order low-pass on the backward difference at 500 Hz: well above
                                          # the ~10 Hz the loop oscillates at (the paper); there gain 0.98 and lag
                                          # 11.7 deg against the true velocity; derivative noise
                                          # sqrt(2) x 2.5 um / 2 ms = 1.8 mm/s raw, 0.68 mm/s rms after the filter
      force_full_scale_N: 50.0            # +-50 N strain-gauge cell: contact forces of tens of N
      force_adc_bits: 16                  # DS1104 16-bit ADC: 1.5 mN per code
      force_noise_N: 0.01                 # 0.02 % of full scale rms: strain-gauge amplifier at ~1 kHz bandwidth
                                          # (the ADC alone, 83 dB, would give 2.5 mN)
      force_offset_N: 0.025               # zero drift since taring: TK0 0.05 %/10 K of the rated force (HBM,
                                          # "Temperature coefficient of the zero point", hbm.com) x 50 N, 10 K
    valve_dynamics:
      # The servovalve's spool lag (pneu_sim/model/spool.py). The paper takes its Atchley 200PN jet-pipe
      # valves as static; the paper's group report valves that open in about 1.3 ms and close in
      # about 0.2 ms (Le, Pham, Tavakoli, Moreau, IROS 2010). Those times are taken here as the
      # first-order lag's time constants (the larger reading of "opens in": a 63 % time, not a
      # 90 % one), so the lag is if anything overstated. No datasheet response of the 200PN was
      # reachable to check them against.
      model: first-order                  # static: the paper's valve (the opening is the command)
      opening_time_s: 1.3e-3              # tau_open, while the opening grows (away from null)
      closing_time_s: 0.2e-3              # tau_close, while it falls towards null
      io_delay_periods: 0                 # the board's I/O delay: 1 = the voltage computed at t_k reaches the valve
                                          # at t_k+1 (a loop that writes its output at the next period's start);
                                          # the DS1104 writes within the period (0)
