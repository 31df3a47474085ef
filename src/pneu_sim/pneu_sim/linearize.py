"""``python -m pneu_sim.linearize``: tangent linearized model, Eq. (5)-(8), and its validation (paper Section
I-D) (:mod:`pneu_sim.analysis.linearize`).
"""
from pneu_sim.analysis.linearize import main

if __name__ == "__main__":
    main()
