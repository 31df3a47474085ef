# What the stability classifier (pneu_sim/analysis/oscillation.py) takes as the least floor of each signal:
# the RMS noise of the instrument that measures it on the paper's rig, so that a run without sensor
# noise (the paper plant's ideal sensors) is not judged on rings no sensor of the rig could see.
# Position and force come from rig.yaml's `sensors` (noise and ADC quantization, combined as
# sqrt(noise^2 + q^2 / 12)); these are the two channels that model has not got.
# ROS 2 parameter-file form.
/**:
  ros__parameters:
    instruments:
      pressure_noise_Pa: 25.0     # a 0-10 bar transducer onto the DS1104's +-10 V (1e6 Pa / 20 V) read at the
                                  # ADC's 83 dB SNR (0.50 mV rms, rig.yaml sensors): 25 Pa rms
      valve_dac_bits: 16          # DS1104 16-bit DAC over the valve's +-10 V input (valve.yaml rated_input_V):
      valve_full_scale_V: 10.0    #   0.305 mV per code, 88 uV rms of quantization
