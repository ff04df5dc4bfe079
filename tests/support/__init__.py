"""What tests and benchmarks share: harnesses that start a service or a game (``refbox_harness``,
``netgame``, ``sim_harness``, ``shell_harness``, ``netmatch``), stand-ins for a process
(``refbox_standin``, ``scripted_agent``, ``silent_agent``, ``fake_robot``, ``fake_skills``),
inputs (``hostile``, ``wire_strategies``, ``team_link_strategies``, ``wire_samples``,
``machine_sightings``, ``synthetic_scans``, ``sweep_rows``), free ports (``netutil``,
``free_ports``), the timing bounds of a paced game (``timing``) and the Docker command line
(``docker_cli``). No test module is imported by another module: what two need lives here.
"""
