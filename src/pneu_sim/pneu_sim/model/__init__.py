"""The physics: parameters, cylinder, valve and its equilibria, hoses, friction, leakage, valve dynamics, the
integration kernel, hand, environment, the rig.
"""
