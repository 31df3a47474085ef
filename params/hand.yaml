# Operator's hand, Eq. (17), and the intended motion y_h(t) = y0 + A (1 - cos(2 pi f t))
# for `cycles` periods, then y0. With these values the slave moves freely for about
# 1.5 s, presses on the obstacle at y_c = 0.075 m until about 3.4 s, and the operator
# holds still at y0 from 5 s on.
/**:
  ros__parameters:
    hand:
      stiffness_N_per_m: 2000.0        # K_h
      damping_Ns_per_m: 50.0           # B_h
      mass_kg: 0.7                     # M_h
      start_m: 0.04                    # y0: master and slave start here, at rest
      amplitude_m: 0.025               # A: intended peak y0 + 2A = 0.09 m, past the obstacle
      frequency_Hz: 0.2                # f
      cycles: 1.0                      # one push, then hold still
