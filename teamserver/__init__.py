"""The teamserver: the team's high level (thesis sections 4.2.2.3, 6.2, 6.5).

One asyncio service per team: the team's voice to the referee box, the fleet's planner and the
persistent memory of the match. The decision logic (knowledge base, schedulers, dispatcher,
referee-box bookkeeping) is I/O-free and driven by the game time; :mod:`teamserver.service` is
the thin asyncio shell around it. See docs/teamserver.md and docs/team-link.md.
"""
