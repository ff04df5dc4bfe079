"""Real-time factor of the physics simulator, with baselines measured in the same run.

    python benchmarks/bench_physics_sim.py [--seconds 30] [--no-lockstep]

Scenario: the 2016 field with the 12 machines of fixture F16 (zone centres, yaws in 45 degree
steps), 6 robots driving scripted way-point loops, 360-beam lidar at 10 Hz, the camera at 2 Hz,
sensor frames at 20 Hz, tags at 10 Hz; every output is turned into its wire message (camera
images JPEG-encoded), as a connected robot would get it, but no agents are connected.

Printed: the real-time factor of the full world, the physics step alone, our vectorised lidar
alone against the naive lidar (one pymunk segment_query_first per beam), and, unless
``--no-lockstep``, 6 trivial robot clients in lockstep over loopback TCP (framed protobuf).
Targets: full world >= 50x on one core; lockstep over loopback >= 10x.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np
import pymunk

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from field_model import Pose2D, Team, zone_center
from physics_sim import ClockMode, Drive, HubConfig, SimConfig, SimulationHub, World
from physics_sim.config import CameraConfig, LidarConfig, TagSensorConfig
from physics_sim.link import output_message
from wireformat.codec import MessageCodec
from wireformat.frame import StreamDecoder
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L

F16_ZONES = {
    "C-BS": 9, "C-DS": 4, "C-RS1": 3, "C-RS2": 22, "C-CS1": 24, "C-CS2": 2,
    "M-BS": 21, "M-DS": 16, "M-RS1": 15, "M-RS2": 10, "M-CS1": 12, "M-CS2": 14,
}  # fmt: skip
# Way-point loops on the zone borders (x = 0, +-2, +-4; y = 1.5, 3, 4.5), clear of zone centres.
LOOPS = {
    (Team.CYAN, 1): [(4.0, 1.5), (4.0, 4.5), (2.0, 4.5), (2.0, 1.5)],
    (Team.CYAN, 2): [(2.0, 3.0), (0.0, 3.0), (0.0, 1.5), (2.0, 1.5)],
    (Team.CYAN, 3): [(5.0, 1.5), (4.0, 3.0), (5.0, 4.5), (6.0, 3.0)],
    (Team.MAGENTA, 1): [(-4.0, 1.5), (-4.0, 4.5), (-2.0, 4.5), (-2.0, 1.5)],
    (Team.MAGENTA, 2): [(-2.0, 3.0), (0.0, 4.5), (0.0, 1.5), (-2.0, 1.5)],
    (Team.MAGENTA, 3): [(-5.0, 1.5), (-4.0, 3.0), (-5.0, 4.5), (-5.5, 3.0)],
}


def bench_config(sensors: bool = True) -> SimConfig:
    if not sensors:
        slow = 1e-6  # fire once at spawn, then never within the run
        return SimConfig(
            frame_rate_hz=slow,
            lidar=LidarConfig(rate_hz=slow),
            tags=TagSensorConfig(rate_hz=slow),
        )
    return SimConfig(camera=CameraConfig(enabled=True, rate_hz=2.0))


def build_world(config: SimConfig) -> World:
    world = World(config)
    for i, (name, zone) in enumerate(sorted(F16_ZONES.items())):
        x, y = zone_center(zone)
        world.place_machine(name, Pose2D(x, y, math.radians(45 * (i % 8))))
    for (team, number), _ in sorted(LOOPS.items()):
        world.add_robot(team, number)
    return world


class Pilot:
    """Scripted way-point driving at 10 Hz with a P controller on the true pose."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.targets = {rid: 0 for rid in world.robots()}

    def command(self, rid: object) -> Drive:
        robot = self.world.robot(rid)  # type: ignore[arg-type]
        loop = LOOPS[(robot.id.team, robot.id.number)]
        i = self.targets[robot.id]
        p = robot.pose
        tx, ty = loop[i]
        dx, dy = tx - p.x, ty - p.y
        if math.hypot(dx, dy) < 0.3:
            self.targets[robot.id] = (i + 1) % len(loop)
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        fx, fy = c * dx + s * dy, -s * dx + c * dy
        heading = math.atan2(dy, dx) - p.yaw
        heading = (heading + math.pi) % (2 * math.pi) - math.pi
        return Drive(0.8 * fx, 0.8 * fy, 1.5 * heading)


def run_world(world: World, seconds: float, serialize: bool) -> float:
    """Wall seconds to simulate ``seconds`` with the pilot; outputs become wire messages."""
    pilot = Pilot(world)
    steps = world.clock.steps_for(seconds)
    control_every = world.clock.rate_hz // 10
    t0 = time.perf_counter()
    for k in range(steps):
        if k % control_every == 0:
            for rid in world.robots():
                world.apply(rid, pilot.command(rid))
        world.step()
        outputs = world.drain_outputs()
        if serialize:
            for out in outputs:
                output_message(out).SerializeToString()
        world.drain_refbox_reports()
    return time.perf_counter() - t0


