"""``python -m pneu_sim.valve_table``: write the stand-in characterization table ``(u, P, q)`` of the servovalve
(:mod:`pneu_sim.tools.valve_table`).
"""
from pneu_sim.tools.valve_table import main

if __name__ == "__main__":
    main()
