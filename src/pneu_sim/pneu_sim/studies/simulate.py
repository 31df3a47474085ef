"""In-process simulator: master, channel and slave stepped deterministically.

``python -m pneu_sim.simulate ENV DELAY [--jitter S] [--loss P] [--gains sim|exp]
[--arch 4ch|4ch-literal|peb|dfr|tdpa|tdpa-er] [--plant paper|rig] [--hose L_M]
[--hose-master L_M] [--hose-slave L_M] [--supply P_PA] [--duration S] [--seed N]
[--out DIR | --no-bag] [--json] [--plot FILE.png]``

The same model (:class:`~pneu_sim.drivers.sim_plant.SimulatedCylinder`), controller
(:mod:`pneu_sim.control.four_channel`) and delay line (:mod:`pneu_sim.control.delay`) code that the
nodes use, stepped in one process at the control rate, faster than real
time.  Each control tick ``t_k`` is the nodes' period
(:meth:`pneu_sim.drivers.sides.ControlSide.read` and :meth:`~pneu_sim.drivers.sides.ControlSide.act`, the
driver-fault path included); only where the samples go differs:

1. both sides read their sensors (state at ``t_k``) and publish their state,
   stamped ``t_k``, into the channel (a delay line in memory instead of the
   middleware; a side whose reading failed publishes nothing);
2. the channel releases every sample due by ``t_k`` (logged at its exact
   release time, the ``/slave/master_state`` and ``/master/slave_state`` a
   recorder would see);
3. each controller (:class:`pneu_sim.drivers.sides.ControlSide`, as in the nodes)
   computes its valve input from its own sensors and the latest sample
   received from the other side, and writes it.  Before the first one
   arrives it uses the other side's rest state (both start at rest at the
   same position: the system was at rest before t = 0);
4. both plants integrate to ``t_{k+1}`` with the inputs held.

Writes a rosbag2 MCAP bag with every topic of the contract, log time =
simulated time (ns from the start), and prints the metrics of
:mod:`pneu_sim.analysis.metrics`.  Same seed, same bytes in the bag.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pneu_msgs_py import cdr
from pneu_msgs_py import topics as T
from pneu_msgs_py.msg import DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time
from pneu_sim.analysis import metrics as M
from pneu_sim.analysis.plots import plot_run
from pneu_sim.base.cli import check_writable, run_command
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.loader import Model, load_model
from pneu_sim.config.scenario import Scenario, add_arguments, default_bag_dir, scenario_from_args
from pneu_sim.control.delay import ChannelParams, DelayLine
from pneu_sim.drivers.driver import Sensors
from pneu_sim.drivers.sides import ControlSide, Remote, build_side, run_record
from pneu_sim.drivers.sim_plant import SimulatedCylinder

STATUS_PERIOD_S = 0.1  # 10 Hz diagnostics (every round(0.1 s / period) ticks)


def _status(stamp_ns: int, name: str, values: dict[str, str]) -> bytes:
    msg = DiagnosticArray(Header(Time.from_ns(stamp_ns), ""), [
        DiagnosticStatus(DiagnosticStatus.OK, name, values.get("mode", ""), name,
                         [KeyValue(k, v) for k, v in values.items()])])
    return cdr.serialize(msg)


def _no_time() -> int:
    """The simulator's clock for a failed driver attempt's duration: none (simulated time only)."""
    return 0


class _SideRun:
    """One side of an in-process run: its driver and controller, its delay lines, what it read and applied."""

    def __init__(self, role: str, driver: SimulatedCylinder, side: ControlSide, n: int,
                 outgoing: DelayLine[Remote], incoming: DelayLine[Remote]) -> None:
        self.role, self.driver, self.side = role, driver, side
        self.outgoing, self.incoming = outgoing, incoming
        self.topics = T.SIDE_TOPICS[role]
        self.serialize = side.sample_serializer()
        self.rec = np.empty((n, 6))  # y, v, f, u, P_p, P_n
        self.read_ok = np.zeros(n, dtype=bool)  # the period's reading came
        self.wrote_ok = np.zeros(n, dtype=bool)  # the period's command was applied
        self.delays_ns: list[int] = []  # of the samples received from the other side
        self.reading: Sensors | None = None
        self.published: Remote | None = None
        self.applied: float | None = None

    def read(self, k: int, t: int) -> None:
        """Period ``k`` at ``t`` ns: read and, if the reading came, publish the state into the channel."""
        self.reading = s = self.side.read(self.driver, t, t)
        self.published = None
        if s is not None:
            self.rec[k] = (s.position_m, s.velocity_m_per_s, s.force_N, 0.0, s.pressure_p_Pa, s.pressure_n_Pa)
            self.read_ok[k] = True
            self.published = self.side.sample(t, s)
            self.outgoing.push(t, self.published)

    def act(self, k: int, t: int) -> None:
        """Command and write (what the driver applied is kept)."""
        self.applied = u = self.side.act(self.driver, self.reading, t)
        if u is not None:
            self.rec[k, 3] = u
            self.wrote_ok[k] = True

    def valve_at_readings(self, stamps: np.ndarray) -> np.ndarray:
        """The applied valve input (V) at the stamps of the readings; interpolated between the applied ones where
        a write failed, as a bag's reader takes it."""
        rec, wrote = self.rec, self.wrote_ok
        if wrote.all():
            valve = rec[:, 3]
        elif wrote.any():
            valve = np.interp(stamps, stamps[wrote], rec[wrote, 3])
        else:
            valve = np.zeros(stamps.size)
        return valve[self.read_ok].copy()

    def series(self, stamps: np.ndarray, valve_V: np.ndarray) -> M.SideSeries:
        """The periods whose reading came, with ``valve_V`` (:meth:`valve_at_readings`)."""
        r = self.rec[self.read_ok]
        return M.SideSeries(stamps[self.read_ok], r[:, 0].copy(), r[:, 1].copy(), r[:, 2].copy(), r[:, 4].copy(),
                            r[:, 5].copy(), valve_V)


