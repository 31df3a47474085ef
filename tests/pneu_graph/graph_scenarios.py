"""Scenarios the graph tests run (imported by conftest and the tests)."""
SCENARIOS = [("stiff", "0"), ("stiff", "0.1"), ("soft", "0"), ("soft", "0.1")]
