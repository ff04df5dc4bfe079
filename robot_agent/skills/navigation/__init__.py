"""Way-point navigation: a global planner over what the robot knows (``grid``, ``planner``)
and a local obstacle-avoidance law on the lidar (``avoidance``), combined by ``navigator``."""
