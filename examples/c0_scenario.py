"""A worked example: one cyan robot explores a machine and then makes and delivers a C0 product.

Played on fixture F16 (``refbox_emulator/fixtures/f16.yaml``) in the RCLL simulation
environment (``rcll sim --fixture ...``), with the referee driven over the referee box's TCP port.
The robot follows known poses: machine poses come from the referee box's full-detail MachineInfo
(the emulator publishes them), and the route runs along the zone borders, which F16 keeps free.

Exploration: look at C-BS from its output side, read the lit lamps from the camera image and the
machine's name and position from its tag, and report name, type string and zone.
Production (order 1 of F16: base BLACK, no rings, cap GREY, gate 2; the grey caps are at CS1):
1. take a capped base from C-CS1's shelf, prepare RETRIEVE_CAP, feed it; the CS keeps the cap;
2. take the decapped base from the output and throw it away;
3. prepare C-BS for a BLACK base at its output and take it;
4. prepare C-CS1 MOUNT_CAP, feed the base, take the capped product from the output;
5. prepare C-DS with gate 2 and put the product on its input: the simulator reports the delivery.

Every action the referee box can see (phase changes, reports, prepares, puts and takes) happens at
a planned time of a fixed schedule of simulated time, and the driving in between has to fit its
budget; so the game plays the same in real time, at any speed-up and in lockstep.
"""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from examples.robot_client import (
    LAMPS,
    ExampleRobot,
    Pose,
    RobotSettings,
    compose,
    invert,
    lamps_on,
)
from field_model import (
    Pose2D,
    StationPoint,
    approach_pose,
    machine_of_tag,
    tag_ids,
    tag_pose,
    to_world,
    zone_of,
)
from wireformat.msgs.llsf_msgs import (
    GameState_pb2,
    MachineInfo_pb2,
    MachineInstructions_pb2,
    ProductColor_pb2,
)
from wireformat.transport import Received, StreamClient

CORRIDOR_Y = 4.5  # zone border between rows 3 and 4: free of machines in F16
IN, OUT = StationPoint.CONVEYOR_INPUT, StationPoint.CONVEYOR_OUTPUT


@dataclass
class Referee:
    """The referee's TCP client: phases, and the full-detail MachineInfo with machine poses."""

    host: str
    port: int
    game_state: GameState_pb2.GameState | None = None
    machines: dict[str, MachineInfo_pb2.Machine] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._client = StreamClient(self.host, self.port, on_message=self._on_message)

    async def start(self) -> None:
        await self._client.start()
        await self._client.wait_connected(10)

    async def close(self) -> None:
        await self._client.close()

    def _on_message(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, GameState_pb2.GameState):
            self.game_state = msg
        elif isinstance(msg, MachineInfo_pb2.MachineInfo):
            for m in msg.machines:
                self.machines[m.name] = m

    def start_game(self) -> None:
        self._client.send(GameState_pb2.SetGameState(state=GameState_pb2.GameState.RUNNING))

    def phase(self, phase: int) -> None:
        self._client.send(GameState_pb2.SetGamePhase(phase=phase))  # type: ignore[arg-type]

    def pose(self, name: str) -> Pose2D:
        m = self.machines[name]
        return Pose2D(m.pose.x, m.pose.y, m.pose.ori)


class Schedule:
    """Planned times for actions: ``await schedule.step(budget)`` waits until the previous
    planned time plus ``budget`` (simulated seconds); a step that overran its budget raises."""

    def __init__(self, robot: ExampleRobot) -> None:
        self.robot = robot
        self.time = float(math.ceil(robot.sim_time + 1e-9))

    async def step(self, budget: float) -> None:
        self.time += budget
        late = self.robot.sim_time - self.time
        if late > 0:
            raise RuntimeError(f"a step overran its budget by {late:.2f} s (at t={self.time})")
        await self.robot.wait_until(self.time)


@dataclass
class Outcome:
    """What the robot saw and did, for the caller to check."""

    seen_lamps: set[str] = field(default_factory=set)
    world_lamps: dict[str, set[str]] = field(default_factory=dict)  # simulator truth, exploration
    reported: tuple[str, str, int] | None = None  # name, type string, zone
    delivered: bool = False
    log: list[str] = field(default_factory=list)


