"""Stations follow the referee box and report what robots do, as the 2016 Gazebo setup did."""

from __future__ import annotations

from field_model import Team
from physics_sim import (
    BaseColor,
    CapColor,
    Grip,
    GripOutcome,
    GripperAction,
    GripResult,
    RingColor,
    RobotId,
    StationPoint,
    to_refbox_message,
)
from physics_sim.world import World
from tests.support.sim_harness import info, machine_msg, make_world, pose_in_front
from wireformat.msgs.llsf_msgs import MachineCommands_pb2, MachineInfo_pb2, OrderInfo_pb2

IN, OUT = StationPoint.CONVEYOR_INPUT, StationPoint.CONVEYOR_OUTPUT


def _messages(world: World) -> list[object]:
    return [to_refbox_message(r) for r in world.drain_refbox_reports()]


def _states(world: World) -> list[tuple[str, int]]:
    return [
        (m.machine_name, m.state)
        for m in _messages(world)
        if isinstance(m, MachineCommands_pb2.SetMachineState)
    ]


def _grip(world: World, rid: RobotId, action: GripperAction, point: StationPoint) -> GripResult:
    world.apply(rid, Grip(1, action, point))
    world.run(world.config.gripper.action_time + 0.05)
    (res,) = [o for o in world.drain_outputs() if isinstance(o, GripResult)]
    return res


def _teleport(world: World, rid: RobotId, machine: str, point: StationPoint) -> None:
    p = pose_in_front(world, machine, point)
    body = world.robot(rid).body
    body.position, body.angle = (p.x, p.y), p.yaw
    body.velocity, body.angular_velocity = (0, 0), 0


def _bs_prepared(side: int, color: int, state: str = "PROCESSING") -> MachineInfo_pb2.Machine:
    m = machine_msg("C-BS", state)
    m.instruction_bs.side = side  # type: ignore[assignment]
    m.instruction_bs.color = color  # type: ignore[assignment]
    return m


def test_base_station_dispenses_then_reports_delivered_and_retrieved() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    world.on_machine_info(info(_bs_prepared(2, 3)))  # OUTPUT, SILVER
    world.run(0.5)
    assert world.machines["C-BS"].contents[OUT] is None  # still dispensing (1 s)
    world.run(0.6)
    wp = world.machines["C-BS"].contents[OUT]
    assert wp is not None and wp.base is BaseColor.SILVER
    assert _states(world) == [("C-BS", MachineCommands_pb2.DELIVERED)]
    world.on_machine_info(info(_bs_prepared(2, 3, "READY-AT-OUTPUT")))
    _teleport(world, rid, "C-BS", OUT)
    assert _grip(world, rid, GripperAction.PICK, OUT).outcome is GripOutcome.SUCCEEDED
    assert _states(world) == [("C-BS", MachineCommands_pb2.RETRIEVED)]
    # Repeated MachineInfo with the same state does not dispense again.
    world.on_machine_info(info(_bs_prepared(2, 3, "WAIT-IDLE")))
    world.on_machine_info(info(_bs_prepared(2, 3, "WAIT-IDLE")))
    world.run(2.0)
    assert world.machines["C-BS"].contents[OUT] is None


def test_base_station_dispenses_at_the_input_side() -> None:
    world = make_world()
    world.on_machine_info(info(_bs_prepared(1, 1)))  # INPUT, RED
    world.run(1.1)
    wp = world.machines["C-BS"].contents[IN]
    assert wp is not None and wp.base is BaseColor.RED


def _hold(world: World, rid: RobotId, base: BaseColor, **kw: object) -> None:
    world.robot(rid).holding = world.new_workpiece(base, **kw)  # type: ignore[arg-type]


def test_ring_station_available_processing_delivered_with_ring() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    # Not prepared: a workpiece at the input is not reported (2016 simulation behaviour).
    _teleport(world, rid, "C-RS1", IN)
    _hold(world, rid, BaseColor.BLACK)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    assert _states(world) == []
    prepared = machine_msg("C-RS1", "PREPARED")
    prepared.instruction_rs.ring_color = int(RingColor.ORANGE)  # type: ignore[assignment]
    world.on_machine_info(info(prepared))
    assert _states(world) == [("C-RS1", MachineCommands_pb2.AVAILABLE)]
    assert world.machines["C-RS1"].contents[IN] is None  # on the conveyor, inside
    world.on_machine_info(info(machine_msg("C-RS1", "PROCESSED")))
    world.run(2.1)
    out = world.machines["C-RS1"].contents[OUT]
    assert out is not None and out.rings == [RingColor.ORANGE] and out.base is BaseColor.BLACK
    assert _states(world) == [("C-RS1", MachineCommands_pb2.DELIVERED)]


