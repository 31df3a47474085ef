"""The pre-flight across a relayed link: a user-space relay (tests/pneu_graph/relay.py) in a middle network
namespace adds 20 ms +- 2 ms (a 2 Hz sine: in order, its distribution known) and drops one packet in 100 each
way; the pre-flight,
run with the documented commands (responder on one host, prober on the other), measures them within 10 %."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from netns import relayed_hosts  # noqa: F401 (the fixture)

RELAY = Path(__file__).with_name("relay.py")


def _wave_jitter_ms() -> float:
    import numpy as np

    v = 2.0 * np.sin(2 * np.pi * np.linspace(0.0, 1.0, 200_001))
    lo, hi = np.percentile(v, [1, 99])
    return float(np.std(v[(v >= lo) & (v <= hi)]))


WAVE_JITTER_MS = _wave_jitter_ms()
"""The std of 20 ms + 2 ms sin(.) within its p1-p99: 1.40 ms (2/sqrt(2) = 1.41 ms untrimmed)."""
DOMAIN = "9"


def _in(ns: str, *cmd: str, **kw) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS_"))}
    return subprocess.Popen(["ip", "netns", "exec", ns, *cmd], env=env, text=True, start_new_session=True, **kw)


def test_preflight_measures_a_relays_delay_jitter_and_loss(relayed_hosts, tmp_path: Path) -> None:  # noqa: F811
    ns, veth, addr = relayed_hosts["ns"], relayed_hosts["veth"], relayed_hosts["addr"]
    summary = tmp_path / "relay.json"
    relay = _in(ns["r"], sys.executable, str(RELAY), "--a", veth["ra"], "--b", veth["rb"], "--delay-ms", "20",
                "--jitter-ms", "2", "--wave-ms", "500", "--drop-every", "100", "--summary", str(summary),
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE)
    responder = _in(ns["b"], sys.executable, "-m", "pneu_sim.preflight", "--serve", "--interface", addr["b"],
                    "--peers", f"{addr['a']},{addr['b']}", "--domain-id", DOMAIN, stdout=subprocess.PIPE,
                    stderr=subprocess.PIPE)
    procs = [relay, responder]
    try:
        assert relay.stdout.readline().strip() == "relaying", relay.stderr.read()
        probe = subprocess.run(["ip", "netns", "exec", ns["a"], sys.executable, "-m", "pneu_sim.preflight", "--peer",
                                addr["b"], "--interface", addr["a"], "--domain-id", DOMAIN, "--duration", "10",
                                "--expected-delay", "0", "--json"], capture_output=True, text=True, timeout=120,
                               env={k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS_"))})
        # a stricter stale margin, same link: no-go, naming the check
        strict = tmp_path / "params"
        from pneu_sim.model.params import params_dir

        shutil.copytree(params_dir(), strict)
        text = (strict / "safety.yaml").read_text()
        (strict / "safety.yaml").write_text(text.replace("stale_margin_s: 0.05", "stale_margin_s: 0.01"))
        assert "stale_margin_s: 0.01" in (strict / "safety.yaml").read_text()
        nogo = subprocess.run(["ip", "netns", "exec", ns["a"], sys.executable, "-m", "pneu_sim.preflight", "--peer",
                               addr["b"], "--interface", addr["a"], "--domain-id", DOMAIN, "--duration", "2",
                               "--expected-delay", "0", "--params-dir", str(strict), "--json"], capture_output=True,
                              text=True,
                              timeout=120, env={k: v for k, v in os.environ.items()
                                                if not k.startswith(("ROS_", "FASTRTPS_"))})
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
    assert probe.returncode == 0, probe.stderr[-2000:]
    fig = json.loads(probe.stdout)
    link = json.loads(summary.read_text())
    a_to_b = link[f"{veth['ra']}->{veth['rb']}"]
    b_to_a = link[f"{veth['rb']}->{veth['ra']}"]
    print("pre-flight:", json.dumps({k: fig[k] for k in ("to_peer", "from_peer", "loss_to_peer", "loss_from_peer",
                                                          "clock_offset_ms")}), "relay:", json.dumps(link))
    assert fig["go"] is True and fig["probes"] == 5000
    for way, applied in (("to_peer", a_to_b), ("from_peer", b_to_a)):
        got = fig[way]
        # the relay's 20 ms (what it applied: 20 ms and the in-order rule), within 10 %
        assert got["mean_ms"] == pytest.approx(20.0, rel=0.10), (way, got)
        assert got["mean_ms"] == pytest.approx(applied["delay_mean_ms"], rel=0.10), (way, got, applied)
        # its jitter, within 10 %: the relay's delay law, 2 ms sin(2 pi t / 0.5 s), sampled as the probes are and
        # cut to p1-p99 as the pre-flight does (an independent reference: the law, not the relay's own clock)
        assert got["jitter_ms"] == pytest.approx(WAVE_JITTER_MS, rel=0.10), (way, got, applied)
        assert 17.5 < got["p50_ms"] < 22.5 and got["p99_ms"] < 25.0, (way, got)
        # one in 100 dropped: 1 % within 10 %
        assert fig[f"loss_{way}"] == pytest.approx(0.01, rel=0.10), (way, fig[f"loss_{way}"], applied)
    # both "hosts" share one kernel clock: the offset estimated across the jittered link is below the jitter
    assert abs(fig["clock_offset_ms"]) < 1.0, fig["clock_offset_ms"]
    assert nogo.returncode == 1, nogo.stdout + nogo.stderr
    second = json.loads(nogo.stdout)
    assert second["go"] is False and "rejected as stale" in second["failed"][0], second["failed"]
    # a second probe of the same responder counts only its own probes (each prober has its session)
    assert 0.0 <= second["loss_to_peer"] < 0.05 and 0.0 <= second["loss_from_peer"] < 0.05, second
