"""Configuration: the scenario table (what a run asks for), the registries of control laws and plants, the
model loaded from the parameter files, and the nodes' parameters generated from them.

It sits below the control laws and the drivers (they are built from it), above the physical model (it loads
it): so a scenario is read and checked once, in one place, and every later layer only uses it.
"""
