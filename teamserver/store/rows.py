"""The team core's events as the store's rows: the one place that knows tables and columns.

:func:`rows_of` turns one :data:`~teamserver.events.MatchEvent` into the rows to write (the
tables of :mod:`teamserver.store.models`); :func:`spec_of` reads a task's stored spec back for a
resumed match.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from teamserver import events as ev
from teamserver.knowledge import LightSighting, MachineSighting
from teamserver.machines import Prepare
from teamserver.store import models as m
from teamserver.store.writer import WriteKind
from teamserver.tasks import MachinePoint, TaskKind, TaskResult, TaskSpec

TEXT = 500  # the length of the reason and text columns


class Row(NamedTuple):
    """One row to write into ``model``'s table (a tuple: one is made per observation, and a
    frozen dataclass costs several times as much to make)."""

    model: type[m.Base]
    values: dict[str, Any]
    kind: WriteKind = WriteKind.INSERT
    keys: tuple[str, ...] = ()  # conflict target (UPSERT) or match columns (UPDATE)


def spec_row(spec: TaskSpec) -> dict[str, Any]:
    row: dict[str, Any] = {"kind": spec.kind.value}
    for name in ("machine", "zone", "side", "point", "color", "source", "gate", "x", "y", "ori"):
        value = getattr(spec, name)
        if value not in (None, ""):
            row[name] = int(value) if name == "point" else value
    return row


def spec_of(row: dict[str, Any]) -> TaskSpec:
    """The task spec a row of ``tasks.spec`` holds (the inverse of :func:`spec_row`)."""
    values = dict(row)
    kind = TaskKind(values.pop("kind"))
    if "point" in values:
        values["point"] = MachinePoint(values["point"])
    return TaskSpec(kind, **values)


def prepare_row(p: Prepare) -> dict[str, Any]:
    return {k: getattr(p, k) for k in Prepare.__slots__ if getattr(p, k) is not None}


def _result_columns(result: TaskResult | None) -> dict[str, Any]:
    return {
        "success": None if result is None else result.success,
        "failure_reason": None if result is None else int(result.reason),
        "failure_text": None if result is None else result.text[:TEXT],
    }


def _task_status(task_id: int, status: str, result: TaskResult | None, at: float) -> Row:
    values = {"task_id": task_id, "status": status, **_result_columns(result)}
    values["finished_at_game"] = at
    return Row(m.Task, values, WriteKind.UPDATE, ("match_id", "task_id"))


def _observation(event: ev.ObservationAccepted) -> Row:
    sighting = event.sighting
    values: dict[str, Any] = {
        "robot_id": sighting.robot,
        "robot_observation_id": event.observation_id,
        "arrival": event.arrival,
        "observation_time_game": sighting.game_time,
        "observation_time_absolut": event.robot_wall_time,
    }
    if event.pose is not None:
        values.update(pose_x=event.pose[0], pose_y=event.pose[1], pose_theta=event.pose[2])
    model: type[m.Base]
    if isinstance(sighting, MachineSighting):
        model = m.RobotObservation
        values.update(
            machine_name=sighting.machine,
            machine_zone=sighting.zone,
            machine_zone_confidence=sighting.confidence,
        )
    elif isinstance(sighting, LightSighting):
        model = m.LightObservation
        values.update(
            machine_type=event.machine_type,
            intern_id=event.intern_id,
            machine_name=sighting.machine,
            machine_zone=sighting.zone,
            light_pattern=sighting.pattern.short(),
            red=int(sighting.pattern.red),
            yellow=int(sighting.pattern.yellow),
            green=int(sighting.pattern.green),
            confidence=sighting.confidence,
        )
    else:
        model = m.ZoneObservation
        values.update(zone=sighting.zone, empty=True)
    return Row(model, values, WriteKind.INSERT_NEW)


def rows_of(event: ev.MatchEvent, match_id: int, recorded_at: float) -> list[Row]:
    """The rows that keep ``event`` in match ``match_id``; ``recorded_at``: the teamserver's
    wall clock now."""
    rows = _rows(event, recorded_at)
    for row in rows:
        row.values["id" if row.model is m.Match else "match_id"] = match_id
    return rows


def _padded(values: tuple[int, ...], n: int) -> list[int | None]:
    return [*values, *([None] * n)][:n]


def _rows(event: ev.MatchEvent, recorded_at: float) -> list[Row]:
    match event:
        case ev.ObservationAccepted():
            return [_observation(event)]
        case ev.GameStateHeard(names, points, game_time, phase, state):
            return [Row(m.GameState, {
                "team_cyan": names[0], "team_magenta": names[1],
                "points_cyan": points[0], "points_magenta": points[1],
                "game_time_nano_seconds": round(game_time * 1e9), "phase": phase, "state": state,
                "recorded_at": recorded_at,
            })]  # fmt: skip
        case ev.PhaseEntered(phase, finished):
            phase_values: dict[str, Any] = {"last_phase": phase, "finished": finished}
            return [Row(m.Match, phase_values, WriteKind.UPDATE, ("id",))]
        case ev.SignalsLearned(signals):
            return [
                Row(m.LightSignal, {"code": code, "pattern": p.short(), "recorded_at": recorded_at})
                for code, p in sorted(signals.items())
            ]
        case ev.ReportListed(machine, at):
            listed: dict[str, Any] = {"machine": machine, "acknowledged_at_game": at}
            return [Row(m.MachineReportSent, listed, WriteKind.UPDATE, ("match_id", "machine"))]
        case ev.MachinesChanged(machines, team_color):
            return [
                Row(
                    m.MachineInfoRefBox,
                    {
                        "zone_id": view.zone,
                        "name": view.name,
                        "type": view.type,
                        "state": "" if view.state is None else view.state.value,
                        "team_color": team_color,
                        "correctly_reported": None,
                        "exploration_type_state": None,
                        "exploration_zone_state": None,
                        **dict(zip(("ring1", "ring2"), _padded(view.rings, 2), strict=True)),
                        "game_time": view.seen_at,
                    },
                )
                for view in machines
            ]
        case ev.RingCostsChanged(costs):
            return [
                Row(
                    m.Ring,
                    {"ring_color": color, "raw_material": raw},
                    WriteKind.UPSERT,
                    ("match_id", "ring_color"),
                )
                for color, raw in sorted(costs.items())
            ]
        case ev.OrdersChanged(orders, team_color):
            return [
                Row(
                    m.ProductOrder,
                    {
                        "id": o.id,
                        "complexity": o.complexity,
                        "delivery_period_begin": int(o.start),
                        "delivery_period_end": int(o.end),
                        "base_color": o.base,
                        "cap_color": o.cap,
                        **dict(zip(("ring1", "ring2", "ring3"), _padded(o.rings, 3), strict=True)),
                        "quantity_requested": o.requested,
                        "quantity_delivered_cyan": o.delivered if team_color == 0 else 0,
                        "quantity_delivered_magenta": o.delivered if team_color == 1 else 0,
                        "delivery_gate": o.gate,
                    },
                    WriteKind.UPSERT,
                    ("match_id", "id"),
                )
                for o in orders
            ]
        case ev.RefboxBeaconHeard(seq, time_ns, name, team_name):
            return [Row(m.BeaconSignal, {
                "source": "refbox", "seq": seq, "team_color": None, "time_nano_seconds": time_ns,
                "ref_box_name": name, "ref_box_team_name": team_name, "recorded_at": recorded_at,
            })]  # fmt: skip
        case ev.RobotBeaconHeard(robot, seq, time_ns, team_color, name, team_name, pose):
            x, y, theta = pose if pose is not None else (None, None, None)
            return [Row(m.BeaconSignal, {
                "source": "robot", "seq": seq, "team_color": team_color,
                "time_nano_seconds": time_ns, "robot_id": robot, "robot_name": name,
                "team_name": team_name, "pose_x": x, "pose_y": y, "pose_theta": theta,
                "recorded_at": recorded_at,
            })]  # fmt: skip
        case ev.TaskAssigned(task_id, robot, scheduler, d, sent_at, status):
            return [Row(m.Task, {
                "task_id": task_id, "robot_id": robot, "scheduler": scheduler,
                "kind": d.spec.kind.value, "spec": spec_row(d.spec), "decision_key": d.key,
                "reason": d.reason[:TEXT], "pinned_robot": d.robot,
                "prepares": {"prepares": [prepare_row(p) for p in d.prepares]},
                "sent_at_game": sent_at, "status": status.value, **_result_columns(None),
                "finished_at_game": None,
            }, WriteKind.UPSERT, ("match_id", "task_id"))]  # fmt: skip
        case ev.TaskStatusChanged(task_id, status, result, at):
            return [_task_status(task_id, status.value, result, at)]
        case ev.ResultAccepted(_robot, task_id, status, result, at):
            return [_task_status(task_id, status.value, result, at)]
        case ev.ReportSent(entry, at):
            return [Row(m.MachineReportSent, {
                "machine": entry.machine, "zone": entry.zone, "type": entry.type,
                "reason": entry.reason[:TEXT], "sent_at_game": at, "acknowledged_at_game": None,
            })]  # fmt: skip
        case ev.PrepareSent(prepare, task_id, at):
            return [Row(m.PrepareSent, {
                "task_id": task_id, "machine": prepare.machine,
                "instruction": prepare_row(prepare), "first_sent_at_game": at, "sends": 1,
                "took_state": None, "took_at_game": None,
            })]  # fmt: skip
        case ev.PrepareSettled(prepare, first_sent, sends, took_state, at):
            return [Row(m.PrepareSent, {
                "machine": prepare.machine, "first_sent_at_game": first_sent, "sends": sends,
                "took_state": took_state, "took_at_game": at,
            }, WriteKind.UPDATE, ("match_id", "machine", "first_sent_at_game"))]  # fmt: skip
        case ev.DecisionMade(at, scheduler, kind, reason, robot, task_id, detail):
            return [Row(m.SchedulerDecision, {
                "game_time": at, "scheduler": scheduler, "kind": kind, "robot_id": robot,
                "task_id": task_id, "reason": reason[:TEXT], "detail": dict(detail),
            })]  # fmt: skip
    raise TypeError(f"no rows for {event!r}")
