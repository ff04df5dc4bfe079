"""One robot's agent: the thesis's mid level (a procedural reasoning executive and its plan
library, ``robot_agent.executive`` and ``robot_agent.plans``) over its low level (skills on the
robot's own sensors, ``robot_agent.skills``). Light-signal recognition on camera images is
``robot_agent.vision``. Everything here is I/O-free but ``robot_agent.shell``, the thin asyncio
process around it (``python -m robot_agent``, docs/robot-agent.md).

This package never imports the simulator, the referee box or the teamserver: the agent knows
the field only from ``field_model`` and its own sensors.
"""
