# Cylinder, gas and load parameters of the paper's table (Airpel M16D100D:
# 16 mm bore, 5 mm rod, 100 mm stroke). Master and slave are identical.
# ROS 2 parameter-file form; read by pneu_sim.model.params and by ros2 --params-file.
/**:
  ros__parameters:
    plant:
      gas_constant_J_per_kgK: 286.6896551724138   # r = 8.314 / 0.029
      polytropic_index: 1.2                       # k
      temperature_K: 293.15                       # T
      mass_kg: 0.5                                # M
      piston_area_m2: 1.814e-4                    # S = pi/4 (16^2 - 5^2) mm^2
      dead_volume_m3: 1.0e-6                      # V_0
      stroke_m: 0.1                               # l
      viscous_friction_Ns_per_m: 50.0             # b
      supply_pressure_Pa: 5.2e+5                  # P_s (simulation; 3.0e5 on the rig)
      exhaust_pressure_Pa: 1.0e+5                 # P_e
