"""Every registered control law and plant behind its interface: built by name, run through the supervisor's
modes, its samples written and read back by its layout, its record and linear model there.

A law added to ``config.registry.ARCHITECTURES`` (or a plant to ``PLANTS``) is covered here without a line more.
"""
from __future__ import annotations

import math

import pytest

from pneu_msgs_py import cdr
from pneu_msgs_py.msg import JointState
from pneu_sim.config.registry import ARCHITECTURES, PLANTS
from pneu_sim.config.scenario import Scenario
from pneu_sim.control.four_channel import FourChannelGains
from pneu_sim.control.law import ControlLaw, Remote, build_law, law_class, linear_name
from pneu_sim.control.safety import remote_from_joint_state, supervisor_for
from pneu_sim.drivers.plants import Plant, plant_for
from pneu_sim.drivers.sides import sample_reader, sample_serializer

MS = 1_000_000
PERIOD = 2 * MS


@pytest.mark.parametrize("name", ARCHITECTURES.names)
def test_every_law_resolves_and_declares_its_interface(model, name) -> None:
    cls = law_class(name)
    assert issubclass(cls, ControlLaw)
    law = build_law(name, "slave", model, "exp")
    assert law.name == name and law.role == "slave" and law.saturation_V == model.valve.rated_input_V
    linear = law.linear()
    assert isinstance(linear, FourChannelGains)
    assert linear_name(name) == (name if cls.exact else cls.underlying)
    if not cls.exact:  # the law it runs underneath is a registered one with the same linear gains
        assert build_law(cls.underlying, "slave", model, "exp").linear() == linear
    record = law.record()
    assert set(record["controller"]) >= {"c1", "c2", "c3", "c4", "c5", "c6", "cm", "cs", "saturation_V"}
    entry = ARCHITECTURES[name]
    assert (entry.params is None) == (set(record) == {"controller"})
    assert len(law.outgoing()) == len(law.layout.values)


@pytest.mark.parametrize("name", ARCHITECTURES.names)
@pytest.mark.parametrize("role", ["master", "slave"])
def test_every_law_runs_the_modes_within_their_limits(model, name, role) -> None:
    """Running; the slave: a safe hold (a driver fault), a re-enable, its ramp back; the master: the slave's
    samples missing for 0.2 s (the fade out), then back (the fade in).  Every command finite and within the
    mode's limit (the hold's force limit on a holding slave, the valve's rated input otherwise)."""
    law = build_law(name, role, model, "exp")
    sup = supervisor_for(role, law, model.safety, model.cylinder.stroke_m, model.force_gain_N_per_V, 0)
    extras = (1.0,) * len(law.layout.values)
    t, y, visited = 0, 0.05, []
    steps = int(2 * (model.safety.resume_s + model.safety.fade_s) * 1e9 / PERIOD) + 400
    for k in range(steps):
        t += PERIOD
        remote = Remote(t, 0.052 + 0.002 * math.sin(k / 20), 0.01, 3.0, extras)
        if not (role == "master" and 200 <= k < 300):
            sup.accept(remote.position_m, remote.velocity_m_per_s, remote.force_N, t, t)
        if role == "slave" and k == 200:
            sup.fault(t, y, "driver: test")
        if role == "slave" and k == 300:
            assert sup.request_enable(t)
        u = sup.command(t, y, 2.0, remote, 0.005)
        limit = sup.hold_limit_V if (role == "slave" and sup.mode == "safe_hold") else law.saturation_V
        assert math.isfinite(u) and abs(u) <= limit + 1e-12, (k, sup.mode)
        if not visited or visited[-1] != sup.mode:
            visited.append(sup.mode)
    expected = ["running", "safe_hold", "resuming", "running"] if role == "slave" else \
        ["running", "remote_lost", "resuming", "running"]
    assert visited == expected
    assert set(sup.status_values()) >= {"mode", "mode_reason"}


@pytest.mark.parametrize("name", ARCHITECTURES.names)
def test_every_law_s_samples_go_over_the_wire_and_back(model, name) -> None:
    layout = build_law(name, "master", model, "exp").layout
    extras = tuple(0.25 * (i + 1) for i in range(len(layout.values)))
    sample = Remote(1_000_000_123, 0.04, -0.02, 1.5, extras)
    data = sample_serializer(layout, "master", "s1")(sample)
    assert sample_reader(layout, "master", "s1")(data) == sample
    msg = cdr.deserialize(data, JointState.ROS_TYPE)
    assert list(msg.name) == list(layout.names("master"))
    assert remote_from_joint_state(msg, "master", "s1", layout) == sample
    assert sample_reader(layout, "master", "s2")(data) is None  # another session: the general path decides


@pytest.mark.parametrize("name", PLANTS.names)
def test_every_plant_resolves_and_declares_its_interface(model, name) -> None:
    plant = plant_for(model, Scenario("stiff", 0.1, plant=name, hose_m=2.0))
    assert isinstance(plant, Plant)
    options = plant.cylinder_options("slave")
    assert options["lines"].p.length_m == 2.0 and options["period_s"] == model.period_ns / 1e9
    assert plant.velocity_noise_m_per_s(0.002) >= 0.0 and plant.io_delay_periods >= 0
    assert isinstance(plant.record(), dict)
    assert (name == "paper") == (plant.analytic and plant.velocity_noise_m_per_s(0.002) == 0.0)
