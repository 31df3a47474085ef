# Eq. (4) servovalve flow polynomial, written by `python -m pneu_sim.fit_valve`.
# Fitted to valve_table.csv (1763 samples).
# q(u, P) = sum_ij c_ij (u/u_scale)^i ((P - p_center)/p_halfwidth)^j, kg/s,
# c_ij row-major, i = power of u (0..degree_u), j = power of P (0..degree_p).
# Fit error: RMS 1.117e-05 kg/s, max 9.27e-05 kg/s (max |q| in table 0.0006162 kg/s).
/**:
  ros__parameters:
    valve_fit:
      degree_u: 3
      degree_p: 3
      u_scale_V: 10.0
      p_center_Pa: 310000.0
      p_halfwidth_Pa: 210000.0
      rated_input_V: 10.0
      coefficients: [0.0001034951212466462, -0.00019663954470950593, -8.690532468052412e-05, -9.852526625868111e-05, 0.00044605026295229245, 5.093099469184386e-05, -0.00011641945488900462, -4.0097707412314923e-05, -1.964312926640079e-16, 1.5415194025355677e-15, 6.355355887722317e-17, -1.4334374125451973e-15, 5.285181427626434e-16, 2.798115682865523e-15, -9.019374164496871e-17, -4.094504099710436e-15]