ROBOT_LEAD_STEPS = 6  # paced: the simulator's lead over the robot, 6 physics steps = 0.1 s
BACK_OFF = 0.15  # metres before the final pose where the face's tag is well in view


async def align(robot: ExampleRobot, name: str, point: StationPoint) -> None:
    """Fine positioning on the face's tag: localisation is a few centimetres off, the gripper
    wants less than 2.5 cm. From ``BACK_OFF`` before the station, where the robot is in the
    machine frame follows from the tag's measured pose; the error is driven out on odometry,
    then the last ``BACK_OFF`` straight ahead."""
    assert robot.welcome is not None
    origin = Pose2D(0.0, 0.0, 0.0)
    output_side = point is OUT
    tag_id = tag_ids(name)[1 if output_side else 0]
    tag = tag_pose(origin, output_side)  # in the machine frame
    wanted = approach_pose(origin, point, robot.welcome.gripper_reach, back=BACK_OFF)
    for _ in range(4):
        seen = await robot.tag_scan(tag_id)
        here = compose(Pose(tag.x, tag.y, tag.yaw), invert(seen))  # robot in the machine frame
        error = compose(invert(here), Pose(wanted.x, wanted.y, wanted.yaw))  # in the robot frame
        if math.hypot(error.x, error.y) < 0.005 and abs(error.yaw) < 0.008:
            break
        await robot.move_by(error.x, error.y, error.yaw)
    await robot.move_by(BACK_OFF, 0.0, 0.0)


async def _at(robot: ExampleRobot, name: str, point: StationPoint, referee: Referee) -> None:
    """Drive to a station point's approach pose along the corridor, then align on the tag."""
    assert robot.welcome is not None
    goal = approach_pose(referee.pose(name), point, robot.welcome.gripper_reach, back=BACK_OFF)
    here = robot.pose
    # to the corridor, along it to the target's column, then straight to the face: the approach
    # pose keeps the robot clear of the machine on that last stretch
    if abs(here.y - CORRIDOR_Y) > 0.05:
        await robot.drive_to(here.x, CORRIDOR_Y, here.yaw)
    await robot.drive_to(goal.x, CORRIDOR_Y, goal.yaw)
    await robot.drive_to(goal.x, goal.y, goal.yaw, tol=0.03, tol_yaw=0.03)
    await align(robot, name, point)


async def _wait_state(robot: ExampleRobot, machine: str, state: str, timeout: float = 60) -> None:
    def reached() -> bool:
        info = robot.machines
        return info is not None and any(
            m.name == machine and m.state == state for m in info.machines
        )

    await robot.wait_for(reached, timeout)


async def explore(robot: ExampleRobot, referee: Referee, out: Outcome, plan: Schedule) -> None:
    """Look at C-BS from its output side and report what was seen."""
    bs = referee.pose("C-BS")
    view = approach_pose(bs, OUT, 0.65)
    here = robot.pose
    await robot.drive_to(here.x, view.y, view.yaw)
    await robot.drive_to(view.x, view.y, view.yaw)
    await robot.wait_for(lambda: bool(robot.tags()), 5)
    await plan.step(20)
    snapshot = await robot.world_snapshot()
    out.world_lamps = {
        m.name: {LAMPS[spec.color] for spec in m.lights if spec.state == 1}
        for m in snapshot.machines
    }
    image = await robot.camera_image()
    out.seen_lamps = lamps_on(image)
    tag = min(robot.tags(), key=lambda t: math.hypot(t.x, t.y))
    found = machine_of_tag(tag.tag_id)
    assert found is not None, f"unknown tag {tag.tag_id}"
    name = found[0]
    p = robot.pose
    tag_x, tag_y = to_world(Pose2D(p.x, p.y, p.yaw), tag.x, tag.y)
    # the tag sits on the face, the machine's centre half a depth behind it
    cx, cy = tag_x - 0.175 * math.cos(p.yaw + tag.yaw), tag_y - 0.175 * math.sin(p.yaw + tag.yaw)
    zone = zone_of(cx, cy)
    assert zone is not None and robot.exploration is not None
    signal = next(
        s
        for s in robot.exploration.signals
        if {LAMPS[spec.color] for spec in s.lights if spec.state == 1} == out.seen_lamps
    )
    await plan.step(2)
    robot.report(name, signal.type, zone)
    out.reported = (name, signal.type, zone)
    out.log.append(f"t={robot.sim_time:.1f} reported {out.reported}")


