"""The 4-channel law, TDPA, the delay line, fault behaviour (sample checks, watchdog, safe hold), the scenario
and the nodes' parameter map.
"""
