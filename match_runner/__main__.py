"""``python -m match_runner sim ...``."""

from match_runner.cli import main

main()
