"""The in-process simulator and the experiments run on it: hybrid matrix, stability, the rig study, displayed
impedance, tuning.
"""
