"""Runs the framework's processes together and plays the referee: it only starts processes and
talks to them over the wire; it imports none of the process packages.

One subpackage per job:

* ``match``: ``rcll sim`` (the referee-box emulator and the simulator as one environment) and
  ``rcll match`` (a whole match with teamservers and robot agents), and what a match leaves
  (its summary, the criteria, the orders).
* ``sweep``: ``rcll sweep``, the thesis's experiment as many matches, and its report.
* ``drills``: ``rcll drill`` and ``rcll relay``, a match with one fault injected.
* ``flood``: ``rcll flood``, hostile input on every listening socket of every service.
* ``processes``: the child processes of a run and their ports (shared by all of the above).
* ``referee``: the runner's seat at the referee box's TCP port and what it reads there.

``cli`` gathers the commands for ``python -m match_runner``.
"""
