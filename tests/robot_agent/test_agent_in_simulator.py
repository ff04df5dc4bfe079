"""The executive, the plan library and the low level together on the simulator, in lockstep
and without sockets: the robot finds a machine with its own sensors, explores it, and picks
up a workpiece. Only the skills that talk to the referee box or the camera are fakes."""

from __future__ import annotations

import math
from collections.abc import Hashable

import numpy as np

from field_model import MachineState, Pose2D, StationPoint, Team, zone_center
from field_model.products import BaseColor
from robot_agent.executive import (
    Executive,
    Intention,
    SkillTable,
    Status,
    fact,
)
from robot_agent.plans import RobotTask, TaskKind, plan_library, task_goal
from robot_agent.shell.link_skills import Done  # the link layer's skills succeed at once here
from robot_agent.skills.gripper import GripOutcome, GripResult
from robot_agent.skills.low_level import LowLevel
from robot_agent.skills.machine_map import TagSighting
from robot_agent.skills.scan import LaserScan
from robot_agent.vocabulary import MACHINE_STATE, RUNNING, GripAction
from tests.support.synthetic_scans import F16


class SimulatedAgent:
    """One robot: world (physics_sim) <-> low level <-> executive, ticked per sensor frame."""

    def __init__(self, seed: int) -> None:
        from physics_sim import SimConfig, World

        rng = np.random.default_rng(seed)
        self.world = World(SimConfig(seed=seed))
        self.poses = {
            n: Pose2D(*zone_center(z), float(rng.uniform(-math.pi, math.pi)))
            for n, z in F16.items()
        }
        for name, pose in self.poses.items():
            self.world.place_machine(name, pose)
        self.rid = self.world.add_robot(Team.CYAN, 1)
        self.low = LowLevel(Team.CYAN, reach=self.world.config.gripper.reach)
        table = self.low.bind(SkillTable())
        self.observations: list[tuple[Hashable, ...]] = []
        self.prepared: list[tuple[Hashable, ...]] = []
        table.bind("classify_light", lambda args, now: Done(("GREEN", "ON")))
        table.bind("report_observation", self._report)
        table.bind("prepare_machine", self._prepare)
        self.executive = Executive(plan_library(), table)
        self.low.define_knowledge(self.executive.database)
        self.executive.database.add(fact(RUNNING))
        self._pose = Pose2D(0.0, 0.0, 0.0)

    def _report(self, args: tuple[Hashable, ...], now: float) -> Done:
        self.observations.append(args)
        return Done()

    def _prepare(self, args: tuple[Hashable, ...], now: float) -> Done:
        """The referee box: a prepared base station has the base at its output at once."""
        self.prepared.append(args)
        ready = MachineState.READY_AT_OUTPUT.value
        self.executive.database.add(fact(MACHINE_STATE, args[0], ready))
        return Done()

    def run(self, task: RobotTask, limit: float = 240.0) -> Intention:
        from physics_sim.commands import Drive, Grip, GripperAction
        from physics_sim.frames import GripResult as SimGripResult
        from physics_sim.frames import SensorFrame

        world, low, ex = self.world, self.low, self.executive
        lid = world.config.lidar
        intention = ex.post(task_goal(task))
        end = world.time + limit
        while ex.intentions and world.time < end:
            world.step()
            results = []
            frames = []
            for out in world.drain_outputs():
                if isinstance(out, SimGripResult):
                    results.append(
                        GripResult(
                            out.seq,
                            GripOutcome(int(out.outcome)),
                            out.workpiece_fell,
                            None if out.holding is None else out.holding.id,
                        )
                    )
                elif isinstance(out, SensorFrame):
                    frames.append(out)
            for out in frames:
                scan = None
                if out.ranges is not None:
                    scan = LaserScan(
                        out.ranges.astype(np.float64), lid.angle_min, lid.angle_increment
                    )
                tags = None
                if out.tags:
                    tags = [TagSighting(t.tag_id, t.x, t.y, t.yaw) for t in out.tags]
                holding = None if out.holding is None else out.holding.id
                low.perceive(out.time_ns / 1e9, out.localisation, scan, tags, holding, results)
                results = []
                low.update_facts(ex.database)
                ex.tick(out.time_ns / 1e9)
                d = low.drive
                world.apply(self.rid, Drive(d.vx, d.vy, d.omega))
                for g in low.grip_commands():
                    action = (
                        GripperAction.PICK if g.action is GripAction.PICK else GripperAction.PLACE
                    )
                    world.apply(self.rid, Grip(g.seq, action, g.point, g.machine))
        return intention


def test_the_agent_finds_a_machine_it_never_saw_and_explores_it() -> None:
    agent = SimulatedAgent(seed=1)
    done = agent.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-RS1", zone=F16["C-RS1"]))
    assert done.status is Status.SUCCESS, done.outcome
    assert done.outcome is not None and done.outcome.result == ("C-RS1", 3, ("GREEN", "ON"))
    assert agent.observations == [("C-RS1", 3, ("GREEN", "ON"))]
    seen = agent.low.machines.pose("C-RS1")
    truth = agent.poses["C-RS1"]
    assert seen is not None and math.hypot(seen.x - truth.x, seen.y - truth.y) < 0.1


def test_the_agent_fetches_a_base_from_the_base_station() -> None:
    agent = SimulatedAgent(seed=2)
    explored = agent.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-BS", zone=F16["C-BS"]))
    assert explored.status is Status.SUCCESS, explored.outcome
    base = agent.world.new_workpiece(BaseColor.RED)
    agent.world.put_workpiece("C-BS", StationPoint.CONVEYOR_OUTPUT, base)
    task = RobotTask(2, TaskKind.GET_WORKPIECE, machine="C-BS", base_color=BaseColor.RED)
    done = agent.run(task)
    assert done.status is Status.SUCCESS, done.outcome
    assert done.outcome is not None and done.outcome.result == base.id
    assert agent.world.robot(agent.rid).holding is not None


def test_the_agent_takes_a_cap_carrier_from_the_shelf_and_puts_it_on_the_input() -> None:
    from field_model.products import CapColor

    agent = SimulatedAgent(seed=2)
    explored = agent.run(RobotTask(1, TaskKind.EXPLORE_MACHINE, machine="C-CS2", zone=F16["C-CS2"]))
    assert explored.status is Status.SUCCESS, explored.outcome
    task = RobotTask(2, TaskKind.PREPARE_CAP, machine="C-CS2", cap_color=CapColor.BLACK)
    done = agent.run(task)
    assert done.status is Status.SUCCESS, done.outcome
    held = agent.world.robot(agent.rid).holding
    assert held is None  # the carrier went onto the conveyor
    assert agent.prepared == [("C-CS2", ("CS", "RETRIEVE_CAP"))]
