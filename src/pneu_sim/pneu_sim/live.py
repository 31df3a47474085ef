"""``python -m pneu_sim.live``: live view in Foxglove: the contract's topics over the Foxglove WebSocket protocol
(:mod:`pneu_sim.tools.live`).
"""
from pneu_sim.tools.live import main

if __name__ == "__main__":
    main()
