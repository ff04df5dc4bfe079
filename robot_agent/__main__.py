"""``python -m robot_agent``: one robot's agent (see ``robot_agent.cli``)."""

from robot_agent.cli import main

main()
