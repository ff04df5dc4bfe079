"""Generated protobuf modules, one sub-package per protobuf package (see protos/generate.py).

``wireformat.msgs.llsf_msgs`` holds the referee box's messages of tag 2016-1,
``wireformat.msgs.llsf_log_msgs`` its log message, ``wireformat.msgs.rcll_sim`` the simulator's
robot link and ``wireformat.msgs.rcll_team`` the team link (docs/team-link.md).
"""
