"""The plumbing every layer uses: command-line runner, domain errors, the numba switch, work on all cores,
Brent's method.
"""
