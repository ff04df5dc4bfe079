"""The store's tables: those of section 6.5.1.1 (tables 6.2-6.11) and what the thesis did not store.

One store holds many matches; every row belongs to one (``match_id``). Column names follow the
thesis's tables in snake case. Times: ``*_game`` columns are game seconds (float), ``*_ns``
integer nanoseconds, ``recorded_at`` the teamserver's wall clock (Unix seconds),
``observation_time_absolut`` the robot's wall clock when it made an observation. Changing a table
here needs a new Alembic migration (``teamserver/store/migrations``); a test checks that the
migrations produce exactly these tables.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import JSON, BigInteger, Boolean, Float, ForeignKey, Index, Integer, String
from sqlalchemy.orm import DeclarativeBase, Mapped, declared_attr, mapped_column

Json = dict[str, Any]


class Base(DeclarativeBase):
    type_annotation_map = {Json: JSON}  # noqa: RUF012 (SQLAlchemy reads it as class data)


def _match() -> Mapped[int]:
    return mapped_column(ForeignKey("matches.id", ondelete="CASCADE"), index=True)


class Match(Base):
    """One match of one team (a store holds many)."""

    __tablename__ = "matches"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(200))
    team_color: Mapped[int] = mapped_column(Integer)
    team_name: Mapped[str] = mapped_column(String(100))
    scheduler: Mapped[str] = mapped_column(String(50))
    parameters: Mapped[Json]
    started_at: Mapped[float] = mapped_column(Float)
    finished: Mapped[bool] = mapped_column(Boolean, default=False)
    last_phase: Mapped[int] = mapped_column(Integer, default=0)


class BeaconSignal(Base):
    """Table 6.2, with 6.3 (from the referee box) and 6.4 (from a robot) as nullable columns."""

    __tablename__ = "beacon_signals"
    beacon_signal_id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    source: Mapped[str] = mapped_column(String(10))  # "refbox" or "robot"
    seq: Mapped[int] = mapped_column(BigInteger)
    team_color: Mapped[int | None] = mapped_column(Integer)
    time_nano_seconds: Mapped[int] = mapped_column(BigInteger)
    ref_box_name: Mapped[str | None] = mapped_column(String(100))  # 6.3
    ref_box_team_name: Mapped[str | None] = mapped_column(String(100))
    robot_id: Mapped[int | None] = mapped_column(Integer)  # 6.4
    robot_name: Mapped[str | None] = mapped_column(String(100))
    team_name: Mapped[str | None] = mapped_column(String(100))
    pose_x: Mapped[float | None] = mapped_column(Float)
    pose_y: Mapped[float | None] = mapped_column(Float)
    pose_theta: Mapped[float | None] = mapped_column(Float)
    recorded_at: Mapped[float] = mapped_column(Float)


class GameState(Base):
    """Table 6.5 (plus phase and state)."""

    __tablename__ = "game_states"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    team_cyan: Mapped[str] = mapped_column(String(100))
    team_magenta: Mapped[str] = mapped_column(String(100))
    points_cyan: Mapped[int] = mapped_column(Integer)
    points_magenta: Mapped[int] = mapped_column(Integer)
    game_time_nano_seconds: Mapped[int] = mapped_column(BigInteger)
    phase: Mapped[int] = mapped_column(Integer)
    state: Mapped[int] = mapped_column(Integer)
    recorded_at: Mapped[float] = mapped_column(Float)


class LightSignal(Base):
    """Table 6.6: an ExplorationInfo signal, the type string ``code`` and its lamp pattern."""

    __tablename__ = "light_signals"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    code: Mapped[str] = mapped_column(String(20))
    pattern: Mapped[str] = mapped_column(String(20))
    recorded_at: Mapped[float] = mapped_column(Float)


class Ring(Base):
    """Table 6.7 (one row per match and colour, updated)."""

    __tablename__ = "rings"
    match_id: Mapped[int] = mapped_column(
        ForeignKey("matches.id", ondelete="CASCADE"), primary_key=True
    )
    ring_color: Mapped[int] = mapped_column(Integer, primary_key=True)
    raw_material: Mapped[int] = mapped_column(Integer)


class MachineInfoRefBox(Base):
    """Table 6.8: what the team MachineInfo said about a machine (a row per change)."""

    __tablename__ = "machine_info_refbox"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    zone_id: Mapped[int | None] = mapped_column(Integer)
    name: Mapped[str] = mapped_column(String(20))
    type: Mapped[str] = mapped_column(String(10))
    state: Mapped[str] = mapped_column(String(20))
    team_color: Mapped[int | None] = mapped_column(Integer)
    correctly_reported: Mapped[bool | None] = mapped_column(Boolean)
    exploration_type_state: Mapped[int | None] = mapped_column(Integer)
    exploration_zone_state: Mapped[int | None] = mapped_column(Integer)
    ring1: Mapped[int | None] = mapped_column(Integer)
    ring2: Mapped[int | None] = mapped_column(Integer)
    game_time: Mapped[float] = mapped_column(Float)


class ProductOrder(Base):
    """Table 6.9 (one row per match and order, updated)."""

    __tablename__ = "product_orders"
    match_id: Mapped[int] = mapped_column(
        ForeignKey("matches.id", ondelete="CASCADE"), primary_key=True
    )
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    complexity: Mapped[int] = mapped_column(Integer)
    delivery_period_begin: Mapped[int] = mapped_column(Integer)
    delivery_period_end: Mapped[int] = mapped_column(Integer)
    base_color: Mapped[int] = mapped_column(Integer)
    cap_color: Mapped[int] = mapped_column(Integer)
    ring1: Mapped[int | None] = mapped_column(Integer)
    ring2: Mapped[int | None] = mapped_column(Integer)
    ring3: Mapped[int | None] = mapped_column(Integer)
    quantity_requested: Mapped[int] = mapped_column(Integer)
    quantity_delivered_cyan: Mapped[int] = mapped_column(Integer)
    quantity_delivered_magenta: Mapped[int] = mapped_column(Integer)
    delivery_gate: Mapped[int] = mapped_column(Integer)


class _Observation:
    """The columns every observation table has: whose observation, the robot's id for it (acks
    and duplicates: unique per match and robot), the teamserver's intake order, and when it was
    made, in game time and on the robot's wall clock (Unix seconds; None if it did not say)."""

    observation_id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = mapped_column(ForeignKey("matches.id", ondelete="CASCADE"))
    robot_id: Mapped[int] = mapped_column(Integer)
    robot_observation_id: Mapped[int] = mapped_column(BigInteger)
    arrival: Mapped[int] = mapped_column(BigInteger)  # the teamserver's intake order
    observation_time_absolut: Mapped[float | None] = mapped_column(Float)
    observation_time_game: Mapped[float] = mapped_column(Float)

    @declared_attr.directive
    def __table_args__(cls) -> tuple[Index]:
        name = cls.__tablename__  # type: ignore[attr-defined]
        columns = ("match_id", "robot_id", "robot_observation_id")
        return (Index(f"ix_{name}_unique", *columns, unique=True),)