async def produce_c0(robot: ExampleRobot, referee: Referee, out: Outcome, plan: Schedule) -> None:
    """Make BLACK base + GREY cap at C-CS1 and deliver it at C-DS through gate 2."""
    cs, ds, bs = "C-CS1", "C-DS", "C-BS"
    # 1. a capped base from the shelf into the CS, which retrieves the cap
    await _at(robot, cs, StationPoint.SHELF_LEFT, referee)
    await plan.step(60)
    assert (await robot.grip("PICK", StationPoint.SHELF_LEFT, cs)).outcome == 1
    await robot.move_by(-BACK_OFF, 0.0, 0.0)
    await align(robot, cs, IN)
    await plan.step(15)
    robot.prepare(cs, cs=MachineInstructions_pb2.RETRIEVE_CAP)
    await _wait_state(robot, cs, "PREPARED")
    await plan.step(4)
    assert (await robot.grip("PLACE", IN, cs)).outcome == 1
    out.log.append(f"t={robot.sim_time:.1f} fed {cs} for RETRIEVE_CAP")
    # 2. the decapped base out of the CS, thrown away on the corridor
    await _at(robot, cs, OUT, referee)
    await _wait_state(robot, cs, "READY-AT-OUTPUT")
    await plan.step(30)
    assert (await robot.grip("PICK", OUT, cs)).outcome == 1
    here = robot.pose
    await robot.drive_to(here.x, CORRIDOR_Y, here.yaw)
    await robot.grip("RELEASE")
    out.log.append(f"t={robot.sim_time:.1f} disposed of the decapped base")
    # 3. a black base from the BS output
    await _at(robot, bs, OUT, referee)
    await plan.step(60)
    robot.prepare(bs, bs=(MachineInstructions_pb2.OUTPUT, ProductColor_pb2.BASE_BLACK))
    await _wait_state(robot, bs, "READY-AT-OUTPUT")
    await plan.step(4)
    assert (await robot.grip("PICK", OUT, bs)).outcome == 1
    out.log.append(f"t={robot.sim_time:.1f} took a black base")
    # 4. mount the grey cap
    await _at(robot, cs, IN, referee)
    await _wait_state(robot, cs, "IDLE")
    await plan.step(70)
    robot.prepare(cs, cs=MachineInstructions_pb2.MOUNT_CAP)
    await _wait_state(robot, cs, "PREPARED")
    await plan.step(4)
    assert (await robot.grip("PLACE", IN, cs)).outcome == 1
    await _at(robot, cs, OUT, referee)
    await _wait_state(robot, cs, "READY-AT-OUTPUT")
    await plan.step(30)
    picked = await robot.grip("PICK", OUT, cs)
    assert picked.outcome == 1 and picked.holding.HasField("cap_color")
    out.log.append(f"t={robot.sim_time:.1f} product {picked.holding}")
    # 5. deliver through gate 2
    await _at(robot, ds, IN, referee)
    await plan.step(50)
    robot.prepare(ds, ds=2)
    await _wait_state(robot, ds, "PREPARED")
    await plan.step(4)
    assert (await robot.grip("PLACE", IN, ds)).outcome == 1
    out.delivered = True
    out.log.append(f"t={robot.sim_time:.1f} delivered at {ds}")


