"""``python -m pneu_sim.sim_board``: a simulated serial analog I/O board on a pseudo-terminal (hardware in the
loop, in software) (:mod:`pneu_sim.drivers.sim_board`).
"""
from pneu_sim.drivers.sim_board import main

if __name__ == "__main__":
    main()
