# Node parameters of the teleoperation graph (ROS 2 parameter-file form).
# `python -m pneu_sim.orchestrate` passes this file to every node first and the
# scenario's values after it (-p name:=value); `ros2 launch pneu_sim teleop.launch.py`
# passes the launch arguments. Model parameters (plant, valve, hand, environments,
# gains) are in the other files of this directory, read through `params_dir`.
pneu_master:
  ros__parameters:
    params_dir: ""          # model parameter directory ("" = this one)
    gains: sim              # gain set of control.yaml
    arch: 4ch               # 4ch, 4ch-literal, peb, dfr, tdpa
    duration_s: 0.0         # 0: until stopped
    start: auto             # auto: when peers are matched; stdin: READY / START <t0_ns>; lifecycle: on activate
    start_at_ns: 0          # start:=lifecycle: the run's start, wall clock ns (0: at activation; -1: the next value set)
    rt_priority: 0          # SCHED_FIFO priority (0: normal scheduler)
    expected_delay_s: 0.0   # one-way delay of the channel: samples older than this + safety.stale_margin_s are stale
    session: ""             # the run's id (header.frame_id); samples of another session are rejected
    driver: sim             # sim (the simulated cylinder) or serial:PORT (an analog I/O board, pneu_sim.drivers.driver)
    driver_timeout_s: 0.005 # longest wait for the board's reply; beyond it: driver fault, safe hold
    plant: paper            # simulated plant: paper, or rig (friction, leakage, sensors of rig.yaml)
    hose_m: -1.0            # this side's two hoses valve-chamber, m (-1: lines.yaml)
    supply_Pa: -1.0         # supply pressure, Pa absolute, the valve refitted at it (-1: plant.yaml's)
    seed: 0                 # the scenario's seed (the rig's sensor noise)
    motion: cycle           # the hand's intended motion: cycle (hand.yaml) or press-hold (press on the obstacle, hold)
    environment: stiff      # the obstacle a press-hold motion presses on (the slave's environment)
    position_gain_V_per_m: -1.0  # C_y, V/m (-1: the gain set's); live: ros2 param set, ramped in
    force_gain_V_per_N: -1.0     # C_f, V/N (-1: the gain set's); live, ramped in
    gain_ramp_s: 0.5        # a gain change is ramped in over this time, s
pneu_slave:
  ros__parameters:
    environment: stiff      # free, soft, stiff
    params_dir: ""
    gains: sim
    arch: 4ch
    duration_s: 0.0
    start: auto
    start_at_ns: 0
    rt_priority: 0
    expected_delay_s: 0.0
    session: ""
    driver: sim
    driver_timeout_s: 0.005
    plant: paper
    hose_m: -1.0
    supply_Pa: -1.0
    seed: 0
    motion: cycle
    position_gain_V_per_m: -1.0
    force_gain_V_per_N: -1.0
    gain_ramp_s: 0.5
pneu_channel:
  ros__parameters:
    delay_s: 0.0            # one-way delay, s
    jitter_s: 0.0           # Gaussian jitter (standard deviation), s
    loss: 0.0               # loss probability in [0, 1)
    order: fifo             # fifo or latest
    seed: 0
    duration_s: 0.0
    start: auto
    start_at_ns: 0
    rt_priority: 0
    outage_start_s: 0.0     # cut link: drop everything stamped in [start, start + length) after the run's start
    outage_length_s: 0.0    # 0: no outage
pneu_recorder:
  ros__parameters:
    output: ""              # bag directory (required)
    scenario_file: ""
    start: auto
    rt_priority: 0
    flush_every_s: 0.25     # close the MCAP chunk this often: a killed recorder loses at most about this much
