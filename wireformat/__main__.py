"""``python -m wireformat``: the wire command line (same as ``rcll wire``)."""

from wireformat.cli import main

main()
