"""``python -m pneu_sim.host``: one host's part of a two-host run, the slave's (slave, channel, recorder, and
the coordination) or the master's (:mod:`pneu_sim.tools.host`).
"""
from pneu_sim.tools.host import main

if __name__ == "__main__":
    main()