def test_slide_counts_bases_with_machine_add_base() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    _teleport(world, rid, "C-RS1", StationPoint.RING_SLIDE)
    for _ in range(2):
        _hold(world, rid, BaseColor.RED)
        assert _grip(world, rid, GripperAction.PLACE, StationPoint.RING_SLIDE).outcome is (
            GripOutcome.SUCCEEDED
        )
    msgs = _messages(world)
    assert [type(m).__name__ for m in msgs] == ["MachineAddBase", "MachineAddBase"]
    assert all(m.machine_name == "C-RS1" for m in msgs)  # type: ignore[attr-defined]
    assert world.machines["C-RS1"].slide_count == 2
    used = machine_msg("C-RS1", "PROCESSING")
    used.loaded_with = 0
    world.on_machine_info(info(used))
    assert world.machines["C-RS1"].slide_count == 0


def test_cap_station_retrieve_then_mount() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    cs = "C-CS2"  # black caps
    _teleport(world, rid, cs, StationPoint.SHELF_LEFT)
    assert _grip(world, rid, GripperAction.PICK, StationPoint.SHELF_LEFT).outcome is (
        GripOutcome.SUCCEEDED
    )
    carrier = world.robot(rid).holding
    assert carrier is not None and carrier.base is BaseColor.CLEAR and carrier.cap is CapColor.BLACK
    retrieve = machine_msg(cs, "PREPARED")
    retrieve.instruction_cs.operation = 1  # type: ignore[assignment]
    world.on_machine_info(info(retrieve))
    _teleport(world, rid, cs, IN)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    world.run(2.1)
    assert _states(world) == [
        (cs, MachineCommands_pb2.AVAILABLE),
        (cs, MachineCommands_pb2.DELIVERED),
    ]
    decapped = world.machines[cs].contents[OUT]
    assert decapped is not None and decapped.cap is None
    _teleport(world, rid, cs, OUT)
    assert _grip(world, rid, GripperAction.PICK, OUT).outcome is GripOutcome.SUCCEEDED
    assert _states(world) == [(cs, MachineCommands_pb2.RETRIEVED)]
    world.on_machine_info(info(machine_msg(cs, "IDLE")))
    mount = machine_msg(cs, "PREPARED")
    mount.instruction_cs.operation = 2  # type: ignore[assignment]
    world.on_machine_info(info(mount))
    _hold(world, rid, BaseColor.RED, rings=[RingColor.BLUE])
    _teleport(world, rid, cs, IN)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    world.run(2.1)
    product = world.machines[cs].contents[OUT]
    assert product is not None
    assert (product.base, product.rings, product.cap) == (
        BaseColor.RED,
        [RingColor.BLUE],
        CapColor.BLACK,
    )


def test_delivery_station_reports_the_product_by_colours() -> None:
    world = make_world()
    rid = world.add_robot(Team.MAGENTA, 1)
    ds = machine_msg("M-DS", "PREPARED")
    ds.instruction_ds.gate = 2
    world.on_machine_info(info(ds))
    _teleport(world, rid, "M-DS", IN)
    _hold(
        world, rid, BaseColor.SILVER, rings=[RingColor.BLUE, RingColor.YELLOW], cap=CapColor.BLACK
    )
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    world.run(2.1)
    msgs = _messages(world)
    assert isinstance(msgs[0], MachineCommands_pb2.SetMachineState)
    delivered = msgs[1]
    assert isinstance(delivered, OrderInfo_pb2.SetOrderDeliveredByColor)
    assert delivered.team_color == int(Team.MAGENTA)
    assert delivered.base_color == 3  # BASE_SILVER
    assert list(delivered.ring_colors) == [1, 4]  # BLUE, YELLOW bottom to top
    assert delivered.cap_color == 1  # BLACK
    assert delivered.IsInitialized()
    assert world.machines["M-DS"].contents[IN] is None


def test_broken_machine_loses_its_workpieces() -> None:
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    world.on_machine_info(info(machine_msg("C-CS1", "PREPARED")))
    _teleport(world, rid, "C-CS1", IN)
    _hold(world, rid, BaseColor.RED)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    world.on_machine_info(info(machine_msg("C-CS1", "BROKEN")))
    world.run(3.0)
    assert world.machines["C-CS1"].contents[OUT] is None
    assert _states(world) == [("C-CS1", MachineCommands_pb2.AVAILABLE)]


