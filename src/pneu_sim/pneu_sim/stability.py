"""``python -m pneu_sim.stability``: stability of the delayed loop in contact: the sampled-data linear model, and
Eq. (14)/(16) (:mod:`pneu_sim.studies.stability`).
"""
from pneu_sim.studies.stability import main

if __name__ == "__main__":
    main()
