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
