"""A stock ROS 2 node, not project code: only rclpy and the standard message and service types.

    python stock_node.py [--set-delay 0.05] [--timeout 40]

Joins the ROS graph on ROS_DOMAIN_ID (the caller sets ROS_AUTOMATIC_DISCOVERY_RANGE), and reports as one
JSON line: the node names it saw, the /master/state messages it received as sensor_msgs/msg/JointState,
the result of a SetParameters call on /pneu_channel/set_parameters, and the delay experienced on
/slave/master_state (receive time - header.stamp) before and after that call, beside the same
latency on /master/state, which no channel delays: the transport's floor in the same run.
"""
import argparse
import json
import statistics
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--set-delay", type=float, default=0.05)
    parser.add_argument("--timeout", type=float, default=40.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("stock_watcher")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    out = {"nodes": [], "master_state": 0, "master_names": [], "set": None, "delay_before_ms": None,
           "delay_after_ms": None, "floor_before_ms": None, "floor_after_ms": None}
    state = {"n": 0, "names": set()}
    delays = []  # (receive wall time, delay ms) on /slave/master_state
    direct = []  # the same on /master/state

    def latency(msg: JointState) -> tuple:
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        return now, (now - stamp) / 1e6

    def on_master(msg: JointState) -> None:
        state["n"] += 1
        state["names"].update(msg.name)
        direct.append(latency(msg))

    def on_relayed(msg: JointState) -> None:
        delays.append(latency(msg))

    node.create_subscription(JointState, "/master/state", on_master, qos_profile_sensor_data)
    node.create_subscription(JointState, "/slave/master_state", on_relayed, qos_profile_sensor_data)
    end = time.monotonic() + args.timeout
    want = {"pneu_master", "pneu_slave", "pneu_channel"}
    while time.monotonic() < end and not want <= set(node.get_node_names()):
        ex.spin_once(timeout_sec=0.1)
    out["nodes"] = sorted(node.get_node_names())
    while time.monotonic() < end and len(delays) < 1000:  # about 2 s of the run
        ex.spin_once(timeout_sec=0.1)
    cli = node.create_client(SetParameters, "/pneu_channel/set_parameters")
    if cli.wait_for_service(timeout_sec=10.0):
        before = [d for _, d in delays[-500:]]
        out["delay_before_ms"] = statistics.median(before) if before else None
        floor = [d for _, d in direct[-500:]]
        out["floor_before_ms"] = statistics.median(floor) if floor else None
        req = SetParameters.Request(parameters=[Parameter(name="delay_s", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=args.set_delay))])
        fut = cli.call_async(req)
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        res = fut.result()
        if res is not None:
            out["set"] = {"successful": res.results[0].successful, "reason": res.results[0].reason}
        t_set = time.time_ns()
        while time.monotonic() < end and time.time_ns() < t_set + 1_500_000_000:
            ex.spin_once(timeout_sec=0.1)
        after = [d for t, d in delays if t > t_set + 500_000_000]
        out["delay_after_ms"] = statistics.median(after) if after else None
        floor = [d for t, d in direct if t > t_set + 500_000_000]
        out["floor_after_ms"] = statistics.median(floor) if floor else None
    out["master_state"] = state["n"]
    out["master_names"] = sorted(state["names"])
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
