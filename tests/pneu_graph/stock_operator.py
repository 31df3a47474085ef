"""A stock ROS 2 operator's console, not project code: only rclpy and the standard message and service types.

    python stock_operator.py [--timeout 60]

Joins an orchestrated run that has a link cut (``--outage``) on ROS_DOMAIN_ID, and acts on what it sees, never
on a clock of its own:

1. ``lifecycle_msgs/srv/GetState`` on ``/pneu_slave/get_state`` once the slave reports on ``/diagnostics``;
2. waits for the slave's ``/diagnostics`` level to leave OK (the link is cut: safe hold);
3. calls ``/slave/enable`` (``rcl_interfaces/srv/SetParameters``, argument ``session``) with a wrong session
   (the answer and its reason are kept), then with the run's session (read from ``header.frame_id`` of
   ``/master/state``) every 0.2 s until it is accepted (the refusals while the link is still cut are kept);
4. waits for the level to come back to OK, then ``lifecycle_msgs/srv/ChangeState`` deactivate on the
   slave, ``GetState``, waits for the level the hold gives, then activate, and waits for OK again;
5. waits for the slave's last status (STALE: stopped), and prints one JSON line: every ``/diagnostics``
   status of the slave it saw (time, level, message, hardware id), the service answers, the lifecycle
   states, the ``/rosout`` lines of the graph's nodes, each node's publishers, subscriptions and
   services as the ROS graph shows them, and the slave's parameters as ``ros2 param dump`` gives them.
"""
import argparse
import json
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

NODES = ("pneu_master", "pneu_slave", "pneu_channel", "pneu_recorder")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("stock_operator")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    end = time.monotonic() + args.timeout
    seen = {"diagnostics": [], "rosout": [], "session": None, "calls": {}, "states": {}, "failed": None,
            "endpoints": {}, "dump": None}

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == "pneu_slave":
                seen["diagnostics"].append([time.monotonic(), int.from_bytes(st.level, "little")
                                            if isinstance(st.level, bytes) else int(st.level), st.message,
                                            st.hardware_id])

    def on_log(msg: Log) -> None:
        if msg.name in NODES:
            seen["rosout"].append([msg.name, int(msg.level), msg.msg])

    def on_master(msg: JointState) -> None:
        seen["session"] = msg.header.frame_id

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    node.create_subscription(Log, "/rosout", on_log, 100)
    node.create_subscription(JointState, "/master/state", on_master, qos_profile_sensor_data)
    get_state = node.create_client(GetState, "/pneu_slave/get_state")
    change = node.create_client(ChangeState, "/pneu_slave/change_state")
    enable = node.create_client(SetParameters, "/slave/enable")
    list_params = node.create_client(ListParameters, "/pneu_slave/list_parameters")
    get_params = node.create_client(GetParameters, "/pneu_slave/get_parameters")

    def spin_until(cond) -> bool:
        while time.monotonic() < end:
            if cond():
                return True
            ex.spin_once(timeout_sec=0.05)
        return False

    def call(client, request):
        if not client.wait_for_service(timeout_sec=max(0.1, end - time.monotonic())):
            return None
        fut = client.call_async(request)
        ex.spin_until_future_complete(fut, timeout_sec=max(0.1, end - time.monotonic()))
        return fut.result()

    def level() -> int | None:
        return seen["diagnostics"][-1][1] if seen["diagnostics"] else None

    def state() -> str | None:
        got = call(get_state, GetState.Request())
        return None if got is None else got.current_state.label

    def enable_with(session: str) -> dict:
        req = SetParameters.Request(parameters=[Parameter(name="session", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=session))])
        got = call(enable, req)
        return {} if got is None else {"successful": got.results[0].successful, "reason": got.results[0].reason}

    def pause(seconds: float) -> None:
        until = time.monotonic() + seconds
        spin_until(lambda: time.monotonic() > until)

    def dump() -> dict | None:
        """What ``ros2 param dump /pneu_slave`` writes: every parameter and its value."""
        names = call(list_params, ListParameters.Request())
        if names is None:
            return None
        got = call(get_params, GetParameters.Request(names=list(names.result.names)))
        if got is None:
            return None
        field = {1: "bool_value", 2: "integer_value", 3: "double_value", 4: "string_value"}
        return {"/pneu_slave": {"ros__parameters": {n: getattr(v, field[v.type]) for n, v in
                                                    zip(names.result.names, got.values) if v.type in field}}}

    def endpoints(name: str) -> dict | None:
        """The node's topics and services, once two looks 0.5 s apart agree (the graph is discovered by then)."""
        last = None
        while time.monotonic() < end:
            try:
                now = {"publish": sorted(t for t, _ in node.get_publisher_names_and_types_by_node(name, "/")),
                       "subscribe": sorted(t for t, _ in node.get_subscriber_names_and_types_by_node(name, "/")),
                       "reply": sorted(t for t, _ in node.get_service_names_and_types_by_node(name, "/"))}
            except Exception:  # noqa: BLE001 - not (fully) discovered yet
                now = None
            if now is not None and now == last:
                return now
            last = now
            pause(0.5)
        return last

    def fail(why: str) -> None:
        seen["failed"] = why

    if not spin_until(lambda: level() == 0 and seen["session"]):
        fail("the slave's OK status (or /master/state) never came")
    else:
        seen["states"]["running"] = state()
        seen["dump"] = dump()
        if not spin_until(lambda: level() not in (None, 0)):
            fail("the slave's level never left OK")
        else:
            seen["calls"]["wrong_session"] = enable_with("not-" + seen["session"])
            refused = []
            while time.monotonic() < end:
                got = enable_with(seen["session"])
                if got.get("successful"):
                    seen["calls"]["right_session"] = got
                    break
                refused.append(got)
                pause(0.2)
            seen["calls"]["refused_while_cut"] = refused
            if not spin_until(lambda: level() == 0):
                fail("the level did not come back to OK after the re-enable")
            else:
                for name in NODES:  # what each node has in the graph, as ROS 2 sees it (the SROS2 policy's check)
                    seen["endpoints"][name] = endpoints(name)
                got = call(change, ChangeState.Request(transition=Transition(id=Transition.TRANSITION_DEACTIVATE)))
                seen["calls"]["deactivate"] = None if got is None else got.success
                seen["states"]["deactivated"] = state()
                spin_until(lambda: level() not in (None, 0))
                seen["calls"]["level_deactivated"] = level()
                seen["calls"]["enable_while_deactivated"] = enable_with(seen["session"])
                got = call(change, ChangeState.Request(transition=Transition(id=Transition.TRANSITION_ACTIVATE)))
                seen["calls"]["activate"] = None if got is None else got.success
                seen["states"]["activated"] = state()
                if not spin_until(lambda: level() == 0):
                    fail("the level did not come back to OK after activate")
    spin_until(lambda: level() == 3)  # STALE: the slave's last status (stopped); its log lines are in
    pause(0.5)
    t0 = seen["diagnostics"][0][0] if seen["diagnostics"] else 0.0
    seen["diagnostics"] = [[round(t - t0, 3), lv, m, h] for t, lv, m, h in seen["diagnostics"]]
    print(json.dumps(seen), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
