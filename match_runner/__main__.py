"""``python -m match_runner sim ...`` / ``match ...`` / ``sweep ...``."""

from match_runner.cli import main

if __name__ == "__main__":  # the sweep's worker processes import this module again
    main()
