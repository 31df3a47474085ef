"""``python -m pneu_sim.report``: paper reproduction report: scenario table, transparency, stability, each claim
beside our figure (:mod:`pneu_sim.tools.report`).
"""
from pneu_sim.tools.report import main

if __name__ == "__main__":
    main()
