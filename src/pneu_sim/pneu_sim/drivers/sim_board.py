"""A simulated serial analog I/O board on a pseudo-terminal (hardware in the loop, in software).

``python -m pneu_sim.sim_board --role slave|master [--env stiff] [--fault silent|garbage [--fault-after S]]``

Opens a pty, prints ``PORT <path>`` and answers the line protocol of
:mod:`pneu_sim.drivers.driver` with a :class:`~pneu_sim.drivers.sim_plant.SimulatedCylinder`
(the hand on the master, the environment in front of the slave) advanced in
real time between requests.  Like the real board it saturates the input and
puts the valve at 0 V when no ``W`` has come for 50 ms.  Fault injection for
tests: ``silent`` stops answering after ``--fault-after`` seconds; ``garbage``
answers with a corrupt checksum from then on; without ``--fault-after`` the
fault starts on SIGUSR1.  Stop with SIGINT or SIGTERM.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time

from pneu_sim.drivers.driver import BOARD_WATCHDOG_S, DriverFault, checksum, frame, unframe
from pneu_sim.drivers.sim_plant import SimulatedCylinder

STEP_NS = 1_000_000  # the plant is advanced in steps of at most 1 ms


class SimBoard:
    """The board: a cylinder behind the protocol on a pty.

    Parameters
    ----------
    cylinder : SimulatedCylinder
    fault : str, optional
        ``silent`` or ``garbage``.
    fault_after_s : float
        When the fault starts, s after :meth:`start`.
    """

    def __init__(self, cylinder: SimulatedCylinder, fault: str | None = None, fault_after_s: float = 0.0) -> None:
        if fault not in (None, "silent", "garbage"):
            raise ValueError("fault must be silent or garbage")
        self.cyl = cylinder
        self.fault = fault
        self.fault_after_ns = int(fault_after_s * 1e9)
        self.requests = 0
        self._seq = 0
        self._stop = threading.Event()
        self._master_fd, self._slave_fd = os.openpty()
        self.port = os.ttyname(self._slave_fd)
        import tty

        tty.setraw(self._slave_fd)
        tty.setraw(self._master_fd)
        self._thread = threading.Thread(target=self._serve, name="sim-board", daemon=True)

    def inject(self) -> None:
        """Start the configured fault now."""
        self.fault_after_ns = time.monotonic_ns() - self._t0

    def start(self) -> SimBoard:
        self.cyl.warm_up()  # compile the kernel before the first request, as firmware would be ready
        self._t0 = time.monotonic_ns()
        self._t_plant = 0
        self._last_w = 0
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        for fd in (self._master_fd, self._slave_fd):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> SimBoard:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _advance_to(self, t_ns: int) -> None:
        if t_ns - self._last_w > BOARD_WATCHDOG_S * 1e9:  # the board's own watchdog: valve to null
            self.cyl.write(0.0)
        while self._t_plant < t_ns:
            t1 = min(t_ns, self._t_plant + STEP_NS)
            self.cyl.advance(self._t_plant, t1)
            self._t_plant = t1

    def _reply(self, body: str, now: int) -> bytes:
        if self.fault == "garbage" and now >= self.fault_after_ns:
            return f"{body}*{(int(checksum(body), 16) ^ 0x5A):02X}\n".encode()
        return frame(body)

    def _handle(self, line: bytes, now: int) -> bytes | None:
        if self.fault == "silent" and now >= self.fault_after_ns:
            return None
        try:
            body = unframe(line)
        except DriverFault:
            return self._reply("ERR bad checksum", now)
        parts = body.split()
        self._advance_to(now)
        if parts == ["R"]:
            s = self.cyl.read(now)
            self._seq += 1
            return self._reply(f"S {self._seq} {s.position_m:.9e} {s.velocity_m_per_s:.9e} {s.force_N:.9e} "
                               f"{s.pressure_p_Pa:.6e} {s.pressure_n_Pa:.6e} {int(s.contact)}", now)
        if len(parts) == 2 and parts[0] == "W":
            try:
                u = float(parts[1])
            except ValueError:
                return self._reply("ERR bad voltage", now)
            self._last_w = now
            return self._reply(f"OK {self.cyl.write(u):.6f}", now)
        if len(parts) == 2 and parts[0] == "E" and parts[1] in ("0", "1"):
            (self.cyl.enable if parts[1] == "1" else self.cyl.disable)()
            return self._reply(f"OK {parts[1]}", now)
        return self._reply("ERR unknown request", now)

    def _serve(self) -> None:
        import select

        buf = b""
        while not self._stop.is_set():
            r, _w, _x = select.select([self._master_fd], [], [], 0.05)
            if not r:
                continue
            try:
                chunk = os.read(self._master_fd, 4096)
            except OSError:
                return
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                self.requests += 1
                out = self._handle(line + b"\n", time.monotonic_ns() - self._t0)
                if out is not None:
                    os.write(self._master_fd, out)


def command(argv: list[str] | None) -> int:
    from pneu_sim.base.errors import ScenarioError
    from pneu_sim.config.loader import load_model
    from pneu_sim.model.hand import IntendedMotion

    parser = argparse.ArgumentParser(prog="python -m pneu_sim.sim_board", description=__doc__.split("\n\n")[0])
    parser.add_argument("--role", choices=("master", "slave"), required=True)
    parser.add_argument("--env", default="stiff", help="slave's environment: free, soft, stiff")
    parser.add_argument("--fault", choices=("silent", "garbage"), default=None)
    parser.add_argument("--fault-after", type=float, default=None, metavar="S",
                        help="seconds after the start (default: on SIGUSR1)")
    parser.add_argument("--params-dir", default=None)
    args = parser.parse_args(argv)
    model = load_model(args.params_dir)
    if args.role == "slave" and args.env not in model.environments:
        raise ScenarioError("--env", f"unknown environment {args.env!r}")
    if args.role == "master":
        cyl = SimulatedCylinder(model.cylinder, model.valve, model.hand.start_m, hand=model.hand,
                                reference=IntendedMotion(model.hand), substeps=1)
    else:
        cyl = SimulatedCylinder(model.cylinder, model.valve, model.hand.start_m,
                                environment=model.environments[args.env], substeps=1)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    after = args.fault_after if args.fault_after is not None else 1e9
    with SimBoard(cyl, args.fault, after) as board:
        signal.signal(signal.SIGUSR1, lambda *_: board.inject())
        print(f"PORT {board.port}", flush=True)
        stop.wait()
    return 0


def main(argv: list[str] | None = None) -> None:
    from pneu_sim.base.cli import run_command

    sys.exit(run_command(command, argv))
