"""``python -m refbox_emulator``: run the referee-box emulator."""

from refbox_emulator.cli import main

main()
