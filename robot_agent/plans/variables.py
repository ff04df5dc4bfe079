"""The plan variables of the library (OpenPRS ``$MACHINE_ID`` and friends), typed."""

from __future__ import annotations

from collections.abc import Hashable

from field_model import Side, StationPoint
from robot_agent.executive import Var
from robot_agent.plans.task import RobotTask
from robot_agent.vocabulary import GripAction

TASK = Var[RobotTask]("TASK")
MACHINE = Var[str]("MACHINE")
SIDE = Var[Side]("SIDE")
POINT = Var[StationPoint]("POINT")
ACTION = Var[GripAction]("ACTION")
WAYPOINT = Var[str]("WAYPOINT")
RETRIES = Var[int]("RETRIES")
ZONE = Var[int]("ZONE")
SEEN = Var[str]("SEEN")
WORKPIECE = Var[Hashable]("WORKPIECE")
