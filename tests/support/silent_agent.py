"""A test stand-in for a robot agent that starts and then never connects anywhere (a hung
robot program): the match runner must give up on it after its start timeout."""

from __future__ import annotations

import signal
import sys
import time


def main() -> None:
    signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
    while True:
        time.sleep(1)


if __name__ == "__main__":
    main()