def bench_lidar(world: World, seconds: float) -> tuple[float, float]:
    """Wall time of 6 x 360 beams at 10 Hz for ``seconds``: ours vs one pymunk query per beam."""
    lid = world.config.lidar
    scans = int(seconds * lid.rate_hz)
    world.step()
    circles = world._circles()
    idx = np.arange(len(world.robots()), dtype=np.int64)
    headings = np.array([world.robot(r).body.angle for r in world.robots()])
    t0 = time.perf_counter()
    for _ in range(scans):
        world._caster.scan(circles.centers, headings, world._pattern, circles, idx, lid.range_max)
    ours = time.perf_counter() - t0
    naive_scans = max(1, scans // 10)  # the naive one is slow; time a tenth and scale
    t0 = time.perf_counter()
    for _ in range(naive_scans):
        for rid in world.robots():
            robot = world.robot(rid)
            pos, yaw = robot.body.position, robot.body.angle
            flt = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ 0b10)
            for k in range(lid.beams):
                a = yaw + lid.angle_min + k * lid.angle_increment
                end = (pos.x + lid.range_max * math.cos(a), pos.y + lid.range_max * math.sin(a))
                world.space.segment_query_first(pos, end, 0.0, flt)
    naive = (time.perf_counter() - t0) * scans / naive_scans
    return ours, naive


# -- lockstep over loopback ---------------------------------------------------------------------


async def _clients(port: int, robots: list[tuple[int, int]], ticks: int) -> None:
    """Trivial robot clients: hello, then a drive command and an ack for every SimTick."""
    codec = MessageCodec()

    async def client(team: int, number: int) -> None:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        writer.write(codec.encode(L.SimRobotHello(team_color=team, robot_number=number)))  # type: ignore[arg-type]
        decoder = StreamDecoder()
        drive = codec.encode(L.SimDriveCommand(vx=0.3, vy=0.0, omega=0.2))
        last = 0
        while last < ticks and (data := await reader.read(1 << 20)):
            for frame in decoder.feed(data):
                msg = codec.parse(frame)
                if isinstance(msg, L.SimTick):
                    last = msg.tick
                    writer.write(drive + codec.encode(L.SimTickAck(tick=msg.tick)))
        writer.close()

    await asyncio.gather(*(client(t, n) for t, n in robots))


def _client_process(port: int, robots: list[tuple[int, int]], ticks: int) -> None:
    asyncio.run(_clients(port, robots, ticks))


async def _lockstep(seconds: float) -> tuple[float, int]:
    """The hub in lockstep behind a minimal asyncio TCP server; the 6 clients run in another
    process, as robot agents would."""
    world = build_world(bench_config())
    for rid in world.robots():
        world.remove_robot(rid)  # the clients' hellos spawn them
    hub = SimulationHub(world, HubConfig(mode=ClockMode.LOCKSTEP, expected_robots=6))
    codec = MessageCodec()
    writers: dict[int, asyncio.StreamWriter] = {}
    target_ticks = round(seconds * world.clock.rate_hz / hub.config.steps_per_tick)
    done = asyncio.Event()
    started: list[float] = []

    def pump() -> None:
        hub.poll(0.0)
        if hub.tick >= 1 and not started:
            started.append(time.perf_counter())
        for sid, msg in hub.drain_robot_messages():
            w = writers.get(sid)
            if w is not None:
                w.write(codec.encode(msg))
        hub.drain_refbox_messages()
        if hub.tick >= target_ticks:
            done.set()

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        sid = hub.connect()
        writers[sid] = writer
        decoder = StreamDecoder()
        try:
            while data := await reader.read(65536):
                for frame in decoder.feed(data):
                    hub.receive(sid, codec.parse(frame))
                pump()
        except (ConnectionError, asyncio.CancelledError):
            pass
        finally:
            hub.disconnect(sid)
            writers.pop(sid, None)
            writer.close()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    robots = [(int(t), n) for (t, n) in sorted(LOOPS)]
    proc = multiprocessing.get_context("spawn").Process(
        target=_client_process, args=(port, robots, target_ticks), daemon=True
    )
    proc.start()
    try:
        await asyncio.wait_for(done.wait(), timeout=600)
        elapsed = time.perf_counter() - started[0]
    finally:
        server.close()
        proc.join(timeout=10)
        if proc.is_alive():
            proc.terminate()
    return elapsed, hub.tick


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    parser.add_argument("--no-lockstep", action="store_true", help="skip the loopback run")
    args = parser.parse_args()
    sim = args.seconds

    full = run_world(build_world(bench_config()), sim, serialize=True)
    physics = run_world(build_world(bench_config(sensors=False)), sim, serialize=False)
    ours, naive = bench_lidar(build_world(bench_config()), sim)
    print(f"simulated {sim:.0f} s, 6 robots, 12 machines, 60 Hz physics")
    print(f"  full world (lidar 10 Hz, camera 2 Hz, frames) : {sim / full:8.1f} x real time")
    print(f"  baseline: physics and drive alone              : {sim / physics:8.1f} x real time")
    print(f"  lidar alone, vectorised (6 x 360 beams, 10 Hz) : {sim / ours:8.1f} x real time")
    print(f"  lidar alone, one pymunk query per beam         : {sim / naive:8.1f} x real time")
    print(f"  ratio vectorised / naive lidar                 : {naive / ours:8.1f}")
    print(f"  ratio full world / physics alone (cost share)  : {full / physics:8.1f}")
    ok = sim / full >= 50
    if not args.no_lockstep:
        elapsed, ticks = asyncio.run(_lockstep(sim))
        lock_rtf = sim / elapsed
        print(f"  lockstep, 6 robot links over loopback TCP      : {lock_rtf:8.1f} x real time")
        print(f"    ({ticks} ticks of 3 steps, {elapsed / ticks * 1e3:.2f} ms per tick)")
        ok = ok and lock_rtf >= 10
    print("targets met" if ok else "TARGETS NOT MET (>= 50x free run, >= 10x lockstep)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
