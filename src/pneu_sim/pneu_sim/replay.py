"""``python -m pneu_sim.replay``: replay a bag on the middleware with its recorded timing, like ``ros2 bag play``
(:mod:`pneu_sim.tools.replay`).
"""
from pneu_sim.tools.replay import main

if __name__ == "__main__":
    main()