class _MeasuredPose:
    """The machine pose a robot measured (field frame), if it did."""

    pose_x: Mapped[float | None] = mapped_column(Float)
    pose_y: Mapped[float | None] = mapped_column(Float)
    pose_theta: Mapped[float | None] = mapped_column(Float)


class RobotObservation(_Observation, _MeasuredPose, Base):
    """Table 6.10, plus the robot's own observation id (for acks and duplicates) and pose."""

    __tablename__ = "robot_observations"
    machine_name: Mapped[str] = mapped_column(String(20))
    machine_zone: Mapped[int] = mapped_column(Integer)
    machine_zone_confidence: Mapped[float] = mapped_column(Float)


class LightObservation(_Observation, _MeasuredPose, Base):
    """Table 6.11, plus robot id, the robot's observation id, the three lamps and the pose."""

    __tablename__ = "light_observations"
    intern_id: Mapped[int | None] = mapped_column(BigInteger)
    machine_name: Mapped[str] = mapped_column(String(20))
    machine_type: Mapped[str | None] = mapped_column(String(10))
    machine_zone: Mapped[int] = mapped_column(Integer)
    light_pattern: Mapped[str] = mapped_column(String(20))
    red: Mapped[int] = mapped_column(Integer)
    yellow: Mapped[int] = mapped_column(Integer)
    green: Mapped[int] = mapped_column(Integer)
    confidence: Mapped[float] = mapped_column(Float)


