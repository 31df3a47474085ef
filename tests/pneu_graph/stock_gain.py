"""A stock ROS 2 client, not project code: only rclpy and the standard message and service types.

    python stock_gain.py --node pneu_master --name position_gain_V_per_m --value 250.0 [--speed 0.02] [--timeout 60]

Waits until the master has moved faster than ``--speed`` (m/s, ``/master/state`` velocity) for 0.2 s (the
operator's push under way: the delayed slave lags it), then sets the parameter through
``rcl_interfaces/srv/SetParameters`` on ``/<node>/set_parameters``, reads it back with ``GetParameters``, and
prints one JSON line: the wall-clock time of the call (ns), the answer and the value read.
"""
import argparse
import json
import time

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--node", required=True)
    parser.add_argument("--name", required=True)
    parser.add_argument("--value", type=float, required=True)
    parser.add_argument("--speed", type=float, default=0.02)
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("stock_gain")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    end = time.monotonic() + args.timeout
    moving = {"since": None}

    def on_master(msg: JointState) -> None:
        fast = abs(msg.velocity[0]) > args.speed
        if fast and moving["since"] is None:
            moving["since"] = time.monotonic()
        elif not fast:
            moving["since"] = None

    node.create_subscription(JointState, "/master/state", on_master, qos_profile_sensor_data)
    out = {"set_ns": None, "set": None, "read": None}
    while time.monotonic() < end and not (moving["since"] and time.monotonic() - moving["since"] > 0.2):
        ex.spin_once(timeout_sec=0.01)
    cli = node.create_client(SetParameters, f"/{args.node}/set_parameters")
    get = node.create_client(GetParameters, f"/{args.node}/get_parameters")
    if moving["since"] and cli.wait_for_service(timeout_sec=10.0) and get.wait_for_service(timeout_sec=10.0):
        req = SetParameters.Request(parameters=[Parameter(name=args.name, value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=args.value))])
        out["set_ns"] = time.time_ns()
        fut = cli.call_async(req)
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        if fut.result() is not None:
            r = fut.result().results[0]
            out["set"] = {"successful": r.successful, "reason": r.reason}
        fut = get.call_async(GetParameters.Request(names=[args.name]))
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        if fut.result() is not None:
            out["read"] = fut.result().values[0].double_value
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
