"""Independent pieces on a pool or one after another: the same pieces concatenated as one call gives."""
from __future__ import annotations

import pytest

from pneu_sim.base.errors import ScenarioError
from pneu_sim.base.parallel import Serial, default_jobs, executor
from pneu_sim.studies import rig_study as R


def _square(x: int) -> int:
    return x * x


def _fail() -> None:
    raise ZeroDivisionError("piece failed")


@pytest.mark.parametrize("jobs", [1, 2])
def test_pool_and_serial_give_the_same_results_and_errors(jobs: int) -> None:
    with executor(jobs) as pool:
        assert [pool.submit(_square, i).result() for i in range(5)] == [0, 1, 4, 9, 16]
        with pytest.raises(ZeroDivisionError, match="piece failed"):
            pool.submit(_fail).result()
    assert isinstance(executor(1), Serial)


def test_jobs_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PNEU_JOBS", "3")
    assert default_jobs() == 3
    monkeypatch.setenv("PNEU_JOBS", "0")
    with pytest.raises(ScenarioError, match="PNEU_JOBS"):
        default_jobs()
    with pytest.raises(ValueError):
        executor(0)


def test_study_pieces_concatenate_to_one_call_of_each_function(model) -> None:
    """The split of rig_study.STUDY_PARTS: every piece's keyword reorders back to the functions' defaults."""
    import inspect

    for _key, fn, kw in R.STUDY_PARTS:
        for name, value in kw.items():
            default = inspect.signature(getattr(R, fn)).parameters[name].default
            assert value[0] in default, (fn, name)
    for key, order in R._ORDER.items():
        fn = next(f for k, f, _ in R.STUDY_PARTS if k == key)
        arg = "hoses" if key in ("force_gain_boundary", "valve") else "environments"
        assert tuple(order) == tuple(inspect.signature(getattr(R, fn)).parameters[arg].default), key
        pieces = [kw[arg][0] for k, _f, kw in R.STUDY_PARTS if k == key]
        assert sorted(pieces, key=order.index) == list(order), key
