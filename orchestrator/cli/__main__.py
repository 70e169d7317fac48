"""``python -m orchestrator.cli ARGS``: the same as ``vbi ARGS``."""

from orchestrator.cli.main import main

main()