async def play(robot: ExampleRobot, referee: Referee, out: Outcome | None = None) -> Outcome:
    """The whole example game: start, exploration, production, C0 delivered."""
    out = out or Outcome()
    await robot.wait_for(lambda: robot.frame is not None)
    plan = Schedule(robot)
    await plan.step(1)
    referee.start_game()  # team names are set: SETUP, which we skip
    await plan.step(1)
    referee.phase(GameState_pb2.GameState.EXPLORATION)
    await robot.wait_for(lambda: "C-BS" in referee.machines and robot.exploration is not None, 10)
    await plan.step(2)
    await explore(robot, referee, out, plan)
    await plan.step(3)
    referee.phase(GameState_pb2.GameState.PRODUCTION)
    await robot.wait_for(lambda: robot.machines is not None, 20)
    await plan.step(2)
    await produce_c0(robot, referee, out, plan)
    return out


async def run_demo(
    run_dir: Path,
    speed: float,
    lockstep: bool,
    port_base: int,
    show: bool = True,
    sim_link_extensions: bool = True,
) -> tuple[dict[str, Any], Outcome]:
    """Start the simulation environment (emulator + simulator processes), play the example game
    with one robot, and return the emulator's game report and what the robot saw and did.
    ``sim_link_extensions=False``: the emulator's simulator link behaves as a real refbox's."""
    from match_runner.match.sim_env import SimEnvironment, SimEnvSettings
    from match_runner.processes.ports import Ports

    ports = Ports.offset(port_base)
    settings = SimEnvSettings(
        run_dir=run_dir,
        fixture=Path(__file__).resolve().parent.parent
        / "refbox_emulator"
        / "fixtures"
        / "f16.yaml",
        speed=speed,
        lockstep=lockstep,
        # paced, the simulator stays within 0.1 s of game time of the robot: on a loaded
        # machine it runs slower than asked instead of leaving the robot's script behind
        robot_lead_steps=ROBOT_LEAD_STEPS,
        expected_robots=1,
        ports=ports,
        cyan="Carologistics",
        processing_time_scale=0.1,
        sim_link_extensions=sim_link_extensions,
    )
    async with SimEnvironment(settings) as env:
        if show:
            print(env.connection_help(), flush=True)
        referee = Referee("127.0.0.1", ports.refbox_tcp)
        await referee.start()
        robot = ExampleRobot(
            RobotSettings(
                sim_port=ports.robots,
                public=(ports.public[1], ports.public[0]),
                team=(ports.cyan[1], ports.cyan[0]),
            )
        )
        await robot.start()
        out = Outcome()
        try:
            task = asyncio.ensure_future(play(robot, referee, out))
            shown = 0
            while not task.done():
                await asyncio.sleep(0.5)
                for line in out.log[shown:] if show else ():
                    print(line, flush=True)
                shown = len(out.log)
            task.result()
            # the DS takes its processing time, then the delivery scores
            await robot.wait_for(
                lambda: referee.game_state is not None and referee.game_state.points_cyan >= 38, 30
            )
            await robot.wait_until(robot.sim_time + 1.0)
        finally:
            await robot.close()
            await referee.close()
    report = env.report()
    if report is None:
        raise RuntimeError("the emulator wrote no game report")
    return report, out


def main() -> None:
    import argparse
    import datetime

    parser = argparse.ArgumentParser(
        description="Play the example game (explore C-BS, make and deliver a C0) in the RCLL "
        "simulation environment and leave a run folder."
    )
    parser.add_argument("--speed", type=float, default=10.0, help="simulated seconds per second")
    parser.add_argument("--lockstep", action="store_true", help="lockstep instead of --speed")
    parser.add_argument("--port-base", type=int, default=4440, help="4440: the refbox's ports")
    parser.add_argument("--run-dir", type=Path, help="default runs/demo-<date>-<time>")
    args = parser.parse_args()
    run_dir = args.run_dir or Path("runs") / f"demo-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    from match_runner.processes.child import EnvironmentError_

    try:
        report, _ = asyncio.run(run_demo(run_dir, args.speed, args.lockstep, args.port_base))
    except EnvironmentError_ as error:  # e.g. a port in use: try --port-base
        raise SystemExit(f"error: {error}") from None
    print(f"score: {report['score']}   run folder: {run_dir}")


if __name__ == "__main__":
    main()
