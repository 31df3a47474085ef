"""The command-line tools that combine the rest: orchestrator, report, analysis of a bag, replay, live view,
valve fit and table.
"""
