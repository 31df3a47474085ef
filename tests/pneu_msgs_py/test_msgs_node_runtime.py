"""Node plumbing: typed parameters, loop timing, distributions, the stdin protocol, priorities."""
from __future__ import annotations

import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from pneu_msgs_py.node_runtime import DelayStats, LoopClock, NodeArgumentError, Parameters, Samples


def test_parameters_typed_with_named_errors() -> None:
    p = Parameters("n", {"delay_s": "slow", "seed": 4, "order": "lifo", "x": float("nan")})
    assert p.int("seed", 0) == 4
    with pytest.raises(NodeArgumentError, match="n: parameter delay_s: expected a number"):
        p.float("delay_s")
    with pytest.raises(NodeArgumentError, match="parameter x: expected a number"):
        p.float("x")
    with pytest.raises(NodeArgumentError, match="parameter order: 'lifo' not one of fifo, latest"):
        p.str("order", ("fifo", "latest"))
    with pytest.raises(NodeArgumentError, match=r"parameter seed: expected an integer in \[5,"):
        p.int("seed", 5)


def test_parameters_take_ranges_and_choices_from_their_specs() -> None:
    from pneu_msgs_py.parameters import ParamSpec

    specs = {s.name: s for s in (ParamSpec("delay_s", 0.0, "d", low=0.0, high=60.0),
                                 ParamSpec("seed", 0, "s", low=0),
                                 ParamSpec("order", "fifo", "o", choices=("fifo", "latest")))}
    p = Parameters("n", {"delay_s": 61.0, "seed": -1, "order": "lifo"}, specs)
    with pytest.raises(NodeArgumentError, match=r"parameter delay_s: expected a number in \[0.0, 60.0\]"):
        p.float("delay_s")
    with pytest.raises(NodeArgumentError, match=r"parameter seed: expected an integer in \[0,"):
        p.int("seed")
    with pytest.raises(NodeArgumentError, match="'lifo' not one of fifo, latest"):
        p.str("order")
    assert Parameters("n", {"delay_s": 60.0}, specs).float("delay_s") == 60.0


