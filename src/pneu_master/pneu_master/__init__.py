"""Master node: the operator's side of the teleoperator (controller + simulated cylinder or hardware driver)."""