class ZoneObservation(_Observation, Base):
    """A zone a robot searched and found empty (what Algorithm 4's decay needs)."""

    __tablename__ = "zone_observations"
    zone: Mapped[int] = mapped_column(Integer)
    empty: Mapped[bool] = mapped_column(Boolean)


class Task(Base):
    """A task sent to a robot, and its result."""

    __tablename__ = "tasks"
    match_id: Mapped[int] = mapped_column(
        ForeignKey("matches.id", ondelete="CASCADE"), primary_key=True
    )
    task_id: Mapped[int] = mapped_column(Integer, primary_key=True)
    robot_id: Mapped[int] = mapped_column(Integer)
    scheduler: Mapped[str] = mapped_column(String(50))
    kind: Mapped[str] = mapped_column(String(20))
    spec: Mapped[Json]
    decision_key: Mapped[str] = mapped_column(String(100))
    reason: Mapped[str] = mapped_column(String(500))
    pinned_robot: Mapped[int | None] = mapped_column(Integer)
    prepares: Mapped[Json]
    sent_at_game: Mapped[float] = mapped_column(Float)
    status: Mapped[str] = mapped_column(String(20))
    success: Mapped[bool | None] = mapped_column(Boolean)
    failure_reason: Mapped[int | None] = mapped_column(Integer)
    failure_text: Mapped[str | None] = mapped_column(String(500))
    finished_at_game: Mapped[float | None] = mapped_column(Float)


class MachineReportSent(Base):
    """A MachineReport entry sent, and when MachineReportInfo listed the machine."""

    __tablename__ = "machine_reports"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    machine: Mapped[str] = mapped_column(String(20))
    zone: Mapped[int | None] = mapped_column(Integer)
    type: Mapped[str | None] = mapped_column(String(20))
    reason: Mapped[str] = mapped_column(String(500))
    sent_at_game: Mapped[float] = mapped_column(Float)
    acknowledged_at_game: Mapped[float | None] = mapped_column(Float)


class PrepareSent(Base):
    """A PrepareMachine, how often it went out, and the machine state that showed it took."""

    __tablename__ = "prepares"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    task_id: Mapped[int | None] = mapped_column(Integer)
    machine: Mapped[str] = mapped_column(String(20))
    instruction: Mapped[Json]
    first_sent_at_game: Mapped[float] = mapped_column(Float)
    sends: Mapped[int] = mapped_column(Integer)
    took_state: Mapped[str | None] = mapped_column(String(20))
    took_at_game: Mapped[float | None] = mapped_column(Float)


class SchedulerDecision(Base):
    """Every decision of a scheduler or the dispatcher, with its reason."""

    __tablename__ = "decisions"
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    match_id: Mapped[int] = _match()
    game_time: Mapped[float] = mapped_column(Float)
    scheduler: Mapped[str] = mapped_column(String(50))
    kind: Mapped[str] = mapped_column(String(20))  # task, requeue, cancel, report, prepare, phase
    robot_id: Mapped[int | None] = mapped_column(Integer)
    task_id: Mapped[int | None] = mapped_column(Integer)
    reason: Mapped[str] = mapped_column(String(500))
    detail: Mapped[Json]
