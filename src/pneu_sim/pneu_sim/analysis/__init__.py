"""What a run or a model means: metrics, a bag read back as a run, the stability classifier, the mechanism of an
oscillation, linear models, figures.
"""