class Simulation:
    """One in-process run.

    Parameters
    ----------
    scenario : Scenario
    model : Model
    drivers : (SimulatedCylinder, SimulatedCylinder), optional
        Master and slave cylinders of a test rig (their own loads and start),
        instead of the scenario's hand and environment.
    rest_position_m : float, optional
        Common start position of the rig's cylinders (default: where the scenario's motion starts).
    """

    def __init__(self, scenario: Scenario, model: Model, *,
                 drivers: tuple[SimulatedCylinder, SimulatedCylinder] | None = None,
                 rest_position_m: float | None = None) -> None:
        self.scenario = scenario
        self.model = model
        dm, ds = drivers if drivers is not None else (None, None)
        self.master, self.master_side = build_side(model, "master", scenario, driver=dm,
                                                   rest_position_m=rest_position_m, attempt_clock_ns=_no_time)
        self.slave, self.slave_side = build_side(model, "slave", scenario, driver=ds,
                                                 rest_position_m=rest_position_m, attempt_clock_ns=_no_time)
        self.mode_log: list[tuple[int, str, str]] = []  # (t_ns, role, mode) at each change
        rng_ms, rng_sm = (np.random.default_rng(s) for s in np.random.SeedSequence(scenario.seed).spawn(2))
        self.to_slave: DelayLine[Remote] = DelayLine(ChannelParams.of(scenario), rng_ms)
        self.to_master: DelayLine[Remote] = DelayLine(ChannelParams.of(scenario), rng_sm)
        self.period_ns = model.period_ns
        self.steps = int(round(scenario.duration_s * 1e9 / self.period_ns))

    def run(self, bag: object | None = None,
            progress: Callable[[float], None] | None = None) -> M.RunData:
        """Run to the end; write every message to ``bag`` (a BagWriter) if given.

        Each period is the nodes' (:meth:`pneu_sim.drivers.sides.ControlSide.read` and
        :meth:`~pneu_sim.drivers.sides.ControlSide.act`, driver faults included); the
        samples go through the two delay lines instead of the middleware.  A
        period whose reading failed publishes no state (as a node), and one
        whose write failed no valve command.
        """
        n = self.steps + 1
        period = self.period_ns
        m = _SideRun("master", self.master, self.master_side, n, self.to_slave, self.to_master)
        s = _SideRun("slave", self.slave, self.slave_side, n, self.to_master, self.to_slave)
        contact = np.zeros(n, dtype=bool)
        stamps = np.arange(n, dtype=np.int64) * period
        counts = {name: 0 for name in T.TOPICS}
        write = None
        if bag is not None:
            fp = cdr.fluid_pressure_serializer()
            f64, b8 = cdr.serialize_float64, cdr.serialize_bool
            write = bag.write  # type: ignore[attr-defined]
            write(T.SCENARIO, 0, cdr.serialize_string(run_record(self.scenario, self.model)))
        counts[T.SCENARIO] += 1
        every = max(1, n // 100)
        status_every = max(1, int(round(STATUS_PERIOD_S * 1e9 / period)))
        enables = sorted(int(round(x * 1e9)) for x in self.scenario.enable_at)
        for k in range(n):
            t = k * period
            modes = (m.side.mode, s.side.mode)
            for r in (m, s):  # each side reads and publishes its state at once
                r.read(k, t)
            if s.reading is not None:
                contact[k] = s.reading.contact
            out: list[tuple[int, str, bytes]] = []
            for r, peer in ((s, m), (m, s)):  # the channel releases what is due (to the slave first)
                for rel, item in r.incoming.pop_due(t):
                    r.side.receive(item, t)
                    r.delays_ns.append(rel - item.stamp_ns)
                    if write is not None:
                        out.append((rel, r.topics.remote, peer.serialize(item)))
            while enables and enables[0] <= t:  # the operator's re-enable request
                enables.pop(0)
                s.side.supervisor.request_enable(t)
                counts[T.SLAVE_ENABLE] += 1
                if write is not None:
                    write(T.SLAVE_ENABLE, t, cdr.serialize_string(""))  # the session id (none in process)
            for r in (m, s):
                r.act(k, t)
            changed = modes != (m.side.mode, s.side.mode)
            if changed:
                for r, before in ((m, modes[0]), (s, modes[1])):
                    if r.side.mode != before:
                        self.mode_log.append((t, r.role, r.side.mode))
            if write is not None:
                out.sort(key=lambda e: e[0])
                for rel, topic, data in out:
                    write(topic, rel, data)
                for r in (m, s):
                    if r.reading is not None and r.published is not None:  # a reading: its sample was taken
                        write(r.topics.state, t, r.serialize(r.published))
                        write(r.topics.pressure_p, t, fp(t, r.reading.pressure_p_Pa))
                        write(r.topics.pressure_n, t, fp(t, r.reading.pressure_n_Pa))
                    if r.applied is not None:
                        write(r.topics.valve_cmd, t, f64(r.applied))
                if s.reading is not None:
                    write(T.SLAVE_CONTACT, t, b8(s.reading.contact))
                if k % status_every == 0 or changed:
                    self._write_status(write, t, k)
            if k % status_every == 0 or changed:
                for topic in (T.MASTER_STATUS, T.SLAVE_STATUS, T.CHANNEL_STATUS):
                    counts[topic] += 1
            if k + 1 < n:
                for r in (m, s):
                    r.driver.advance(t, t + period)
            if progress is not None and k % every == 0:
                progress(k / (n - 1))
        for r in (m, s):
            for topic in (r.topics.state, r.topics.pressure_p, r.topics.pressure_n):
                counts[topic] = int(r.read_ok.sum())
            counts[r.topics.valve_cmd] = int(r.wrote_ok.sum())
            counts[r.topics.remote] = len(r.delays_ns)
        counts[T.SLAVE_CONTACT] = int(s.read_ok.sum())
        recorded = bag is not None
        self.valve_cmd = (m.valve_at_readings(stamps), s.valve_at_readings(stamps))  # V, at each side's stamps
        master, slave = m.series(stamps, self.valve_cmd[0]), s.series(stamps, self.valve_cmd[1])
        both = m.read_ok & s.read_ok
        self.pressures = np.column_stack([m.rec[both, 4:6], s.rec[both, 4:6]])  # Pa: master P, N; slave P, N
        return M.RunData(
            master=master, slave=slave,
            contact_ns=stamps[s.read_ok], contact=contact[s.read_ok],
            delay_to_slave_ns=np.asarray(s.delays_ns, dtype=np.int64),
            delay_to_master_ns=np.asarray(m.delays_ns, dtype=np.int64),
            counts={topic: {"published": c, "recorded": c if recorded else 0}
                    for topic, c in counts.items()},
        )

    def _write_status(self, write: Callable[[str, int, bytes], None], t: int, k: int) -> None:
        period_ms = f"{self.period_ns / 1e6:.3f}"
        write(T.MASTER_STATUS, t, _status(t, "pneu_master", {
            **self.master_side.supervisor.status_values(), "loop_period_ms": period_ms, "cycles": str(k)}))
        write(T.SLAVE_STATUS, t, _status(t, "pneu_slave", {
            **self.slave_side.supervisor.status_values(), "loop_period_ms": period_ms, "cycles": str(k),
            "impacts": str(self.slave.impacts)}))
        st_s, st_m = self.to_slave.stats, self.to_master.stats
        write(T.CHANNEL_STATUS, t, _status(t, "pneu_channel", {
            "mode": "running", "delay_s": f"{self.scenario.delay_s:g}",
            "jitter_s": f"{self.scenario.jitter_s:g}", "loss": f"{self.scenario.loss:g}",
            "to_slave_pushed": str(st_s.pushed), "to_slave_lost": str(st_s.lost),
            "to_slave_released": str(st_s.released), "to_slave_stale": str(st_s.stale),
            "to_slave_cut": str(st_s.cut),
            "to_master_pushed": str(st_m.pushed), "to_master_lost": str(st_m.lost),
            "to_master_released": str(st_m.released), "to_master_stale": str(st_m.stale),
            "to_master_cut": str(st_m.cut)}))


def simulate(scenario: Scenario, model: Model, out: Path | None,
             progress: Callable[[float], None] | None = None, plot: Path | None = None) -> dict:
    """Run a scenario in process; write the bag to ``out`` (None: no bag). Returns the metrics.

    With ``plot``, also draws the run (:func:`pneu_sim.analysis.plots.plot_run`) to that PNG.  The bag
    is written under its final name inside a hidden temporary directory beside ``out`` and
    moved into place only when everything (plot included) succeeded: no partial output.
    """
    sim = Simulation(scenario, model)
    title = (f"{scenario.environment}, delay {scenario.delay_s:g} s, {scenario.architecture}, "
             f"gains {scenario.gains}")
    if out is None:
        data = sim.run(None, progress)
        if plot is not None:
            plot_run(data, plot, title, sim.valve_cmd)
    else:
        import shutil

        from pneu_msgs_py.bag import BagWriter

        if out.exists():
            raise ScenarioError("--out", f"{out} exists; choose a new directory")
        staging = out.parent / f".{out.name}.partial"
        try:
            shutil.rmtree(staging, ignore_errors=True)
            staging.mkdir(parents=True)
        except OSError as exc:
            raise ScenarioError("--out", f"cannot create {out} ({exc.strerror})") from None
        try:
            with BagWriter(staging / out.name) as bag:
                data = sim.run(bag, progress)
            if plot is not None:
                plot_run(data, plot, title, sim.valve_cmd)
            (staging / out.name).rename(out)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    result = M.compute(data)
    result["scenario"] = dataclasses.asdict(scenario)
    result["bag"] = str(out) if out is not None else None
    return result


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_sim.simulate",
                                     description="Run a teleoperation scenario in process and record it.")
    add_arguments(parser)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--out", type=Path, default=None, help="bag directory (default bags/sim_<env>_<delay>_<UTC>)")
    group.add_argument("--no-bag", action="store_true", help="do not write a bag")
    parser.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                        help="draw positions, forces, contact, valve inputs and delays")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = parser.parse_args(argv)
    scenario = scenario_from_args(args)
    model = load_model(args.params_dir)
    run_record(scenario, model)  # validates --gains before anything is written
    out = None if args.no_bag else (args.out if args.out is not None else default_bag_dir(scenario, "sim_"))
    if out is not None and out.exists():
        raise ScenarioError("--out", f"{out} exists; choose a new directory")
    show = not args.quiet and not args.json and sys.stderr.isatty()

    def progress(frac: float) -> None:
        print(f"\rsimulating {scenario.environment} {scenario.delay_s:g} s: {100 * frac:5.1f} %",
              end="", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    if args.plot is not None:
        check_writable("--plot", args.plot, ".png")
    if out is not None and args.out is not None:
        check_writable("--out", out)  # the default bags/ directory is created when missing
    result = simulate(scenario, model, out, progress if show else None, args.plot)
    wall = time.perf_counter() - t0
    if show:
        print(file=sys.stderr)
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print(f"scenario {scenario.describe()}")
    print(M.summary(result))
    print(f"simulated {scenario.duration_s:g} s in {wall:.2f} s wall ({scenario.duration_s / wall:.1f}x real time)")
    print(f"bag {result['bag']}" if result["bag"] else "bag not written (--no-bag)")
    if args.plot is not None:
        print(f"plot {args.plot}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_command(command, argv))
