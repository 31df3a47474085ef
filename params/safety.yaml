# Fault behaviour of the master and slave nodes (pneu_sim.control.safety): sample checks,
# watchdog, safe hold of the slave and its re-enable, the master's force-feedback fade.
/**:
  ros__parameters:
    safety:
      timeout_s: 0.1               # no accepted sample for this long: slave safe hold, master fade-out
      stale_margin_s: 0.05         # sample older than the expected delay + this: rejected (stale)
      future_tolerance_s: 0.005    # sample stamped more than this ahead of the local clock: rejected
      hold_force_limit_N: 20.0     # safe hold: the actuator's static force is capped at this (|u| <= F / K_F)
      resume_s: 1.0                # after /slave/enable: ramp from the hold back to teleoperation
      fade_s: 0.5                  # master: force feedback fades out (and back in) over this
      position_margin_m: 0.005     # accepted positions: [-margin, stroke + margin]
      max_speed_m_per_s: 2.0       # accepted |velocity|
      max_force_N: 500.0           # accepted |force|
