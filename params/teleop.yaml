# Node parameters of the teleoperation graph (ROS 2 parameter-file form): every parameter each node declares,
# with its default and what it is. Generated from the scenario table (pneu_sim/config/scenario.py) and the
# nodes' own parameters (pneu_sim/config/node_params.py) by `python -m pneu_sim.generate`; a test checks it.
# `python -m pneu_sim.orchestrate` passes this file to every node first and the scenario's values after it
# (-p name:=value); `ros2 launch pneu_sim teleop.launch.py` passes the launch arguments. Model parameters
# (plant, valve, hand, environments, gains) are in the other files of this directory, read through `params_dir`.
pneu_master:
  ros__parameters:
    # model parameter directory ('' = the project's params/)
    params_dir: ""
    # environment (environment.yaml): the slave's, and the obstacle a press-hold motion presses on
    environment: stiff
    # one-way delay of the channel, s: samples older than this + safety.stale_margin_s are stale
    expected_delay_s: 0.0
    # gain set of control.yaml (sim: C_y = 800 V/m, C_f = 4 V/N; exp: 500 V/m, 0.5 V/N)
    gains: sim
    # control law: 4ch, 4ch-literal, peb, dfr, tdpa, tdpa-er
    arch: 4ch
    # run length, s (0: until stopped)
    duration_s: 0.0
    # the scenario's seed (the rig's sensor noise of this side is drawn from it)
    seed: 0
    # simulated plant: paper, rig
    plant: paper
    # length of this side's two hoses valve-chamber (simulated plant), m, in [0, 50] (-1: the lengths of lines.yaml)
    hose_m: -1.0
    # supply pressure of the simulated plant, Pa absolute, in [1.5e5, 1e6], the valve refitted at it (-1: plant.yaml's)
    supply_Pa: -1.0
    # the operator's intended motion (simulated plant): cycle (hand.yaml's push to the obstacle and back) or press-hold (both sides start at rest 5 mm before the environment's obstacle, the hand presses with 3 N and holds)
    motion: cycle
    # the rig sensors' noise (position, force) times this, in [0, 100] (simulated rig plant; 1: rig.yaml's)
    sensor_noise: 1.0
    # auto: when the peers are matched (after 30 s anyway); stdin: READY / START <t0_ns> (the orchestrator); lifecycle: when a lifecycle client activates it, at start_at_ns
    start: auto
    # start:=lifecycle: the run starts at this wall-clock time, ns (0: at activation; -1: at the time set next: a coordinator arms every node, then gives them one start)
    start_at_ns: 0
    # SCHED_FIFO priority of the loop (middleware threads one above; 0: normal scheduler)
    rt_priority: 0
    # the run's id (header.frame_id); samples of another session are rejected
    session: ""
    # sim (the simulated cylinder) or serial:PORT (an analog I/O board)
    driver: sim
    # longest wait for the board's reply, s; beyond it: driver fault, safe hold
    driver_timeout_s: 0.005
    # C_y, V/m, > 0 and at most 10000 (-1: the gain set's); changes while running, ramped in over gain_ramp_s; set it on both sides
    position_gain_V_per_m: -1.0
    # C_f, V/N, > 0 and at most 100 (-1: the gain set's); changes while running, ramped in over gain_ramp_s; set it on both sides
    force_gain_V_per_N: -1.0
    # a gain change moves linearly from the old value to the new over this time, s (bumpless: the command moves by dC * error spread over it)
    gain_ramp_s: 0.5
