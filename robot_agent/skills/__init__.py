"""The low level: I/O-free skills on the robot's own sensor data (lidar scans, tag sightings,
localisation), each usable and testable alone. Light-signal recognition lives in
``robot_agent.vision``."""
