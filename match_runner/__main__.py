"""``python -m match_runner sim ...`` / ``python -m match_runner match ...``."""

from match_runner.cli import main

main()
