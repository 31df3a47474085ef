"""The cylinder behind one interface (simulated, serial board, simulated board) and one side of the teleoperator:
driver + half of the law.
"""
