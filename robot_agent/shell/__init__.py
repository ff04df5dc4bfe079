"""The robot agent as a process: a thin asyncio shell around the I/O-free executive.

``AgentCore`` (``core.py``) is the agent's decision side, fed messages and the simulator's time
and returning what to send; ``AgentService`` (``service.py``) owns the sockets: the simulator's
robot link, the team link to the teamserver, and the referee box's public and team channels.
See docs/robot-agent.md.
"""
