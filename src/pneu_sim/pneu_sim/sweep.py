"""``python -m pneu_sim.sweep``: stability maps at scale: a sweep of held-contact runs on Dask
(:mod:`pneu_sim.studies.sweep`).
"""
from pneu_sim.studies.sweep import main

if __name__ == "__main__":
    main()
