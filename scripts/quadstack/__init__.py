"""quadstack orchestration tools: start the node graph, record it to MCAP, replay it in Rerun.

Importable with ``scripts/`` on sys.path (the orchestrator, tests and benchmarks do that).
"""
