"""``python -m pneu_sim.rig_study``: beyond the paper: the rig model against the paper's rig failure, the
stability boundary, and TDPA beside 4ch (:mod:`pneu_sim.studies.rig_study`).
"""
from pneu_sim.studies.rig_study import main

if __name__ == "__main__":
    main()
