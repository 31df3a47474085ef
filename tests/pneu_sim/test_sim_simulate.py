"""The in-process simulator: the paper's claims, the bag, determinism, bad input."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pneu_sim.analysis import metrics
from pneu_sim.analysis.bagdata import BagError, run_data_from_bag
from pneu_sim.config.scenario import Scenario
from pneu_sim.studies.simulate import simulate

_RESULTS: dict[tuple[str, float], dict] = {}


def _result(model, env: str, delay: float) -> dict:
    key = (env, delay)
    if key not in _RESULTS:
        _RESULTS[key] = simulate(Scenario(env, delay), model, None)
    return _RESULTS[key]


@pytest.mark.parametrize("env", ["stiff", "soft"])
def test_zero_delay_meets_the_paper(model, env: str) -> None:
    r = _result(model, env, 0.0)
    st = r["stability"]
    # free motion and the end at rest; in contact the sim gains chatter (C_f above the critical gain of the
    # loop in contact, whose mode is at the 500 Hz loop's Nyquist frequency, 250 Hz): a 250 Hz limit cycle
    # against the stiff obstacle, the slave bouncing irregularly on the soft one
    assert st["phases"]["free"]["verdict"] == "stable" and st["phases"]["end"]["verdict"] == "stable", st
    c = st["phases"]["contact"]
    assert c["verdict"] == "oscillating", c
    if env == "stiff":
        assert c["frequency_Hz"] == pytest.approx(250.0, abs=0.5)
    else:
        assert c["kind"] == "irregular" and c["signal"].endswith(".force"), c
    assert r["free_force_peak_N"] <= 1.5          # paper: about +-1 N
    assert r["free_tracking_rms_mm"] <= 1.0       # "the slave follows correctly the master"
    assert 1.3 < r["first_contact_s"] < 1.8       # about 1.5 s of free motion
    assert r["contact_force_rms_N"] is not None and r["contact_force_peak_N"] > 1.0


@pytest.mark.parametrize("env", ["stiff", "soft"])
@pytest.mark.parametrize("delay", [0.01, 0.1])
def test_delayed_runs_stay_bounded(model, env: str, delay: float) -> None:
    r = _result(model, env, delay)
    # paper: "we could not observe any instability in simulation" in this range of delays. Here every
    # run moves freely and ends at rest (free and end phases stable or settling); in contact with the stiff
    # obstacle it rings (test_stiff_contact_rings_at_the_round_trip_frequency)
    st = r["stability"]
    assert st["phases"]["end"]["verdict"] in ("stable", "settling"), st["phases"]["end"]
    assert st["phases"]["free"]["verdict"] in ("stable", "settling"), st["phases"]["free"]
    # in contact the sim gains are not stable: against the stiff obstacle the loop rings (41.8 Hz at 10 ms,
    # one round trip per period at 0.1 s); the soft body bounces at 0.1 s (irregular, as held in contact:
    # the stability section's limit cycle of the unilateral contact)
    assert st["phases"]["contact"]["verdict"] != "diverged"
    # not pinned at the actuator's blocked force at full input (S (P_bal(10 V) - P_bal(-10 V)) = 79 N)
    assert r["operator_force_peak_N"] < 60.0 and r["contact_force_peak_N"] < 60.0
    assert r["delay_ms"]["master_to_slave"]["p50"] == pytest.approx(delay * 1e3)


def test_stiff_contact_rings_at_the_round_trip_frequency(model) -> None:
    """The paper's scenario, stiff, 0.1 s: while the slave is on the obstacle the master oscillates at
    about 1 / (2 T_d) = 5 Hz (one round trip per period) without decaying; the classifier calls the
    contact phase ``oscillating``, and free motion and the end only ``settling``."""
    st = _result(model, "stiff", 0.1)["stability"]
    c = st["phases"]["contact"]
    assert st["verdict"] == "oscillating" and st["phase"] == "contact"
    assert c["verdict"] == "oscillating" and c["signal"] == "master.position"
    assert c["frequency_Hz"] == pytest.approx(1.0 / (2 * 0.1), rel=0.1)
    assert 0.1e-3 < c["amplitude"] < 2e-3 and c["growth_per_s"] > np.log(0.9)
    assert st["phases"]["free"]["verdict"] != "oscillating"


def test_tracking_degrades_with_delay(model) -> None:
    rms = [_result(model, "stiff", d)["free_tracking_rms_mm"] for d in (0.0, 0.01, 0.1)]
    assert rms[0] < rms[1] < rms[2]


def test_bag_round_trip_gives_the_printed_metrics(model, tmp_path: Path) -> None:
    sc = Scenario("stiff", 0.01, jitter_s=0.002, loss=0.05, duration_s=3.0, seed=4)
    printed = simulate(sc, model, tmp_path / "run")
    from_bag = metrics.compute(run_data_from_bag(tmp_path / "run"))
    for key, value in from_bag.items():
        assert printed[key] == value, key
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader

    info = BagReader(tmp_path / "run").topics()
    assert set(info) == set(T.TOPICS)  # every topic of the contract
    assert info[T.MASTER_STATE].count == 1501
    assert info[T.SCENARIO].count == 1


def test_same_seed_same_bytes(model, tmp_path: Path) -> None:
    """Same seed, same bytes (the bag directory's name is part of its metadata, so it is kept)."""
    sc = Scenario("soft", 0.01, jitter_s=0.003, loss=0.1, duration_s=2.0, seed=11)
    for d in ("a", "b"):
        simulate(sc, model, tmp_path / d / "run")
    files_a = sorted((tmp_path / "a" / "run").iterdir())
    files_b = sorted((tmp_path / "b" / "run").iterdir())
    assert [f.name for f in files_a] == [f.name for f in files_b]
    for fa, fb in zip(files_a, files_b):
        assert fa.read_bytes() == fb.read_bytes(), fa.name
    other = simulate(Scenario("soft", 0.01, jitter_s=0.003, loss=0.1, duration_s=2.0, seed=12), model,
                     tmp_path / "c" / "run")
    assert other["delay_ms"] != simulate(sc, model, None)["delay_ms"]


def test_bag_missing_topics_is_named(tmp_path: Path) -> None:
    from pneu_msgs_py import cdr
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagWriter

    with BagWriter(tmp_path / "partial", [T.MASTER_STATE]) as bag:
        bag.write(T.MASTER_STATE, 0, cdr.serialize_joint_state(0, "master", 0.0, 0.0, 0.0))
    with pytest.raises(BagError, match="/slave/state"):
        run_data_from_bag(tmp_path / "partial")


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pneu_sim.simulate", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_cli_json_and_bag(tmp_path: Path) -> None:
    res = _cli("free", "0", "--duration", "1", "--json", "--out", "b", "--plot", "p.png", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["first_contact_s"] is None and out["scenario"]["environment"] == "free"
    assert (tmp_path / "b" / "metadata.yaml").is_file()
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, needle", [
    (["wall", "0.1"], "argument ENV: unknown environment 'wall'"),
    (["stiff", "-0.1"], "argument DELAY"),
    (["stiff", "abc"], "argument DELAY: not a number"),
    (["stiff", "0.1", "--loss", "1.5"], "argument --loss"),
    (["stiff", "0.1", "--loss", "1"], "argument --loss"),
    (["stiff", "0.1", "--jitter", "-1"], "argument --jitter"),
    (["stiff", "0.1", "--gains", "fast"], "argument --gains: unknown gain set 'fast'"),
    (["stiff", "0.1", "--arch", "3ch"], "argument --arch"),
    (["stiff", "0.1", "--duration", "0"], "argument --duration"),
    (["stiff", "0.1", "--seed", "x"], "argument --seed"),
    (["stiff", "0.1", "--outage", "3"], "argument --outage: expected START:LENGTH"),
    (["stiff", "0.1", "--outage", "3:x"], "argument --outage: not a number"),
    (["stiff", "0.1", "--outage", "3:0"], "argument --outage"),
    (["stiff", "0.1", "--outage=-1:2"], "argument --outage: START must be >= 0"),
    (["stiff", "0.1", "--enable-at", "99"], "argument --enable-at"),
    (["stiff", "0.1", "--enable-at", "a"], "argument --enable-at: not a number"),
    (["stiff", "0.1", "--motion", "wave"], "argument --motion: unknown motion 'wave'"),
    (["free", "0.1", "--motion", "press-hold"], "argument --motion: press-hold needs an obstacle"),
])
def test_cli_bad_arguments(tmp_path: Path, args: list[str], needle: str) -> None:
    res = _cli(*args, cwd=tmp_path)
    assert res.returncode == 2
    assert needle in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert not (tmp_path / "bags").exists()


