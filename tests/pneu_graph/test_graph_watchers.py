"""Watchers cannot disturb the loops: runs watched in every way a user watches, against an unobserved run.

Each watcher is a plain rclpy program (``watcher.py``, not project code) with ROS 2's usual LOCALHOST
range, so it offers shared memory as well as UDP; the graph's nodes use the project's Fast DDS profile (UDP
only). Cases: (a) stopped with SIGSTOP once matched, reliable and best effort, on every topic;
(b) taking 50 ms per message, reliable and best effort, on every topic; (c) best effort at full rate on
every topic; (d) ``orchestrate --live`` with a Foxglove WebSocket client connected; a watcher killed
(SIGKILL) mid-run; and one on another "host" (a network namespace across a veth), stopped with SIGSTOP.

Tolerances, against the unobserved run of the same scenario on the same machine (a watcher costs CPU, and
on two cores that shows in the tails, not in the figures the controller produces):

* the longest publish call of every node stays under ``PUBLISH_MAX_MS``: far above this machine's noise
  (5 ms seen unobserved) and far below what a writer held by a reader shows (2000 ms with shared memory,
  ``max_blocking_time`` 100 ms with reliable history);
* the period's jitter (p99 less the 2 ms period) and the delay error p99 within ``TAIL_RATIO`` times the
  unobserved run's plus ``PERIOD_P99_MS`` / ``DELAY_P99_MS``: a tail's p99 scatters from run to run in
  proportion to the host's noise (a noisy CI host: unobserved jitter 3.06 ms and delay error 8.51 ms, a run
  watched from another host 5.08 and 12.04 ms, 1.66x and 1.41x, while its longest publish call stayed at
  21 ms); on a quiet host (jitter about 0.3 ms) the absolute terms dominate;
* first contact within 30 ms, free-motion tracking within 0.05 mm + 25 %, mean contact force within
  1 N + 25 % (the graph-vs-simulator tolerances of test_graph_runs);
* nothing lost: every published message in the bag, no sequence gap at the recorder.

The unobserved run is taken once per module, and the suite's other worker loads the host differently
from one run to the next (a watched run at 0.39 ms of unobserved delay error measured 4.8 ms with the
live view while the other worker ran the report, and passed alone twice): a comparison that fails is
made once more against an unobserved run taken right after the watched one.  A watcher that disturbs
the loops fails against both.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graph_procs import wait_progress

WATCHER = Path(__file__).with_name("watcher.py")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

PUBLISH_MAX_MS = 50.0
PERIOD_P99_MS = 2.0
DELAY_P99_MS = 3.0
TAIL_RATIO = 2.0
PERIOD_MS = 2.0
ARGS = ("stiff", "0.1", "--duration", "8")


def _orchestrate(tmp: Path, name: str, domain: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pneu_sim.orchestrate", *ARGS, "--domain-id", str(domain),
                             "--out", str(tmp / name), "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _watcher(domain: int, *args: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen([sys.executable, str(WATCHER), *args], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            text=True, env=env, start_new_session=True)


def _wait_matched(w: subprocess.Popen, timeout_s: float = 90.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        line = w.stdout.readline()
        if not line:
            raise AssertionError("watcher ended before it matched")
        if line.strip() == "MATCHED":
            return
    raise AssertionError("watcher never matched")


def _end(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGCONT)
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(10)


def _result(run: subprocess.Popen) -> dict:
    out, err = run.communicate(timeout=240)
    assert run.returncode == 0, err[-2000:]
    return json.loads(out)


def _figures(r: dict) -> dict:
    nodes = r["nodes"]
    return {"period_p99_ms": max(r["period_ms"][s]["p99"] for s in ("master", "slave")),
            "delay_error_p99_ms": nodes["pneu_slave"]["delay_p99_ms"] - float(ARGS[1]) * 1e3,
            "publish_max_ms": max(n.get("publish_max_ms", 0.0) for k, n in nodes.items() if k != "pneu_live"),
            "lost": sum(c["published"] - c["recorded"] for c in r["counts"].values())
            + nodes["pneu_recorder"].get("lost_total", 0)}


@pytest.fixture(scope="module")
def unobserved(tmp_path_factory) -> dict:
    from pneu_sim.tools.orchestrate import free_domain

    return _result(_orchestrate(tmp_path_factory.mktemp("watch"), "unobserved", free_domain()))


def _check_watched(watched: dict, base: dict, tmp: Path) -> None:
    """:func:`_check` against ``base``; if that fails, against a fresh unobserved run (module docstring)."""
    try:
        _check(watched, base)
    except AssertionError as first:
        from pneu_sim.tools.orchestrate import free_domain

        run = _orchestrate(tmp, "unobserved_again", free_domain())
        try:
            fresh = _result(run)
        finally:
            _end([run])
        try:
            _check(watched, fresh)
        except AssertionError as second:
            raise AssertionError(f"against the module's unobserved run: {first}; against a fresh one: "
                                 f"{second}") from None


def _check(watched: dict, base: dict) -> None:
    w, b = _figures(watched), _figures(base)
    assert w["publish_max_ms"] < PUBLISH_MAX_MS, (w, b)
    jitter_w, jitter_b = w["period_p99_ms"] - PERIOD_MS, max(b["period_p99_ms"] - PERIOD_MS, 0.0)
    assert jitter_w <= TAIL_RATIO * jitter_b + PERIOD_P99_MS, (w, b)
    assert w["delay_error_p99_ms"] <= TAIL_RATIO * max(b["delay_error_p99_ms"], 0.0) + DELAY_P99_MS, (w, b)
    assert w["lost"] == 0, w
    assert abs(watched["first_contact_s"] - base["first_contact_s"]) <= 0.03
    for key, (atol, rtol) in {"free_tracking_rms_mm": (0.05, 0.25), "contact_force_mean_N": (1.0, 0.25)}.items():
        assert abs(watched[key] - base[key]) <= atol + rtol * abs(base[key]), (key, watched[key], base[key])


@pytest.mark.parametrize("case", ["stopped", "slow", "full_rate", "killed"])
def test_watchers_do_not_disturb_the_run(tmp_path: Path, unobserved: dict, case: str) -> None:
    from pneu_sim.tools.orchestrate import free_domain

    domain = free_domain()
    if case == "stopped":  # (a): reliable and best effort, every topic, SIGSTOPped once matched
        args = [("--reliability", "reliable", "--topics", "all"), ("--reliability", "best_effort", "--topics", "all")]
    elif case == "slow":  # (b): 50 ms per message, reliable and best effort, every topic
        args = [("--reliability", "reliable", "--topics", "all", "--sleep-ms", "50"),
                ("--reliability", "best_effort", "--topics", "all", "--sleep-ms", "50")]
    elif case == "full_rate":  # (c): best effort at full rate on every topic
        args = [("--reliability", "best_effort", "--topics", "all")]
    else:  # crashed: SIGKILLed a second into the run, both reliabilities
        args = [("--reliability", "reliable", "--topics", "all"), ("--reliability", "best_effort", "--topics", "all")]
    watchers = [_watcher(domain, *a) for a in args]
    run = _orchestrate(tmp_path, case, domain)
    try:
        for w in watchers:
            _wait_matched(w)
        if case == "stopped":
            for w in watchers:
                os.killpg(w.pid, signal.SIGSTOP)
        if case == "killed":
            wait_progress(run.stderr, 20.0)  # into the run: discovery, the start, 2 s of it
            for w in watchers:
                os.killpg(w.pid, signal.SIGKILL)
        watched = _result(run)
    finally:
        _end([run, *watchers])
    _check_watched(watched, unobserved, tmp_path)


def test_live_view_with_a_client_does_not_disturb_the_run(tmp_path: Path, unobserved: dict) -> None:
    """(d): orchestrate --live, a Foxglove client subscribed to every channel."""
    import socket

    from foxglove_client import FoxgloveClient

    from pneu_msgs_py import topics as T
    from pneu_sim.tools.orchestrate import free_domain

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    run = _orchestrate(tmp_path, "live", free_domain(), "--live", f"127.0.0.1:{port}")
    got = []
    try:
        try:
            client = FoxgloveClient(f"ws://127.0.0.1:{port}", timeout_s=90, alive=lambda: run.poll() is None)
        except OSError:
            if run.poll() is None:
                raise
            raise AssertionError(f"the orchestrator ended ({run.returncode}) before its live view listened: "
                                 f"{run.stderr.read()[-3000:]}") from None
        client.read_until_advertised(list(T.TOPICS), timeout_s=90)
        client.subscribe(sorted(client.channels))
        got = client.receive(400, timeout_s=60)
        client.close()
        watched = _result(run)
    finally:
        _end([run])
    assert {t for t, _, _ in got} >= {"/master/state", "/slave/state"}
    assert watched["nodes"]["pneu_live"]["forwarded"] > 0
    _check_watched(watched, unobserved, tmp_path)


def test_a_stopped_watcher_on_another_host_does_not_disturb_the_run(tmp_path: Path, unobserved: dict,
                                                                    two_hosts) -> None:
    """The graph in one network namespace, a watcher in another across a veth, stopped with SIGSTOP."""
    from netns import ip  # noqa: F401 (the fixture made the namespaces)

    from pneu_sim.tools.orchestrate import free_domain

    ns_g, ns_w = two_hosts["ns"]
    a_g, a_w = two_hosts["addr"]
    profile = tmp_path / "graph_host.xml"
    subprocess.run([sys.executable, "-m", "pneu_msgs_py.fastdds", "--interface", a_g, "--peers", f"{a_g},{a_w}",
                    "--out", str(profile)], check=True)
    domain = free_domain()
    wenv = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    wenv.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_STATIC_PEERS=a_g)
    watcher = subprocess.Popen(["ip", "netns", "exec", ns_w, sys.executable, str(WATCHER), "--reliability",
                                "best_effort", "--topics", "all"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                               text=True, env=wenv, start_new_session=True)
    genv = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT", FASTRTPS_DEFAULT_PROFILES_FILE=str(profile))
    run = subprocess.Popen(["ip", "netns", "exec", ns_g, sys.executable, "-m", "pneu_sim.orchestrate", *ARGS,
                            "--domain-id", str(domain), "--out", str(tmp_path / "remote"), "--json"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=genv)
    try:
        _wait_matched(watcher)
        os.killpg(watcher.pid, signal.SIGSTOP)
        watched = _result(run)
    finally:
        _end([run, watcher])
    _check_watched(watched, unobserved, tmp_path)
