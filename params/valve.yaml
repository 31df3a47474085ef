# Physical stand-in for the measured static characteristic of the Atchley
# 200PN jet-pipe servovalve (paper Fig. 2), see pneu_sim/model/valve.py. Only used to
# generate params/valve_table.csv; the simulator uses the Eq. (4) fit in
# params/valve_fit.yaml, as the paper does.
/**:
  ros__parameters:
    valve:
      rated_input_V: 10.0                         # inputs saturate at +-10 V
      sonic_conductance_m3_per_sPa: 1.0e-9        # ISO 6358 C at full opening (0.1 dm^3/(s bar))
      critical_pressure_ratio: 0.3                # ISO 6358 b
      null_leak_fraction: 0.05                    # opening left on the closed side
      reference_density_kg_per_m3: 1.185          # ISO 8778 reference air
      reference_temperature_K: 293.15
