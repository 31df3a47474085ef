"""Hardware-driver interface, and a driver for a serial analog I/O board.

Every side talks to its cylinder through :class:`CylinderDriver`:

* ``read(t_ns) -> Sensors``: position (m), velocity (m/s), force (N), the two
  chamber pressures (Pa), contact; raises :class:`DriverFault` when it cannot;
* ``write(u_V) -> float``: the valve input, returns the voltage applied;
* ``enable()`` / ``disable()``: valves live / valves at 0 V (null);
* ``advance(t0_ns, t1_ns)``: a simulated plant integrates; hardware does nothing
  (its time passes by itself);
* ``impacts``: count of impacts (simulation only; 0 on hardware).

:class:`pneu_sim.drivers.sim_plant.SimulatedCylinder` is the simulated implementation;
:class:`SerialBoardDriver` drives a board over a serial line with the protocol
below.  A driver fault puts the side in safe hold (:meth:`pneu_sim.drivers.sides.ControlSide.step`).

Line protocol (ASCII, one request and one reply per line, ``\\n`` ended, each
line closed by ``*HH``: two hex digits of the XOR of its bytes before ``*``)::

    host -> board                      board -> host
    R*HH                               S <seq> <y_m> <v_m/s> <f_N> <Pp_Pa> <Pn_Pa> <contact 0|1>*HH
    W <u_V>*HH                         OK <u_applied_V>*HH
    E <1|0>*HH                         OK <1|0>*HH          (enable / disable the valve amplifier)
    (anything it cannot parse)         ERR <text>*HH

The board saturates ``u`` to its rated input and must put the valves at 0 V
by itself if no ``W`` arrives for 50 ms (its own watchdog): a dead host or a
cut cable then leaves the valves at null.  ``seq`` increases by one per ``R``.
A reply longer than 256 bytes, or not whole within ``timeout_s``, is a fault;
so are non-finite values.  After a failed ``W`` nothing is retried: the
board's watchdog brings the valve to null within 50 ms.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

BOARD_WATCHDOG_S = 0.05
MAX_LINE = 256  # bytes: a longer reply is garbage


@dataclass(frozen=True)
class Sensors:
    """One sample of a cylinder's sensors.

    Attributes
    ----------
    stamp_ns : int
        Time the sample was taken, ns.
    position_m, velocity_m_per_s : float
        Rod position and velocity.
    force_N : float
        Force sensor: on the master the hand's force on the rod along +y
        (f_h); on the slave the rod's force on the environment along +y (f_e).
    pressure_p_Pa, pressure_n_Pa : float
        Chamber pressures, Pa absolute.
    contact : bool
        Slave touching the environment (always False on the master).
    """

    stamp_ns: int
    position_m: float
    velocity_m_per_s: float
    force_N: float
    pressure_p_Pa: float
    pressure_n_Pa: float
    contact: bool


class DriverFault(Exception):
    """The driver cannot read or command the hardware (timeout, garbage, board error)."""


class CylinderDriver(Protocol):
    impacts: int

    def read(self, t_ns: int) -> Sensors: ...

    def write(self, u_V: float) -> float: ...

    def enable(self) -> None: ...

    def disable(self) -> None: ...

    def advance(self, t0_ns: int, t1_ns: int) -> None: ...


def checksum(body: str) -> str:
    """Two hex digits: XOR of the bytes of ``body``."""
    x = 0
    for b in body.encode("ascii", "replace"):
        x ^= b
    return f"{x:02X}"


def frame(body: str) -> bytes:
    """``body*HH\\n`` as bytes."""
    return f"{body}*{checksum(body)}\n".encode("ascii")


def unframe(line: bytes) -> str:
    """The body of a received line; :class:`DriverFault` if it is not a well-formed, intact line."""
    try:
        text = line.decode("ascii")
    except UnicodeDecodeError:
        raise DriverFault("garbage: not ASCII") from None
    if not text.endswith("\n"):
        raise DriverFault("timeout: incomplete line")
    text = text.rstrip("\r\n")
    body, sep, cs = text.rpartition("*")
    if not sep or len(cs) != 2 or cs.upper() != checksum(body):
        raise DriverFault(f"garbage: bad checksum in {text[:40]!r}")
    return body


class SerialBoardDriver:
    """A cylinder behind a serial analog I/O board (protocol in the module notes).

    Parameters
    ----------
    port : str or serial.Serial
        Device (``/dev/ttyUSB0``, a pty) or an open port.
    timeout_s : float
        Longest wait for a reply, s; beyond it :class:`DriverFault` ("timeout").
    baudrate : int
    saturation_V : float
        Valve rated input (commands are clipped here too).
    """

    def __init__(self, port, timeout_s: float = 0.005, baudrate: int = 921600, saturation_V: float = 10.0) -> None:
        import serial

        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise ValueError("timeout_s must be > 0")
        self._port = port if not isinstance(port, str) else serial.Serial(port, baudrate, timeout=timeout_s)
        self._port.timeout = timeout_s
        self._timeout = timeout_s
        self._sat = saturation_V
        self._seq: int | None = None
        self.impacts = 0

    def _request(self, body: str) -> str:
        import serial

        timeout = self._port.timeout
        try:
            self._port.reset_input_buffer()
            self._port.write(frame(body))
            line = self._readline(timeout)
        except serial.SerialException as exc:
            raise DriverFault(f"port: {exc}") from None
        finally:
            self._port.timeout = timeout
        if not line.endswith(b"\n"):
            raise DriverFault(f"timeout: no whole reply to {body.split()[0]} within {timeout * 1e3:g} ms")
        reply = unframe(line)
        if reply.startswith("ERR"):
            raise DriverFault(f"board: {reply[3:].strip()}")
        return reply

    def _readline(self, timeout_s: float) -> bytes:
        """One reply line, or what came before the deadline (pyserial's timeout is per read, not per line)."""
        deadline = time.monotonic() + timeout_s
        buf = b""
        while not buf.endswith(b"\n") and len(buf) < MAX_LINE:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self._port.timeout = left
            chunk = self._port.read(max(1, min(MAX_LINE - len(buf), self._port.in_waiting or 1)))
            if not chunk:
                break
            buf += chunk
        return buf

    def read(self, t_ns: int) -> Sensors:
        parts = self._request("R").split()
        if len(parts) != 8 or parts[0] != "S":
            raise DriverFault(f"garbage: unexpected reply to R: {' '.join(parts)[:40]!r}")
        try:
            seq = int(parts[1])
            y, v, f, pp, pn = (float(x) for x in parts[2:7])
            contact = parts[7] == "1"
        except ValueError:
            raise DriverFault(f"garbage: unparsable sample {' '.join(parts)[:40]!r}") from None
        if not all(math.isfinite(x) for x in (y, v, f, pp, pn)):
            raise DriverFault("garbage: non-finite value in the sample")
        prev, self._seq = self._seq, seq  # resynchronize, so that one lost reply is one fault, not all
        if prev is not None and seq != prev + 1:
            raise DriverFault(f"board: sample sequence jumped from {prev} to {seq}")
        return Sensors(t_ns, y, v, f, pp, pn, contact)

    def write(self, u_V: float) -> float:
        u = float(u_V)
        u = 0.0 if not math.isfinite(u) else max(-self._sat, min(self._sat, u))
        parts = self._request(f"W {u:.6f}").split()
        if len(parts) != 2 or parts[0] != "OK":
            raise DriverFault(f"garbage: unexpected reply to W: {' '.join(parts)[:40]!r}")
        try:
            return float(parts[1])
        except ValueError:
            raise DriverFault("garbage: unparsable applied voltage") from None

    def enable(self) -> None:
        self._request("E 1")

    def disable(self) -> None:
        self._request("E 0")

    def advance(self, t0_ns: int, t1_ns: int) -> None:
        """Hardware: time passes by itself."""

    def warm_up(self, timeout_s: float = 1.0) -> None:
        """Check the board answers (one read, waiting up to ``timeout_s``)."""
        self._port.timeout = timeout_s
        try:
            self.read(time.time_ns())
        finally:
            self._port.timeout = self._timeout
        self._seq = None

    def close(self) -> None:
        self._port.close()
