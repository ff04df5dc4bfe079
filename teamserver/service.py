"""The teamserver process: the I/O-free core between its links, its store and one timer.

The asyncio layer only feeds the core what arrives (with the match clock's time) and sends what
its tick returns, every ``tick_period`` wall seconds. A message that breaks a handler is logged
and counted; the process goes on.
"""

from __future__ import annotations

import asyncio
import contextlib
import time

import structlog
from google.protobuf.message import Message

from teamserver.clock import MatchClock
from teamserver.core import CoreOutput, CoreSettings, TeamCore
from teamserver.links.refbox_link import RefboxLink
from teamserver.links.robot_server import RobotServer
from teamserver.settings import TeamserverSettings
from teamserver.store.store import MatchInfo, Store
from teamserver.team_link import server_beacon
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.timestamps import seconds

log = structlog.get_logger("teamserver")


def core_settings(s: TeamserverSettings) -> CoreSettings:
    return CoreSettings(
        team=s.team,
        team_name=s.team_name,
        scheduler=s.scheduler,
        k=s.k,
        o_min=s.o_min,
        production=s.production,
        max_products=s.max_products,
        robot_timeout=s.robot_timeout,
        robot_wall_silence=s.robot_wall_silence,
        seed=s.seed,
    )


class TeamserverService:
    def __init__(self, settings: TeamserverSettings) -> None:
        self.settings = settings
        self.clock = MatchClock(
            rate=settings.game_speed, max_extrapolation=settings.clock_extrapolation
        )
        self.store = Store(settings.store, give_up=settings.store_give_up)
        self.core = TeamCore(core_settings(settings), self.store)
        self.refbox = RefboxLink(
            settings.refbox_host,
            (settings.public_send, settings.public_recv),
            settings.team_ports,
            settings.team_name,
            int(settings.team),
            settings.key,
            self._from_refbox,
        )
        self.robots = RobotServer(
            settings.robot_host,
            settings.robot_listen_port,
            int(settings.team),
            on_attach=lambda r: self.core.robot_connected(r, self.clock.now()),
            on_detach=lambda r: self.core.robot_disconnected(r, self.clock.now()),
            on_message=lambda r, m: self.core.on_robot(r, m, self.clock.now()),
            key=settings.key,
        )
        self.match: MatchInfo | None = None
        self.errors = 0
        self.failed = asyncio.Event()  # the store broke: the process must stop (cli: exit 1)
        self.failure: str | None = None
        self.store.writer.on_broken = self._store_broken
        self._task: asyncio.Task[None] | None = None
        self._beacon_seq = 0

    async def start(self) -> None:
        s = self.settings
        await self.store.open()
        params = {"k": s.k, "o_min": s.o_min, "seed": s.seed, "robot_timeout": s.robot_timeout}
        self.match = await self.store.begin_match(
            s.match, int(s.team), s.team_name, s.scheduler, params, not s.new_match, s.resume_window
        )
        structlog.contextvars.bind_contextvars(match=self.match.name, team=s.team_name)
        if self.match.resumed:
            snapshot = await self.store.load()
            if snapshot.clock is not None:
                self.clock.resume(*snapshot.clock)
            self.core.restore(snapshot, self.clock.now())
        await self.refbox.start()
        await self.robots.start()
        self._task = asyncio.get_running_loop().create_task(self._run(), name="teamserver-tick")
        log.info(
            "teamserver ready", robot_host=s.robot_host, robot_port=self.robots.port,
            team_link="sealed" if s.key else "plaintext", store=s.store, match_id=self.match.id,
            resumed=self.match.resumed, scheduler=s.scheduler, k=s.k, o_min=s.o_min,
        )  # fmt: skip

    async def close(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        self.refbox.close()
        await self.robots.close()
        await self.store.close()  # commits every row still queued
        w = self.store.writer.stats
        log.info(
            "teamserver stopped", rows=w.rows, batches=w.batches, failures=w.failures,
            refused_rows=w.refused, pending=self.store.writer.pending,
            refused_messages=dict(self.core.refused),
        )  # fmt: skip

    async def __aenter__(self) -> TeamserverService:
        await self.start()
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.close()

    def _store_broken(self, reason: str) -> None:
        """Nothing can be stored or acknowledged any more: say so and stop, do not play on."""
        self.failure = f"the store is broken: {reason}"
        log.error("teamserver stops: the store is broken", reason=reason)
        self.failed.set()

    # -- inputs ----------------------------------------------------------------------------
    def _from_refbox(self, msg: Message) -> None:
        try:
            if isinstance(msg, GameState_pb2.GameState):
                t = seconds(msg.game_time)
                self.clock.update(msg.phase, t, msg.state == GameState_pb2.GameState.RUNNING)
                self.core.clock_set(*self.clock.last_update)
            self.core.on_refbox(msg, self.clock.now())
        except Exception:  # bad input must not stop the team
            self.errors += 1
            log.exception("referee-box message failed", type=msg.DESCRIPTOR.name)

    # -- the timer -------------------------------------------------------------------------
    async def _run(self) -> None:
        last_beacon = 0.0
        while True:
            await asyncio.sleep(self.settings.tick_period)
            try:
                self._deliver(self.core.tick(self.clock.now()))
            except Exception:
                self.errors += 1
                log.exception("tick failed")
            wall = time.monotonic()
            if wall - last_beacon >= 1.0:
                last_beacon = wall
                self._beacon_seq += 1
                beacon = server_beacon(
                    self.settings.team, self.settings.team_name, self._beacon_seq, self.clock.now()
                )
                self.robots.broadcast(beacon)

    def _deliver(self, out: CoreOutput) -> None:
        for robot, message in out.to_robots:
            if not self.robots.send(robot, message):
                log.debug("robot not connected; dropped", robot=robot, type=message.DESCRIPTOR.name)
        for message in out.to_all_robots:
            self.robots.broadcast(message)
        for message in out.to_refbox:
            self.refbox.send(message)
