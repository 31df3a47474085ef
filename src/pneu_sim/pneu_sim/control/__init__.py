"""The control laws (the 4-channel law, TDPA), the delay line and the fault behaviour (sample checks, watchdog,
safe hold).
"""
