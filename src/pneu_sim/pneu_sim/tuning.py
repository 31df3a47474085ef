"""``python -m pneu_sim.tuning``: tuning the passivity controllers on a named tuning set, judging them on a held-
out set (:mod:`pneu_sim.studies.tuning`).
"""
from pneu_sim.studies.tuning import main

if __name__ == "__main__":
    main()
