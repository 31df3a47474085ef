"""A user-space IP relay between two interfaces, with a known delay, jitter and loss (``tc netem`` is not in
this kernel).  Test infrastructure, run as root in the middle network namespace of ``netns.relayed_hosts``.

    python relay.py --a IFACE_A --b IFACE_B --delay-ms 20 --jitter-ms 2 --drop-every 100 --seed 1 --summary F

The namespace does not forward IP itself (``net.ipv4.ip_forward=0``): each IPv4 packet that arrives on one
interface for another host is read with an ``AF_PACKET`` socket, held for ``delay + U(-jitter, +jitter)``
(in order: a packet never overtakes the one before it, as on a real link, so a delay is
``max(its draw, the previous packet's departure)``; with ``--wave-ms`` the jitter is instead
``jitter sin(2 pi t / wave)``, slow enough never to reorder, so the delays' distribution is known exactly),
and sent on with a raw socket, addresses untouched.
A UDP packet's checksum is cleared (0: none, allowed over IPv4): the sender's veth left it to an offload
that the re-sent packet does not get.  Every ``--drop-every``-th packet of a direction is dropped (a known
1 % at 100).  On SIGTERM it writes to ``--summary`` per direction: packets forwarded and dropped, and the
delays it applied (mean, std, min, max, ms).
"""
import argparse
import heapq
import json
import math
import os
import random
import select
import signal
import socket
import struct
import threading
import time

ETH_P_IP = 0x0800
PACKET_HOST = 0


def local_addresses(iface: str) -> set[bytes]:
    import fcntl

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        got = fcntl.ioctl(s.fileno(), 0x8915, struct.pack("256s", iface.encode()[:15]))  # SIOCGIFADDR
        return {got[20:24]}
    finally:
        s.close()


class Direction:
    def __init__(self, name: str, iface: str, delay_s: float, jitter_s: float, drop_every: int, rng, mine: set,
                 wave_s: float = 0.0):
        self.name, self.delay_s, self.jitter_s, self.drop_every, self.rng, self.mine = (
            name, delay_s, jitter_s, drop_every, rng, mine)
        self.wave_s, self.t0 = wave_s, time.monotonic()
        self.rx = socket.socket(socket.AF_PACKET, socket.SOCK_DGRAM, socket.htons(ETH_P_IP))
        self.rx.bind((iface, ETH_P_IP))
        self.rx.setblocking(False)
        self.tx = socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW)
        self.queue: list = []
        self.count = self.forwarded = self.dropped = 0
        self.applied: list[float] = []
        self.last_out = 0.0

    def pump(self, stop: threading.Event) -> None:
        while not stop.is_set():
            now = time.monotonic()
            wait = 0.05 if not self.queue else max(0.0, self.queue[0][0] - now)
            ready, _, _ = select.select([self.rx], [], [], wait)
            if ready:
                self._read()
            now = time.monotonic()
            while self.queue and self.queue[0][0] <= now:
                due, _n, pkt, dst, t_in = heapq.heappop(self.queue)
                try:
                    self.tx.sendto(pkt, (dst, 0))
                    self.forwarded += 1
                    self.applied.append(time.monotonic() - t_in)
                except OSError:
                    pass

    def _read(self) -> None:
        while True:
            try:
                pkt, addr = self.rx.recvfrom(65535)
            except BlockingIOError:
                return
            if addr[2] != PACKET_HOST or len(pkt) < 20 or pkt[16:20] in self.mine:
                continue  # outgoing, or for this namespace itself
            self.count += 1
            if self.drop_every and self.count % self.drop_every == 0:
                self.dropped += 1
                continue
            if pkt[9] == socket.IPPROTO_UDP:
                # a local sender's veth leaves the UDP checksum to an offload that a re-sent packet does not
                # get: 0, "no checksum" (allowed for UDP over IPv4)
                at = 4 * (pkt[0] & 0x0F) + 6
                pkt = pkt[:at] + b"\x00\x00" + pkt[at + 2:]
            t_in = time.monotonic()
            if self.wave_s > 0:  # a delay that varies slowly (never reorders): delay + jitter sin(2 pi t / wave)
                extra = self.jitter_s * math.sin(2 * math.pi * (t_in - self.t0) / self.wave_s)
            else:
                extra = self.rng.uniform(-self.jitter_s, self.jitter_s)
            due = max(t_in + self.delay_s + extra, self.last_out)
            self.last_out = due
            heapq.heappush(self.queue, (due, self.count, pkt, socket.inet_ntoa(pkt[16:20]), t_in))

    def summary(self) -> dict:
        import statistics

        d = [1e3 * x for x in self.applied]
        return {"forwarded": self.forwarded, "dropped": self.dropped, "seen": self.count,
                "delay_mean_ms": statistics.fmean(d) if d else None,
                "delay_std_ms": statistics.pstdev(d) if len(d) > 1 else None,
                "delay_min_ms": min(d) if d else None, "delay_max_ms": max(d) if d else None}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--a", required=True)
    p.add_argument("--b", required=True)
    p.add_argument("--delay-ms", type=float, default=20.0)
    p.add_argument("--jitter-ms", type=float, default=2.0)
    p.add_argument("--drop-every", type=int, default=100)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--wave-ms", type=float, default=0.0,
                   help="the jitter as a sine of this period instead of uniform draws (0: uniform, in order)")
    p.add_argument("--summary", required=True)
    args = p.parse_args()
    mine = local_addresses(args.a) | local_addresses(args.b)
    rng = random.Random(args.seed)
    dirs = [Direction(f"{a}->{b}", a, args.delay_ms / 1e3, args.jitter_ms / 1e3, args.drop_every,
                      random.Random(rng.random()), mine, args.wave_ms / 1e3) for a, b in ((args.a, args.b),
                                                                                             (args.b, args.a))]
    try:  # a relay late because the machine is busy would add its own jitter to the link's
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
    except (PermissionError, OSError):
        pass
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    threads = [threading.Thread(target=d.pump, args=(stop,), daemon=True) for d in dirs]
    for t in threads:
        t.start()
    print("relaying", flush=True)
    while not stop.is_set():
        stop.wait(0.1)
    for t in threads:
        t.join(2.0)
    with open(args.summary, "w") as fh:
        json.dump({d.name: d.summary() for d in dirs}, fh)


if __name__ == "__main__":
    main()
