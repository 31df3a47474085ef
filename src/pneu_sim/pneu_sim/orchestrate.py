"""``python -m pneu_sim.orchestrate``: orchestrator: runs a scenario on the node graph, in real time, and records
it (:mod:`pneu_sim.tools.orchestrate`).
"""
from pneu_sim.tools.orchestrate import main

if __name__ == "__main__":
    main()
