"""Hardware-driver interface: the serial board driver against a simulated board on a pseudo-terminal."""
from __future__ import annotations

import time

import pytest

from pneu_sim.config.scenario import Scenario
from pneu_sim.drivers.driver import DriverFault, SerialBoardDriver, checksum, frame, unframe
from pneu_sim.drivers.sides import Remote, build_side, open_driver
from pneu_sim.drivers.sim_board import SimBoard
from pneu_sim.drivers.sim_plant import SimulatedCylinder

PERIOD_NS = 2_000_000


def _cyl(model, env="stiff"):
    return SimulatedCylinder(model.cylinder, model.valve, model.hand.start_m,
                             environment=model.environments[env], substeps=1)


def test_framing():
    assert frame("R") == b"R*52\n" and checksum("R") == "52"
    assert unframe(b"OK 1.5*" + checksum("OK 1.5").encode() + b"\n") == "OK 1.5"
    for bad, word in ((b"OK 1.5*00\n", "checksum"), (b"OK 1.5\n", "checksum"), (b"\xff\xfe*00\n", "ASCII"),
                      (b"OK 1.5*1", "incomplete")):
        with pytest.raises(DriverFault, match=word):
            unframe(bad)


def test_driver_reads_and_writes_the_board(model):
    with SimBoard(_cyl(model)) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.2)
        s = drv.read(0)
        assert s.position_m == pytest.approx(model.hand.start_m) and not s.contact
        assert drv.write(3.0) == pytest.approx(3.0)
        assert drv.write(25.0) == pytest.approx(model.valve.rated_input_V)  # saturated
        drv.disable()
        assert drv.write(3.0) == 0.0  # amplifier off: null
        drv.enable()
        assert drv.write(2.0) == pytest.approx(2.0)
        time.sleep(0.2)
        y0 = s.position_m
        assert drv.read(0).position_m > y0  # +2 V extends the rod, in real time
        drv.close()


def test_board_watchdog_puts_the_valve_at_null(model):
    with SimBoard(_cyl(model)) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.2)
        drv.write(4.0)
        time.sleep(0.1)  # no W for 100 ms > 50 ms
        drv.read(0)
        assert board.cyl.applied_V == 0.0
        drv.close()


def _loop(side, drv, ticks, fault_at=None, board=None):
    """The node's period, as its _tick runs it: fresh remote samples, side.step."""
    t0 = time.time_ns()
    for k in range(ticks):
        now = t0 + k * PERIOD_NS
        if fault_at is not None and k == fault_at:
            board.inject()
        side.receive(Remote(now, 0.04, 0.0, 0.0), now)
        side.step(drv, now, k * PERIOD_NS)
        time.sleep(PERIOD_NS / 1e9)
        if side.mode == "safe_hold":
            return k
    return None


@pytest.mark.parametrize("fault, word", [("silent", "timeout"), ("garbage", "garbage")])
def test_driver_fault_puts_the_slave_in_safe_hold(model, fault, word):
    with SimBoard(_cyl(model), fault=fault, fault_after_s=1e9) as board:
        # 0.2 s as the other board tests: a 10 ms deadline faulted a healthy board at period 11 while the
        # suite's other worker loaded the host (the fault must come from the board, not from the host)
        drv = SerialBoardDriver(board.port, timeout_s=0.2)
        _d, side = build_side(model, "slave", Scenario("stiff", 0.0, gains="exp"), driver=drv)
        assert _loop(side, drv, 50) is None and side.mode == "running"  # healthy board: teleoperation
        k = _loop(side, drv, 50, fault_at=0, board=board)
        assert k == 0, k  # the very period the board failed
        assert side.supervisor.state.reason.startswith(f"driver: {word}")
        drv.close()


def test_open_driver_refuses_a_bad_spec(tmp_path):
    from pneu_sim.base.errors import ScenarioError

    assert open_driver("sim") is None
    for spec in ("usb", "serial:", f"serial:{tmp_path / 'nope'}"):
        with pytest.raises(ScenarioError, match="driver"):
            open_driver(spec)


def test_one_lost_reply_is_one_fault_then_the_driver_works_again(model):
    with SimBoard(_cyl(model)) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.2)
        drv.read(0)
        board._seq += 3  # the board answered requests the host never saw
        with pytest.raises(DriverFault, match="sequence"):
            drv.read(0)
        drv.read(0)  # resynchronized
        drv.close()


def test_after_a_driver_fault_the_valve_is_at_null_and_re_enable_waits_for_a_healthy_driver(model):
    with SimBoard(_cyl(model), fault="garbage", fault_after_s=1e9) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.01)
        _d, side = build_side(model, "slave", Scenario("stiff", 0.0, gains="exp"), driver=drv)
        t = time.time_ns()
        side.receive(Remote(t, 0.04, 0.0, 0.0), t)
        side.step(drv, t, 0)
        drv.write(3.0)
        board.inject()
        s, applied = side.step(drv, t + PERIOD_NS, PERIOD_NS)
        assert s is None and side.mode == "safe_hold"
        assert board.cyl.applied_V == 0.0  # the 0 V write got through (only the replies are garbled)
        assert not side.supervisor.request_enable(t + 2 * PERIOD_NS)
        drv.close()


def test_non_finite_board_values_are_a_fault(model):
    import os

    with SimBoard(_cyl(model)) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.2)
        body = "S 1 nan 0 0 3e5 3e5 0"
        board._handle = lambda line, now: (os.write(board._master_fd, frame(body)), None)[1]
        with pytest.raises(DriverFault, match="non-finite"):
            drv.read(0)
        drv.close()


def test_a_dead_board_costs_its_timeout_once_per_retry_interval_not_every_period(model):
    from pneu_sim.drivers.sides import DRIVER_RETRY_S

    with SimBoard(_cyl(model), fault="silent", fault_after_s=1e9) as board:
        drv = SerialBoardDriver(board.port, timeout_s=0.02)
        _d, side = build_side(model, "slave", Scenario("stiff", 0.0), driver=drv)
        board.inject()
        blocked, t0 = 0, time.monotonic()
        while time.monotonic() - t0 < 0.5:
            a = time.monotonic()
            side.step(drv, time.time_ns(), 0)
            blocked += time.monotonic() - a > 0.01
        assert side.mode == "safe_hold"
        assert blocked <= 0.5 / DRIVER_RETRY_S + 1, blocked
        drv.close()
