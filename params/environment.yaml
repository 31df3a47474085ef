# Environments of the slave, Eq. (18): Z_e = M_e s^2 + B_e s + K_e beyond y_c.
/**:
  ros__parameters:
    environment:
      free:
        contact_position_m: 0.075
        mass_kg: 0.0
        damping_Ns_per_m: 0.0
        stiffness_N_per_m: 0.0
      soft:
        contact_position_m: 0.075
        mass_kg: 10.0
        damping_Ns_per_m: 100.0
        stiffness_N_per_m: 200.0
      stiff:
        contact_position_m: 0.075
        mass_kg: 1000.0
        damping_Ns_per_m: 1.0e+4
        stiffness_N_per_m: 2.0e+5