@pytest.mark.parametrize("edit, needle", [
    (("plant.yaml", "mass_kg: 0.5", "mass_kg: -0.5"), "plant.yaml: plant.mass_kg: must be a finite number > 0"),
    (("plant.yaml", "piston_area_m2: 1.814e-4", "piston_area_m2: 0.0"), "plant.piston_area_m2"),
    (("hand.yaml", "      cycles: 1.0                      # one push, then hold still\n", ""), "hand.cycles: missing key"),
])
def test_cli_bad_parameter_file(tmp_path: Path, params_copy: Path, edit: tuple[str, str, str], needle: str) -> None:
    f = params_copy / edit[0]
    text = f.read_text()
    assert edit[1] in text
    f.write_text(text.replace(edit[1], edit[2], 1))
    res = _cli("stiff", "0.1", "--params-dir", str(params_copy), cwd=tmp_path)
    assert res.returncode == 2
    assert needle in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "bags").exists()


def test_cli_refuses_existing_out(tmp_path: Path) -> None:
    (tmp_path / "b").mkdir()
    res = _cli("stiff", "0", "--out", "b", cwd=tmp_path)
    assert res.returncode == 2 and "--out" in res.stderr


@pytest.mark.parametrize("args, needle", [
    (["--out", "/nonexistent/dir/b"], "argument --out: directory /nonexistent/dir does not exist"),
    (["--out", "b", "--plot", "/nonexistent/p.png"], "argument --plot: directory /nonexistent does not exist"),
    (["--out", "b", "--plot", "p.svg"], "argument --plot"),
])
def test_cli_unwritable_outputs(tmp_path: Path, args: list[str], needle: str) -> None:
    res = _cli("stiff", "0", "--duration", "0.5", *args, cwd=tmp_path)
    assert res.returncode == 2 and needle in res.stderr, res.stderr
    assert not list(tmp_path.iterdir())


