"""``python -m pneu_sim.analyze``: analyse a recorded run: the metrics of :mod:`pneu_sim.analysis.metrics` and
the paper-style figure (:mod:`pneu_sim.tools.analyze`).
"""
from pneu_sim.tools.analyze import main

if __name__ == "__main__":
    main()