def test_machine_info_places_machines_from_pose_or_zone_and_sets_lamps() -> None:
    from field_model import Pose2D

    world = World()
    world.on_machine_info(
        info(
            machine_msg("C-BS", pose=Pose2D(5.0, 0.75, 1.5707963)),
            machine_msg("M-RS2", zone=10, lights={0: 1, 2: 2}),
        )
    )
    assert abs(world.machines["C-BS"].pose.yaw - 1.5707963) < 1e-6  # float32 on the wire
    rs = world.machines["M-RS2"]
    assert (rs.pose.x, rs.pose.y, rs.pose.yaw) == (5.0, 2.25, 0.0)
    assert [int(rs.lamps[k]) for k in sorted(rs.lamps)] == [1, 0, 2]  # RED on, GREEN blink


def _bs_delivered_step(changes: list[tuple[int, str, int]]) -> int:
    """Dispense with DOWN periods; ``changes``: (world step it arrives, state, steps late)."""
    world = make_world()
    todo = sorted(changes)
    while True:
        while todo and todo[0][0] == world.clock.steps:
            _, state, late = todo.pop(0)
            world.on_machine_info(info(_bs_prepared(2, 3, state)), late)
        world.step()
        if _states(world):
            return world.clock.steps


def test_late_state_changes_act_as_of_when_the_refbox_made_them() -> None:
    on_time = _bs_delivered_step([(0, "PROCESSING", 0), (20, "DOWN", 0), (45, "PROCESSING", 0)])
    late = _bs_delivered_step([(3, "PROCESSING", 3), (30, "DOWN", 10), (50, "PROCESSING", 5)])
    assert on_time == late == 60 + 25  # 1 s of dispensing, 25 steps down


def test_knocking_the_output_workpiece_off_counts_as_retrieved() -> None:
    # The workpiece left the machine (on the floor now): the refbox hears RETRIEVED, as when a
    # robot picks it, so the machine does not wait for it forever.
    world = make_world()
    rid = world.add_robot(Team.CYAN, 1)
    world.on_machine_info(info(_bs_prepared(2, 3)))
    world.run(1.1)
    assert _states(world) == [("C-BS", MachineCommands_pb2.DELIVERED)]
    world.on_machine_info(info(_bs_prepared(2, 3, "READY-AT-OUTPUT")))
    _teleport(world, rid, "C-BS", OUT)
    body = world.robot(rid).body
    body.position = (body.position.x, body.position.y + 0.045)  # beyond 2.5 cm, within 6 cm
    result = _grip(world, rid, GripperAction.PICK, OUT)
    assert result.outcome is GripOutcome.OUT_OF_TOLERANCE and result.workpiece_fell
    assert _states(world) == [("C-BS", MachineCommands_pb2.RETRIEVED)]


def test_a_product_put_on_a_busy_delivery_station_is_taken_when_it_is_done() -> None:
    """The referee box shows a delivery station IDLE at once (it declares PROCESSED at once) and
    takes the next prepare while the station still works on the product before; the next
    product put on its input then waits there and is taken when the station is free."""
    world = make_world()
    rid = world.add_robot(Team.MAGENTA, 1)
    ds = machine_msg("M-DS", "PREPARED")
    ds.instruction_ds.gate = 2
    world.on_machine_info(info(ds))
    _teleport(world, rid, "M-DS", IN)
    _hold(world, rid, BaseColor.RED, cap=CapColor.BLACK)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    world.on_machine_info(info(machine_msg("M-DS", "IDLE")))
    world.on_machine_info(info(ds))  # prepared again while the first product is inside
    _hold(world, rid, BaseColor.BLACK, cap=CapColor.GREY)
    assert _grip(world, rid, GripperAction.PLACE, IN).outcome is GripOutcome.SUCCEEDED
    assert world.machines["M-DS"].contents[IN] is not None  # waits at the input
    world.run(4.5)
    delivered = [
        m for m in _messages(world) if isinstance(m, OrderInfo_pb2.SetOrderDeliveredByColor)
    ]
    assert [d.base_color for d in delivered] == [1, 2]  # RED, then BLACK
    assert world.machines["M-DS"].contents[IN] is None