pneu_slave:
  ros__parameters:
    # model parameter directory ('' = the project's params/)
    params_dir: ""
    # environment (environment.yaml): the slave's, and the obstacle a press-hold motion presses on
    environment: stiff
    # one-way delay of the channel, s: samples older than this + safety.stale_margin_s are stale
    expected_delay_s: 0.0
    # gain set of control.yaml (sim: C_y = 800 V/m, C_f = 4 V/N; exp: 500 V/m, 0.5 V/N)
    gains: sim
    # control law: 4ch, 4ch-literal, peb, dfr, tdpa, tdpa-er
    arch: 4ch
    # run length, s (0: until stopped)
    duration_s: 0.0
    # the scenario's seed (the rig's sensor noise of this side is drawn from it)
    seed: 0
    # simulated plant: paper, rig
    plant: paper
    # length of this side's two hoses valve-chamber (simulated plant), m, in [0, 50] (-1: the lengths of lines.yaml)
    hose_m: -1.0
    # supply pressure of the simulated plant, Pa absolute, in [1.5e5, 1e6], the valve refitted at it (-1: plant.yaml's)
    supply_Pa: -1.0
    # the operator's intended motion (simulated plant): cycle (hand.yaml's push to the obstacle and back) or press-hold (both sides start at rest 5 mm before the environment's obstacle, the hand presses with 3 N and holds)
    motion: cycle
    # the rig sensors' noise (position, force) times this, in [0, 100] (simulated rig plant; 1: rig.yaml's)
    sensor_noise: 1.0
    # auto: when the peers are matched (after 30 s anyway); stdin: READY / START <t0_ns> (the orchestrator); lifecycle: when a lifecycle client activates it, at start_at_ns
    start: auto
    # start:=lifecycle: the run starts at this wall-clock time, ns (0: at activation; -1: at the time set next: a coordinator arms every node, then gives them one start)
    start_at_ns: 0
    # SCHED_FIFO priority of the loop (middleware threads one above; 0: normal scheduler)
    rt_priority: 0
    # the run's id (header.frame_id); samples of another session are rejected
    session: ""
    # sim (the simulated cylinder) or serial:PORT (an analog I/O board)
    driver: sim
    # longest wait for the board's reply, s; beyond it: driver fault, safe hold
    driver_timeout_s: 0.005
    # C_y, V/m, > 0 and at most 10000 (-1: the gain set's); changes while running, ramped in over gain_ramp_s; set it on both sides
    position_gain_V_per_m: -1.0
    # C_f, V/N, > 0 and at most 100 (-1: the gain set's); changes while running, ramped in over gain_ramp_s; set it on both sides
    force_gain_V_per_N: -1.0
    # a gain change moves linearly from the old value to the new over this time, s (bumpless: the command moves by dC * error spread over it)
    gain_ramp_s: 0.5
pneu_channel:
  ros__parameters:
    # one-way delay, s (changeable while running)
    delay_s: 0.0
    # standard deviation of a Gaussian jitter on each sample's delay, s (changeable)
    jitter_s: 0.0
    # probability in [0, 1) that a sample is lost (changeable)
    loss: 0.0
    # run length, s (0: until stopped)
    duration_s: 0.0
    # seed of the channel's random draws
    seed: 0
    # fifo: never reorder; latest: drop a sample overtaken by a newer one
    order: fifo
    # cut link: start, s after the run's start
    outage_start_s: 0.0
    # cut link: length, s (0: no outage)
    outage_length_s: 0.0
    # auto: when the peers are matched (after 30 s anyway); stdin: READY / START <t0_ns> (the orchestrator); lifecycle: when a lifecycle client activates it, at start_at_ns
    start: auto
    # start:=lifecycle: the run starts at this wall-clock time, ns (0: at activation; -1: at the time set next: a coordinator arms every node, then gives them one start)
    start_at_ns: 0
    # SCHED_FIFO priority of the relay thread (middleware threads one above; 0: normal scheduler)
    rt_priority: 0
pneu_recorder:
  ros__parameters:
    # bag directory to create (required)
    output: ""
    # YAML file published once on /scenario (transient local)
    scenario_file: ""
    # auto: record at once; stdin: READY when every stream is matched, STOP to end; lifecycle: record at once, activate is refused until every stream is matched, shutdown ends it
    start: auto
    # SCHED_FIFO priority of the middleware threads, which stamp arrivals (the loop that writes the bag stays on the normal scheduler; 0: normal scheduler)
    rt_priority: 0
    # close the MCAP chunk and hand the bytes to the OS this often, s: a recorder killed at any moment loses at most about this much (0: only when a chunk reaches 1 MiB, about 2 s of a run)
    flush_every_s: 0.25
