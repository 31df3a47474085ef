"""Signs of the 4-channel law, in free motion and in contact."""
from __future__ import annotations

import pytest

from pneu_sim.config.loader import GainSet
from pneu_sim.control.four_channel import PRESETS, FourChannelGains, master_command, slave_command
from pneu_sim.model.params import InvalidField

SIM = GainSet(800.0, 4.0)
KF = 10.0


@pytest.fixture()
def g() -> FourChannelGains:
    return FourChannelGains.preset("4ch", SIM, 10.0, KF)


def test_paper_gains(g: FourChannelGains) -> None:
    assert (g.c1, g.cs, g.cm, g.c4) == (800.0, 800.0, 800.0, -800.0)
    assert g.c2 == g.c3 == 4.0
    assert g.c5 == g.c6 == pytest.approx(4.0 - 1.0 / KF)
    lit = FourChannelGains.preset("4ch-literal", SIM, 10.0, KF)
    assert lit.c5 == lit.c6 == 3.0


def test_free_motion_master_ahead(g: FourChannelGains) -> None:
    # master 1 mm ahead of the slave, no forces: slave is pushed forward, master pulled back
    assert slave_command(g, 0.050, 0.0, 0.051, 0.0) == pytest.approx(0.8)
    assert master_command(g, 0.051, 0.0, 0.050, 0.0) == pytest.approx(-0.8)


def test_free_motion_operator_push_moves_both_forward(g: FourChannelGains) -> None:
    assert master_command(g, 0.05, 1.0, 0.05, 0.0) > 0.0   # local force loop assists the operator
    assert slave_command(g, 0.05, 0.0, 0.05, 1.0) > 0.0    # force feed-forward drives the slave


def test_contact_force_resists_operator(g: FourChannelGains) -> None:
    # slave pushing on the environment with 5 N: master is pushed back, slave backs off
    assert master_command(g, 0.075, 0.0, 0.075, 5.0) < 0.0
    assert slave_command(g, 0.075, 5.0, 0.075, 0.0) < 0.0
    # transparent balance: equal forces cancel (up to 1/K_F) on the master
    assert master_command(g, 0.075, 5.0, 0.075, 5.0) == pytest.approx(-5.0 / KF)


def test_saturation(g: FourChannelGains) -> None:
    assert slave_command(g, 0.0, 0.0, 0.1, 0.0) == 10.0
    assert master_command(g, 0.1, 0.0, 0.0, 0.0) == -10.0


@pytest.mark.parametrize("arch", PRESETS)
def test_presets_exist(arch: str) -> None:
    g = FourChannelGains.preset(arch, SIM, 10.0, KF)
    assert g.c1 == 800.0 and g.cs == 800.0  # the slave always tracks the master


def test_peb_has_no_force_channel() -> None:
    g = FourChannelGains.preset("peb", SIM, 10.0, KF)
    assert master_command(g, 0.05, 3.0, 0.05, 7.0) == 0.0


def test_unknown_architecture() -> None:
    with pytest.raises(InvalidField):
        FourChannelGains.preset("3ch", SIM, 10.0, KF)
