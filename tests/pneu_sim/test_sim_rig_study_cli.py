"""``python -m pneu_sim.rig_study`` as a user meets it: tables in human mode, the JSON with --json or --out,
the figures with --plot, a bad output path refused before two minutes of work."""
from __future__ import annotations

import pytest

from pneu_sim.studies import rig_study


def _res() -> dict:
    sc = {"verdict": "stable", "contact_force_mean_N": 9.87, "contact_force_rms_N": 0.123}
    return {"boundary": [{"environment": "stiff", "hose_m": 5.0, "friction": 1.0, "largest_stable_s": 0.2,
                          "largest_stable_linear_s": None}],
            "controllers": [{"environment": "soft", "hose_m": 0.0, "delay_s": 0.1, "architecture": "tdpa",
                             "scenario": sc, "contact": {"observed": "stable"}}],
            "summary": {"4ch": {"cells": 4, "stable": 3, "task_done": 2}, "tdpa": {"cells": 4, "stable": 4,
                                                                                     "task_done": 4}},
            "elapsed_s": 123.4}


def test_tables_show_the_boundary_the_controllers_and_the_summary() -> None:
    text = rig_study.tables(_res())
    assert "stiff       5       x1       0.2       -" in text  # no linear boundary: unstable at 0 s
    assert "soft        0     0.1 tdpa  stable       stable                  9.9          0.12" in text
    assert "4ch 3 of 4 cells (task done in 2), tdpa 4 of 4 cells (task done in 4)" in text


@pytest.mark.parametrize("argv, needle", [
    (["--out", "/nonexistent/dir/r.json"], "--out"),
    (["--out", "results.txt"], "--out"),
    (["--plot", "/nonexistent/dir/figs"], "--plot"),
])
def test_a_bad_output_is_refused_before_the_study(argv, needle, capsys) -> None:
    with pytest.raises(SystemExit) as e:
        rig_study.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
