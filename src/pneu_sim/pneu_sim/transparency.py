"""``python -m pneu_sim.transparency``: transparency: the hybrid matrix H (Eq. 9), identified and predicted
(:mod:`pneu_sim.studies.transparency`).
"""
from pneu_sim.studies.transparency import main

if __name__ == "__main__":
    main()
