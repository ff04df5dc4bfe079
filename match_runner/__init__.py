"""Runs the framework's processes together: ``rcll sim`` starts the referee-box emulator and
the simulator as one RCLL simulation environment (and, later, whole matches with team-servers
and robot agents). It only starts processes and talks to them over the wire; it imports none
of the process packages.
"""