def test_run_shorter_than_the_delay_still_reads_back(model, tmp_path: Path) -> None:
    printed = simulate(Scenario("stiff", 5.0, duration_s=1.0), model, tmp_path / "short")
    again = metrics.compute(run_data_from_bag(tmp_path / "short"))
    assert printed["delay_ms"] == again["delay_ms"] and again["delay_ms"]["master_to_slave"]["count"] == 0


def test_output_into_a_closed_pipe_ends_quietly() -> None:
    """``simulate ... | head -1``: the reader goes away; the command exits 141 without a traceback."""
    import subprocess
    import sys

    code = ("import sys; from pneu_sim.base.cli import run_command\n"
            "def command(argv):\n"
            "    for _ in range(1000): sys.stdout.write('x' * 100_000)\n"  # far more than a pipe holds
            "    sys.stdout.flush(); return 0\n"
            "sys.exit(run_command(command, None))\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.read(1)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and "Traceback" not in err, err


class _FailingReads:
    """A simulated cylinder whose reads fail (:class:`pneu_sim.drivers.driver.DriverFault`) in ``[from_ns, until_ns)``."""

    def __init__(self, inner, from_ns: int, until_ns: int) -> None:
        self.inner, self.from_ns, self.until_ns = inner, from_ns, until_ns
        self.attempts: list[int] = []

    def read(self, t_ns: int):
        from pneu_sim.drivers.driver import DriverFault

        self.attempts.append(t_ns)
        if self.from_ns <= t_ns < self.until_ns:
            raise DriverFault("timeout: injected")
        return self.inner.read(t_ns)

    def __getattr__(self, name: str):
        return getattr(self.inner, name)


def test_a_driver_fault_in_process_takes_the_nodes_path(model, tmp_path: Path) -> None:
    """The simulator runs the nodes' period (read, publish, receive, command, write), its driver-fault path
    included: a slave whose reads fail from 1.00 to 1.03 s holds at once (reason ``driver: ...``), is tried
    again only after ``DRIVER_RETRY_S`` (no attempt, no state published from 1.000 to 1.098 s: 50 periods), and
    the run is the same twice."""
    from pneu_msgs_py import topics as T
    from pneu_msgs_py.bag import BagReader, BagWriter
    from pneu_sim.drivers.sides import DRIVER_RETRY_S, side_driver
    from pneu_sim.studies.simulate import Simulation

    sc = Scenario("stiff", 0.01, duration_s=2.0)
    period = model.period_ns
    runs = []
    for name in ("a", "b"):
        slave = _FailingReads(side_driver(model, "slave", sc), 1_000_000_000, 1_030_000_000)
        sim = Simulation(sc, model, drivers=(side_driver(model, "master", sc), slave))
        with BagWriter(tmp_path / name) as bag:
            data = sim.run(bag)
        runs.append((sim, slave, data))
    sim, slave, data = runs[0]
    hold = [(t, mode) for t, role, mode in sim.mode_log if role == "slave"]
    assert hold[0] == (1_000_000_000, "safe_hold"), sim.mode_log
    assert sim.slave_side.supervisor.state.reason == "driver: timeout: injected"
    skipped = int(round(DRIVER_RETRY_S * 1e9 / period))
    missing = set(range(1_000_000_000, 1_000_000_000 + skipped * period, period))
    assert len(missing) == 50
    n = sim.steps + 1
    assert not missing & set(slave.attempts) - {1_000_000_000}  # tried at the fault, then not before the retry
    assert len(slave.attempts) == n - skipped + 1
    assert not missing & set(data.slave.stamp_ns.tolist())
    assert data.slave.stamp_ns.size == n - skipped and data.master.stamp_ns.size == n
    info = BagReader(tmp_path / "a").topics()
    assert info[T.SLAVE_STATE].count == n - skipped and info[T.MASTER_STATE].count == n
    assert info[T.SLAVE_VALVE_CMD].count == n - skipped + 1  # the 0 V written at the fault
    assert np.isfinite(data.slave.position_m).all() and np.isfinite(data.slave.valve_V).all()
    other = runs[1][2]
    np.testing.assert_array_equal(other.slave.position_m, data.slave.position_m)
    np.testing.assert_array_equal(other.master.valve_V, data.master.valve_V)


def test_press_hold_motion_is_the_held_contact_run(model) -> None:
    """``--motion press-hold`` is the stability study's persistent-contact run (the same Simulation, bit for
    bit): both sides start at rest 5 mm before the obstacle, the hand presses and holds; the slave stays in
    contact to the end and, stable, holds the press force through the hand's spring (3 N, within the
    hand's damping and the 4-channel law's force error: 10 %)."""
    from pneu_sim.config.scenario import APPROACH_M, PRESS_FORCE_N, hand_motion, press_points
    from pneu_sim.studies.simulate import Simulation
    from pneu_sim.studies.stability import contact_run

    held, _sim = contact_run(model, "soft", "exp", 0.05, duration_s=6.0)
    scenario = Scenario("soft", 0.05, gains="exp", duration_s=6.0, motion="press-hold")
    run = simulate(scenario, model, None)
    data = Simulation(scenario, model).run()
    for a, b in ((data.slave.position_m, held.slave.position_m), (data.master.position_m, held.master.position_m),
                 (data.slave.force_N, held.slave.force_N)):
        np.testing.assert_array_equal(a, b)
    y0, target, _c = press_points(model, "soft")
    env = model.environments["soft"]
    assert y0 == pytest.approx(env.contact_position_m - APPROACH_M, abs=1e-15)
    start, reference = hand_motion(model, "soft", "press-hold")
    assert start == y0 and reference(0.0) == (y0, 0.0) and reference(10.0) == (target, 0.0)
    assert data.master.position_m[0] == pytest.approx(y0, abs=1e-6)
    assert data.slave.position_m[0] == pytest.approx(y0, abs=1e-6)
    assert data.contact[data.contact_ns >= data.contact_ns[-1] - 4_000_000_000].all()
    last = data.slave.stamp_ns >= data.slave.stamp_ns[-1] - 1_000_000_000
    assert np.mean(data.slave.force_N[last]) == pytest.approx(PRESS_FORCE_N, rel=0.10)
    assert run["stability"]["verdict"] in ("stable", "settling"), run["stability"]
