# Operator's hand, Eq. (17), and the intended motion y_h(t) = y0 + A (1 - cos(2 pi f t)).
# With these values the slave moves freely for about 1.5 s before reaching y_c = 0.075 m.
/**:
  ros__parameters:
    hand:
      stiffness_N_per_m: 2000.0        # K_h
      damping_Ns_per_m: 50.0           # B_h
      mass_kg: 0.7                     # M_h
      start_m: 0.04                    # y0: master and slave start here, at rest
      amplitude_m: 0.025               # A: intended peak y0 + 2A = 0.09 m, past the obstacle
      frequency_Hz: 0.2                # f
