"""``python -m pneu_sim.generate``: write ``params/teleop.yaml`` and the docs' options table from the scenario
table (:mod:`pneu_sim.tools.generate`).
"""
from pneu_sim.tools.generate import main

if __name__ == "__main__":
    main()
