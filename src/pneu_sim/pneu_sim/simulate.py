"""``python -m pneu_sim.simulate``: in-process simulator: master, channel and slave stepped deterministically
(:mod:`pneu_sim.studies.simulate`).
"""
from pneu_sim.studies.simulate import main

if __name__ == "__main__":
    main()
