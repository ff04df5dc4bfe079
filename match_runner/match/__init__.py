"""A whole match on this machine: ``rcll sim`` (the referee-box emulator and the simulator as one
RCLL simulation environment, ``sim_env``) and ``rcll match`` (``match``: that environment plus one
teamserver per team and one robot agent per robot, refereed over TCP), its settings, its live
progress, whether each team hears its referee box, and the summary it leaves (points, the
thesis's criteria, the orders built and delivered)."""
