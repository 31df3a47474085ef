# Pneumatic transmission lines (hoses) between each servovalve port and its
# cylinder chamber, see pneu_sim/model/lines.py (segmented lumped acoustic line with
# frequency-dependent wall friction and heat exchange). ROS 2 parameter-file form.
#
# Default: length 0.0 m on both chambers, i.e. no hose: the valve sits on the
# chamber and the model is exactly today's Eq. (1)-(2).
#
# Typical MRI installation (valves outside the shielded room, hoses through the
# waveguide into the bore): 5 m of 6 x 4 mm polyurethane tube per chamber, i.e.
#   length_m: 5.0
#   inner_diameter_m: 4.0e-3
# (Yang, Tan, McMillan, Gullapalli, Desai, IEEE/ASME Trans. Mechatronics 16(6),
# 2011, PMC3205926, drive their MRI robot from outside the room through long
# lines; 6 mm OD / 4 mm ID is a standard metric polyurethane push-in tube size).
# A 5 m, 4 mm line: L/c = 14.6 ms, quarter-wave (blocked) 17.2 Hz, volume
# 62.8 cm^3 (six times the chamber at mid-stroke), 25 segments at the kernel's
# 0.5 ms RK4 substep.
/**:
  ros__parameters:
    lines:
      gas:
        dynamic_viscosity_Pa_s: 1.81e-5   # air at 293 K (standard tables: 1.81e-5 Pa s at 20 degC); nearly independent of pressure
        polytropic_index: 1.4             # gamma of air: the waves' high-frequency (adiabatic) limit, c = 343 m/s
        losses: frequency-dependent       # the exact laminar line's unsteady wall friction and heat exchange with the
                                          # wall (pneu_sim/model/lines.py: two friction states per link, one heat state per
                                          # node, fitted to the Bessel-function solution of pneu_sim/model/line_exact.py by
                                          # scripts/fit_line_losses.py; 2-10 m x 4 mm at 1-5 bar: response within 3.9 % to
                                          # 200 Hz, first three modes within 1.4 % in frequency, 5.2 % in decay rate). The
                                          # heat exchange takes the compliance to isothermal in slow filling.
                                          # quasi-steady: Poiseuille + Blasius friction, k_L fixed (damping 1.8-3.4x
                                          # too low at the first resonance of a 5 m hose, frequency 9-18 % too high)
        prandtl_number: 0.71              # air at 20 degC (0.716 from the Poling-Prausnitz-O'Connell correlations)
      p:                                  # hose of chamber P
        length_m: 0.0                     # no hose (MRI: 5.0)
        inner_diameter_m: 4.0e-3          # 6 x 4 mm polyurethane tube
        segments: 0                       # 0: automatic (largest N stable with RK4 at the substep, 5 per metre)
      n:                                  # hose of chamber N
        length_m: 0.0                     # no hose (MRI: 5.0)
        inner_diameter_m: 4.0e-3
        segments: 0
