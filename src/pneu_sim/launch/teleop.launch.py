"""Start the teleoperation graph with ``ros2 launch`` (ROS 2 Jazzy).

    ros2 launch pneu_sim teleop.launch.py environment:=stiff delay_s:=0.1 duration_s:=10.0

Starts the channel, slave and master nodes with the scenario's parameters
(the same rclpy nodes ``python -m pneu_sim.orchestrate`` starts, with the
RMW that ``RMW_IMPLEMENTATION`` selects, at ``rt_priority``, with the drivers
``master_driver`` and ``slave_driver``) and, with ``record:=true`` (default),
``ros2 bag record -s mcap`` of every topic of the contract into ``bag``
(default ``bags/launch_<env>_<delay>_<UTC time>``, a new one each launch; it
subscribes with the publishers' QoS, best effort for the 500 Hz streams).
The nodes start on their own once their peers are matched (``start:=auto``);
the channel runs two seconds longer than the sides, and when a side ends its
run the launch shuts down (the recording closes its bag).  With
``duration_s:=0.0`` everything runs until Ctrl-C.  An empty ``session`` gets a
random one (a string in ``header.frame_id``: the two sides accept only each
other's samples).  Discovery follows the
environment. To keep it on this host as the orchestrator does, on Fast DDS
give the nodes the shipped profile (UDP on 127.0.0.1, no shared memory:
a stopped reader cannot hold a writer): ``export
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
FASTRTPS_DEFAULT_PROFILES_FILE=<install>/share/pneu_sim/params/fastdds_localhost.xml``;
on another RMW, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``.  The parameter file is given first, so
the launch arguments override it.  The arguments are read into a scenario and mapped to the nodes'
parameters by :mod:`pneu_sim.control.node_params`, the map the orchestrator uses (the expected delay, the
hoses per side and the session's type cannot differ between the two; a test compares them).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

from pneu_msgs_py.topics import TOPICS
from pneu_sim.control.node_params import NODES, launch_parameters

SCENARIO_ARGS = ("environment", "delay_s", "jitter_s", "loss", "order", "seed", "gains", "arch", "plant", "hose_m",
                 "hose_master_m", "hose_slave_m", "supply_Pa", "duration_s", "outage_start_s", "outage_length_s",
                 "motion")
"""The launch arguments :func:`pneu_sim.control.node_params.launch_parameters` reads."""


def _typed(value):
    """A parameter value as launch_ros must pass it: strings kept strings (a session id of digits too)."""
    return ParameterValue(value, value_type=str) if isinstance(value, str) else value


def nodes(context, *_args, **_kwargs) -> list:
    """The channel, slave and master nodes with the parameters of the launch arguments' scenario, and the
    recording; the launch ends (every process is stopped, the bag closed) when a side has ended its run."""
    import datetime
    import secrets

    lc = LaunchConfiguration
    values = {name: lc(name).perform(context) for name in SCENARIO_ARGS}
    params_dir = lc("params_dir").perform(context)
    session = lc("session").perform(context) or secrets.token_hex(8)  # a run's own: another run's are refused
    rt = lc("rt_priority").perform(context)
    try:
        rt_priority = int(rt)
    except ValueError:
        raise ValueError(f"rt_priority: not an integer: {rt!r}") from None
    drivers = {role: lc(f"{role}_driver").perform(context) for role in ("master", "slave")}
    params = launch_parameters(values, params_dir=params_dir, session=session, rt_priority=rt_priority,
                               drivers=drivers)
    defaults = PathJoinSubstitution([params_dir, "teleop.yaml"])
    out = [Node(package=name, executable=name, name=name, output="screen",
                parameters=[defaults, {k: _typed(v) for k, v in params[name].items()}],
                on_exit=[Shutdown(reason=f"{name} ended")] if name != "pneu_channel" else None)
           for name in NODES]
    if lc("record").perform(context).lower() in ("true", "1", "yes"):
        bag = lc("bag").perform(context) or (
            f"bags/launch_{values['environment']}_{values['delay_s']}_"
            f"{datetime.datetime.now(datetime.UTC).strftime('%Y%m%dT%H%M%SZ')}")  # a new directory each launch
        out.append(ExecuteProcess(cmd=["ros2", "bag", "record", "-s", "mcap", "-o", bag, *TOPICS], output="screen"))
    return out


def generate_launch_description() -> LaunchDescription:
    def arg(name: str, default, description: str, **kw) -> DeclareLaunchArgument:
        return DeclareLaunchArgument(name, default_value=default, description=description, **kw)

    args = [
        arg("environment", "stiff", "free, soft or stiff", choices=["free", "soft", "stiff"]),
        arg("delay_s", "0.1", "one-way delay, s"),
        arg("jitter_s", "0.0", "delay jitter (standard deviation), s"),
        arg("loss", "0.0", "sample loss probability in [0, 1)"),
        arg("order", "fifo", "channel order policy", choices=["fifo", "latest"]),
        arg("seed", "0", "seed of the channel's draws"),
        arg("gains", "sim", "gain set of params/control.yaml"),
        arg("arch", "4ch", "controller architecture", choices=["4ch", "4ch-literal", "peb", "dfr", "tdpa", "tdpa-er"]),
        arg("plant", "paper", "simulated plant", choices=["paper", "rig"]),
        arg("hose_m", "-1.0", "hoses valve-chamber on both sides, m (-1: lines.yaml)"),
        arg("hose_master_m", LaunchConfiguration("hose_m"), "the master's hoses, m (default: hose_m)"),
        arg("hose_slave_m", LaunchConfiguration("hose_m"), "the slave's hoses, m (default: hose_m; beside an MRI "
            "room the slave's, with the master's valves on its cylinder: hose_master_m:=0.0)"),
        arg("supply_Pa", "-1.0", "supply pressure of the simulated plants, Pa absolute (-1: plant.yaml's; "
            "the paper's rig: 3e5)"),
        arg("duration_s", "10.0", "run length, s (0: until stopped)"),
        arg("motion", "cycle", "the operator's intended motion: cycle (hand.yaml's) or press-hold (press on the "
            "obstacle and hold)", choices=["cycle", "press-hold"]),
        arg("session", "", "the run's id in header.frame_id, a string ('' = a new random one): master and slave "
            "accept only each other's"),
        arg("rt_priority", "20", "SCHED_FIFO priority of the sides' loops (the channel two above; 0: none)"),
        arg("master_driver", "sim", "the master's driver: sim or serial:PORT"),
        arg("slave_driver", "sim", "the slave's driver: sim or serial:PORT"),
        arg("outage_start_s", "0.0", "cut link: start, s after the channel's start"),
        arg("outage_length_s", "0.0", "cut link: length, s (0: none)"),
        arg("params_dir", PathJoinSubstitution([FindPackageShare("pneu_sim"), "params"]),
            "parameter directory (model files and teleop.yaml)"),
        arg("record", "true", "record every topic with ros2 bag record -s mcap"),
        arg("bag", "", "bag directory ('' = bags/launch_<environment>_<delay_s>_<UTC time>, new each launch)"),
    ]
    return LaunchDescription([*args, OpaqueFunction(function=nodes)])
