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
parameters by :mod:`pneu_sim.config.node_params`, the map the orchestrator uses (the expected delay, the
hoses per side and the session's type cannot differ between the two; a test compares them).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

from pneu_msgs_py.topics import TOPICS
from pneu_sim.config.node_params import NODES, launch_arguments, launch_parameters


def _typed(value):
    """A parameter value as launch_ros must pass it: strings kept strings (a session id of digits too)."""
    return ParameterValue(value, value_type=str) if isinstance(value, str) else value


def nodes(context, *_args, **_kwargs) -> list:
    """The channel, slave and master nodes with the parameters of the launch arguments' scenario, and the
    recording; the launch ends (every process is stopped, the bag closed) when a side has ended its run."""
    import datetime
    import secrets

    lc = LaunchConfiguration
    values = {a.name: lc(a.name).perform(context) for a in launch_arguments()}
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
        *(arg(a.name, a.default, a.description, **({"choices": list(a.choices)} if a.choices else {}))
          for a in launch_arguments()),
        arg("session", "", "the run's id in header.frame_id, a string ('' = a new random one): master and slave "
            "accept only each other's"),
        arg("rt_priority", "20", "SCHED_FIFO priority of the sides' loops (the channel two above; 0: none)"),
        arg("master_driver", "sim", "the master's driver: sim or serial:PORT"),
        arg("slave_driver", "sim", "the slave's driver: sim or serial:PORT"),
        arg("params_dir", PathJoinSubstitution([FindPackageShare("pneu_sim"), "params"]),
            "parameter directory (model files and teleop.yaml)"),
        arg("record", "true", "record every topic with ros2 bag record -s mcap"),
        arg("bag", "", "bag directory ('' = bags/launch_<environment>_<delay_s>_<UTC time>, new each launch)"),
    ]
    return LaunchDescription([*args, OpaqueFunction(function=nodes)])
