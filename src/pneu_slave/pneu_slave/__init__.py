"""Slave node: the patient's side (controller + simulated cylinder and environment, or hardware driver)."""
