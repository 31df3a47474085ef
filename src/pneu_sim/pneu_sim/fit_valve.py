"""``python -m pneu_sim.fit_valve``: fit Eq. (4) to a servovalve characterization table and write the parameter
file (:mod:`pneu_sim.tools.fit_valve`).
"""
from pneu_sim.tools.fit_valve import main

if __name__ == "__main__":
    main()
