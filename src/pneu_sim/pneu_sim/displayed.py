"""``python -m pneu_sim.displayed``: displayed impedance in contact: the stiffness and damping the operator
feels, against the environment's (:mod:`pneu_sim.studies.displayed`).
"""
from pneu_sim.studies.displayed import main

if __name__ == "__main__":
    main()
