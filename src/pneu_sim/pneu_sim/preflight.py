"""``python -m pneu_sim.preflight``: pre-flight: measures the link between the two hosts at 500 Hz with the
nodes' QoS, and answers go or no-go (:mod:`pneu_sim.tools.preflight`).
"""
from pneu_sim.tools.preflight import main

if __name__ == "__main__":
    main()