def test_node_reads_give_no_range_of_their_own() -> None:
    """A range lives only in the parameter's spec: no read in the nodes passes literal bounds or choices
    (the gain sets, the loaded model's, are the one read with choices of its own)."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "src"
    files = [root / "pneu_sim/pneu_sim/nodes/side_node.py", root / "pneu_channel/pneu_channel/node.py",
             root / "pneu_slave/pneu_slave/node.py", root / "pneu_msgs_py/pneu_msgs_py/recorder.py"]
    reads = [m.group(0) for f in files for m in re.finditer(r'\bp\.(?:float|int|str)\("[a-z_]+",[^)]*\)', f.read_text())]
    assert reads == ['p.str("gains", sorted(model.gain_sets)'], reads  # the regex stops at the first ')'


def test_loop_clock_deadlines() -> None:
    period = 2_000_000
    clock = LoopClock(time.time_ns() + 1_000_000, period)
    stop = threading.Event()
    wakes = [clock.wait_next(stop) for _ in range(20)]
    assert all(w >= clock.t0_ns + i * period for i, w in enumerate(wakes))
    assert len(clock.late) == 20 and clock.late.summary_ms()[0] >= 0
    assert set(clock.stats_ms()) == set(clock.stats_ms(recent=True)) == {"late_p50_ms", "late_p99_ms", "late_max_ms"}


@pytest.mark.parametrize("n", [1, 2, 99, 100, 1000, 12345])
def test_samples_percentiles_match_a_sort(n: int) -> None:
    rng = np.random.default_rng(n)
    v = [int(x) for x in rng.integers(0, 5_000_000, n)]
    s = Samples(window=500)
    for x in v:
        s.add(x)
    srt = sorted(v)
    p50, p99, mx = s.summary_ms()
    # whole run: the sorted values' p50/p99 elements, to the microsecond
    assert p50 == pytest.approx(srt[n // 2] // 1000 / 1e3, abs=1e-12)
    assert p99 == pytest.approx(srt[min(n - 1, int(0.99 * n))] // 1000 / 1e3, abs=1e-12)
    assert mx == srt[-1] / 1e6
    recent = sorted(v[-500:])
    r50, r99, rmx = s.recent_ms()
    assert (r50, r99, rmx) == (recent[len(recent) // 2] / 1e6, recent[min(len(recent) - 1, int(0.99 * len(recent)))] / 1e6,
                               recent[-1] / 1e6)


def test_delay_stats_empty_and_filled() -> None:
    d = DelayStats()
    assert d.summary_ms() == {}
    for x in (1_000_000, 2_000_000, 3_000_000, 4_000_000):
        d.add(x)
    s = d.summary_ms()
    assert s["delay_samples"] == 4 and s["delay_max_ms"] == 4.0 and s["delay_p50_ms"] == 3.0


STDIN_SCRIPT = """
import threading, time
from pneu_msgs_py.node_runtime import StartGate
gate = StartGate("stdin", lambda: True)
got = []
gate.commands.on("ENABLE", lambda args: got.append(("ENABLE", args)))
t0 = gate.wait(threading.Event())
print("t0", t0, flush=True)
gate.commands.stopped.wait(5)
print("got", got, gate.commands.stopped.is_set(), flush=True)
"""


def test_stdin_protocol_start_commands_stop() -> None:
    res = subprocess.run([sys.executable, "-c", STDIN_SCRIPT], input="garbage\nSTART 123\nENABLE x\nSTOP\nENABLE y\n",
                         capture_output=True, text=True, timeout=30)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines() == ["READY", "t0 123", "got [('ENABLE', ['x'])] True"]


def test_end_of_input_before_start_stops() -> None:
    res = subprocess.run([sys.executable, "-c", STDIN_SCRIPT], input="", capture_output=True, text=True, timeout=30)
    assert res.stdout.splitlines()[:2] == ["READY", "t0 None"]


def test_priorities_without_privilege_fall_back(monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    import os

    from pneu_msgs_py import node_runtime

    def refuse(*_a):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(os, "sched_getscheduler", lambda _tid: os.SCHED_OTHER)
    assert node_runtime.set_priorities(20, "n") is False
    assert "real-time priority 20 refused" in capsys.readouterr().err


def test_a_teardown_that_hangs_ends_the_node_with_its_stacks(tmp_path) -> None:
    """After its run, a node whose middleware teardown does not return prints every thread's stack (after
    TEARDOWN_TIMEOUT_MARK) and exits with code 1 instead of hanging (here with a 0.5 s limit)."""
    import subprocess
    import sys

    code = ("import threading, time\n"
            "import pneu_msgs_py.node_runtime as R\n"
            "R.TEARDOWN_TIMEOUT_S = 0.5\n"
            "class Middleware:\n"
            "    def close(self): time.sleep(120)  # a teardown that never returns\n"
            "    def wake(self): pass\n"
            "class Node:\n"
            "    stop = threading.Event(); node = Middleware()\n"
            "    def run(self): print('DONE {}', flush=True); return 0\n"
            "R.node_main(lambda argv: Node(), 'fake', [])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    from pneu_msgs_py.node_runtime import TEARDOWN_TIMEOUT_MARK

    assert res.returncode == 1, (res.returncode, res.stderr[-1000:])
    assert res.stdout.startswith("DONE")
    dump = res.stderr[res.stderr.index(TEARDOWN_TIMEOUT_MARK):]
    assert "in close" in dump, dump


@pytest.mark.parametrize("value", ["8876331821041531", "true", "1e3", "it's", "/tmp/a b", "", "sim"])
def test_param_arg_keeps_a_string_a_string(value: str) -> None:
    """A random session id of digits only once made the master refuse its session (rcl read an integer)."""
    from pneu_msgs_py.middleware import create_node
    from pneu_msgs_py.node_runtime import param_arg
    from pneu_msgs_py.parameters import ParamSpec

    node = create_node("param_arg", ["--ros-args", *param_arg("session", value)], [ParamSpec("session", "", "id")])
    try:
        assert node.parameters["session"] == value
    finally:
        node.close()


@pytest.mark.parametrize("value, text", [(True, "true"), (3, "3"), (0.1, "0.1"), (-1.0, "-1.0")])
def test_param_arg_writes_numbers_and_bools_as_literals(value, text: str) -> None:
    from pneu_msgs_py.node_runtime import param_arg

    assert param_arg("x", value) == ["-p", f"x:={text}"]


def test_diagnostic_levels_by_mode() -> None:
    from pneu_msgs_py.node_runtime import ERROR, OK, STALE, WARN, diagnostic_level

    assert [diagnostic_level(m) for m in ("running", "recording", "remote_lost", "resuming", "safe_hold",
                                          "waiting", "stopped")] == [OK, OK, WARN, WARN, ERROR, STALE, STALE]
    assert diagnostic_level("safe_hold", held_by_operator=True) == WARN


def test_status_message_carries_level_hardware_id_and_message() -> None:
    from pneu_msgs_py import cdr
    from pneu_msgs_py.node_runtime import status_message

    data = status_message(5, "pneu_slave", "safe_hold", {"cycles": "7"}, level=2, hardware_id="serial:/dev/ttyUSB0",
                          message="safe_hold (timeout)")
    st = cdr.deserialize(data, "diagnostic_msgs/msg/DiagnosticArray").status[0]
    assert (st.level, st.name, st.message, st.hardware_id) == (2, "pneu_slave", "safe_hold (timeout)",
                                                                "serial:/dev/ttyUSB0")
    assert [(kv.key, kv.value) for kv in st.values] == [("mode", "safe_hold"), ("cycles", "7")]


def test_help_text_lists_every_parameter_from_its_descriptor() -> None:
    from pneu_msgs_py.node_runtime import help_text
    from pneu_msgs_py.parameters import ParamSpec

    text = help_text("pneu_x", "The x node.\n\nMore.", (
        ParamSpec("delay_s", 0.0, "one-way delay, s", read_only=False, low=0.0, high=60.0),
        ParamSpec("order", "fifo", "release order", choices=("fifo", "latest"))))
    assert text.splitlines()[2] == "The x node."
    assert "  delay_s (double, default 0.0; in [0, 60]; live)\n      one-way delay, s" in text
    assert "  order (string, default 'fifo'; one of fifo, latest)" in text


def test_a_lifecycle_start_waits_for_its_time_answering_services_and_refuses_the_past() -> None:
    """start:=lifecycle: the run starts at start_at_ns, the node answering services until then; a start_at_ns
    from the past (an old parameter file's) starts it at once instead of running the missed periods."""
    import threading
    import time

    from pneu_msgs_py.node_runtime import START_PREPARE_NS, StartGate

    served = []
    ahead = time.time_ns() + START_PREPARE_NS + 200_000_000
    gate = StartGate("lifecycle", lambda: True, serve=lambda: served.append(1), lifecycle=lambda: ("active", ahead))
    # answering services until the start is START_PREPARE_NS away, then back to the loop (which waits the rest)
    assert gate.wait(threading.Event()) == ahead and len(served) > 5
    assert ahead - START_PREPARE_NS - 50_000_000 <= time.time_ns() <= ahead
    past = time.time_ns() - 10_000_000_000
    gate = StartGate("lifecycle", lambda: True, lifecycle=lambda: ("active", past))
    t0 = gate.wait(threading.Event())
    assert abs(t0 - time.time_ns()) < 100_000_000  # now, not 10 s ago
    armed = iter([("inactive", 0), ("active", -1), ("active", -1), ("active", 0)])
    gate = StartGate("lifecycle", lambda: True, lifecycle=lambda: next(armed))
    assert abs(gate.wait(threading.Event()) - time.time_ns()) < 100_000_000  # armed (-1) until a time is given
