"""A watcher of a run, as users have them: a plain rclpy node (not project code) on the contract's topics.

    python watcher.py [--reliability reliable|best_effort] [--sleep-ms N] [--topics states|all] [--timeout S]

Subscribes with the given reliability (depth 10, volatile) to the four state topics or to every topic of
the contract; each callback sleeps ``--sleep-ms`` (a slow reader). Prints ``MATCHED`` once its subscriptions
see their publishers (a test may then SIGSTOP it), and on SIGINT/SIGTERM or after ``--timeout`` one JSON
line: messages received per topic.
"""
import argparse
import json
import signal
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, Float64, String

STATES = {"/master/state": JointState, "/slave/state": JointState, "/slave/master_state": JointState,
          "/master/slave_state": JointState}
OTHERS = {"/master/pressure_p": FluidPressure, "/master/pressure_n": FluidPressure,
          "/slave/pressure_p": FluidPressure, "/slave/pressure_n": FluidPressure, "/master/valve_cmd": Float64,
          "/slave/valve_cmd": Float64, "/slave/contact": Bool, "/master/status": DiagnosticArray,
          "/slave/status": DiagnosticArray, "/channel/status": DiagnosticArray, "/recorder/status": DiagnosticArray,
          "/slave/enable": String}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--reliability", choices=("reliable", "best_effort"), default="reliable")
    parser.add_argument("--sleep-ms", type=float, default=0.0)
    parser.add_argument("--topics", choices=("states", "all"), default="states")
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("watcher")
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, durability=DurabilityPolicy.VOLATILE,
                     reliability=(ReliabilityPolicy.RELIABLE if args.reliability == "reliable"
                                  else ReliabilityPolicy.BEST_EFFORT))
    topics = dict(STATES, **(OTHERS if args.topics == "all" else {}))
    counts = {t: 0 for t in topics}

    def make(topic):
        def cb(_msg):
            counts[topic] += 1
            if args.sleep_ms:
                time.sleep(args.sleep_ms / 1e3)
        return cb

    for topic, cls in topics.items():
        node.create_subscription(cls, topic, make(topic), qos)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    end = time.monotonic() + args.timeout
    said = False
    while not stop.is_set() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
        if not said and all(node.count_publishers(t) > 0 for t in STATES):
            print("MATCHED", flush=True)
            said = True
    print(json.dumps({"received": counts}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
