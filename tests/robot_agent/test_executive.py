"""The executive, tick by tick: goal operators, plan choice, guards, the task graph, failures.

Each test drives the kernel with an explicit clock and asserts the status after every tick, as
py_trees' tests do; skills are scripted fakes.
"""

from __future__ import annotations

from robot_agent.executive import (
    PLAN_FAILED,
    ROBOT_POSE,
    SKILL_FAILED,
    Bindings,
    Body,
    Executive,
    FactDatabase,
    SkillState,
    SkillTable,
    Status,
    Var,
    achieve,
    act,
    assert_,
    fact,
    failure,
    maintain,
    plan,
    preserve,
    retract,
    success,
    test,
    wait,
)
from tests.support.fake_skills import FakeSkills, fails, fails_then_succeeds, succeeds

RUNNING, SUCCESS, FAILURE = Status.RUNNING, Status.SUCCESS, Status.FAILURE
X, Y, THETA = Var[float]("X"), Var[float]("Y"), Var[float]("THETA")
WHERE = Var[str]("WHERE")


def ticks(ex: Executive, intention: object, times: list[float]) -> list[Status]:
    """The intention's status after each tick at the given times."""
    out = []
    for t in times:
        ex.tick(t)
        out.append(intention.status)  # type: ignore[attr-defined]
    return out


# --- goal operators -------------------------------------------------------------------------


def test_test_binds_variables_and_assert_retract_change_the_database() -> None:
    @plan(achieve("report_position"))
    def report_position(b: Bindings) -> Body:
        """Read the position, write it as a report, drop the old position."""
        pos = yield test("robotPosition", X, Y, THETA)
        if not pos:
            return failure(pos.reason)
        yield assert_("reported", X, Y)  # X and Y are bound for the rest of the body
        yield retract("robotPosition", X, Var("ANY"), Var("ANY2"))
        return success(result=(pos[X], pos[Y], pos[THETA]))

    ex = Executive([report_position], FakeSkills())
    ex.database.add(fact("robotPosition", 1.0, 2.0, 0.5))
    i = ex.post(achieve("report_position"))
    assert ticks(ex, i, [0.0]) == [SUCCESS]  # instant goals finish within one tick
    assert i.outcome is not None and i.outcome.result == (1.0, 2.0, 0.5)
    assert ex.database.facts("reported") == [fact("reported", 1.0, 2.0)]
    assert ex.database.facts("robotPosition") == []


def test_a_failed_test_fails_with_the_missing_fact() -> None:
    ex = Executive([], FakeSkills())
    i = ex.post(test("robotPosition", X, Y, THETA))
    assert ticks(ex, i, [0.0]) == [FAILURE]
    assert i.outcome is not None
    assert "(robotPosition $X $Y $THETA) does not hold" in i.outcome.reason


def test_wait_sleeps_until_the_fact_holds() -> None:
    ex = Executive([], FakeSkills())
    state = Var[str]("STATE")
    i = ex.post(wait("gripperState", state))
    assert ticks(ex, i, [0.0, 1.0]) == [RUNNING, RUNNING]
    ex.database.add(fact("gripperState", "ready"))
    assert ticks(ex, i, [2.0]) == [SUCCESS]
    assert i.outcome is not None and i.outcome[state] == "ready"


def test_wait_with_a_timeout_ends_not_ok_when_the_injected_clock_passes_it() -> None:
    ex = Executive([], FakeSkills())
    i = ex.post(wait("gripperState", "ready", timeout=60.0))
    assert ticks(ex, i, [100.0, 130.0, 159.9, 160.0]) == [RUNNING, RUNNING, RUNNING, FAILURE]
    assert i.outcome is not None and "timed out after 60 s" in i.outcome.reason


def test_the_kernel_reports_its_next_deadline() -> None:
    skills = FakeSkills({"align": succeeds(running=100)})
    ex = Executive([], skills)
    assert ex.next_deadline() is None
    ex.post(wait("gripperState", "ready", timeout=60.0))
    ex.post(act("align", timeout=20.0) & maintain("running"))
    ex.database.add(fact("running"))
    ex.tick(10.0)
    assert ex.next_deadline() == 30.0
    ex.tick(30.0)
    assert ex.next_deadline() == 70.0


def test_a_wait_without_condition_is_a_delay() -> None:
    ex = Executive([], FakeSkills())
    i = ex.post(wait(timeout=2.0))
    assert ticks(ex, i, [0.0, 1.0, 2.0]) == [RUNNING, RUNNING, SUCCESS]


def test_evaluable_predicates_and_functions() -> None:
    db = FactDatabase()
    db.define_predicate("waypointExists", lambda wp: wp in {"C-CS1-input"})
    db.define_function("zoneOf", lambda wp: {"C-CS1-input": "Z10"}.get(wp))
    zone = Var[str]("ZONE")
    assert db.holds(fact("waypointExists", "C-CS1-input")) is not None
    assert db.holds(fact("waypointExists", "C-BS-input")) is None
    found = db.holds(fact("zoneOf", "C-CS1-input", zone))
    assert found is not None and found[zone] == "Z10"
    assert db.holds(fact("zoneOf", "C-BS-input", zone)) is None


# --- achieve and plans ------------------------------------------------------------------------


def test_achieve_is_true_at_once_when_the_fact_is_in_the_database() -> None:
    skills = FakeSkills({"gripper": succeeds()})

    @plan(achieve("gripperOpened"), asserts=[fact("gripperOpened")])
    def open_gripper(b: Bindings) -> Body:
        """Open the gripper."""
        yield act("gripper", "open")
        return None

    ex = Executive([open_gripper], skills)
    ex.database.add(fact("gripperOpened"))
    i = ex.post(achieve("gripperOpened"))
    assert ticks(ex, i, [0.0]) == [SUCCESS]
    assert skills.log.events == []


def test_a_plan_runs_its_skill_tick_by_tick_and_asserts_its_effects_on_success() -> None:
    skills = FakeSkills({"gripper": succeeds(running=2)})

    @plan(
        achieve("gripperOpened"),
        context=[fact("running")],
        asserts=[fact("gripperOpened")],
        retracts=[fact("gripperClosed")],
    )
    def open_gripper(b: Bindings) -> Body:
        """Open the gripper."""
        opened = yield act("gripper", "open")
        if not opened:
            return failure(opened.reason)
        return None

    assert open_gripper.documentation == "Open the gripper."
    ex = Executive([open_gripper], skills)
    ex.database.add(fact("running"))
    ex.database.add(fact("gripperClosed"))
    i = ex.post(achieve("gripperOpened"))
    assert ticks(ex, i, [0.0, 0.1]) == [RUNNING, RUNNING]
    assert ex.database.facts("gripperOpened") == []  # effects only once the body succeeded
    assert ticks(ex, i, [0.2]) == [SUCCESS]
    assert ex.database.facts("gripperOpened") == [fact("gripperOpened")]
    assert ex.database.facts("gripperClosed") == []
    assert skills.log.starts("gripper") == [("open",)]


def test_the_executive_tells_what_it_did_for_the_log() -> None:
    skills = FakeSkills({"gripper": fails("NOTHING_THERE", running=1)})

    @plan(achieve("grab"))
    def grab(b: Bindings) -> Body:
        """Grab."""
        grabbed = yield act("gripper", "pick")
        if not grabbed:
            return failure(grabbed.reason)
        return None

    ex = Executive([grab], skills)
    i = ex.post(achieve("grab"))
    ex.tick(1.0)
    ex.tick(2.0)
    events = ex.drain_events()
    assert [(e.time, e.intention, e.kind, e.where, e.what) for e in events] == [
        (1.0, i.id, "plan_started", "grab", "grab"),
        (1.0, i.id, "skill_started", "grab", "gripper"),
        (2.0, i.id, "skill_failed", "grab", "gripper"),
        (2.0, i.id, "plan_failed", "grab", "grab"),
    ]
    assert events[2].detail == "NOTHING_THERE"
    assert events[3].detail == "gripper failed: NOTHING_THERE"
    assert ex.drain_events() == []


def test_the_context_selects_the_plan_and_binds_its_variables() -> None:
    skills = FakeSkills({"move": succeeds()})
    machine, wp = Var[str]("MACHINE"), Var[str]("WP")

    @plan(achieve("goto", machine), context=[fact("waypointOf", machine, wp)])
    def goto_known(b: Bindings) -> Body:
        """Go to a machine whose way-point is known."""
        yield act("move", wp)
        return None

    @plan(achieve("goto", machine))
    def goto_unknown(b: Bindings) -> Body:
        """No way-point: fail."""
        return failure(f"{b[machine]} not seen yet")
        yield  # pragma: no cover - makes this a generator

    ex = Executive([goto_known, goto_unknown], skills)
    ex.database.add(fact("waypointOf", "C-BS", "C-BS-input"))
    known = ex.post(achieve("goto", "C-BS"))
    unknown = ex.post(achieve("goto", "C-DS"))
    ex.tick(0.0)
    assert (known.status, unknown.status) == (SUCCESS, FAILURE)
    assert skills.log.starts("move") == [("C-BS-input",)]
    assert unknown.outcome is not None and unknown.outcome.reason == "C-DS not seen yet"


def test_when_a_plan_fails_the_next_applicable_plan_is_tried() -> None:
    skills = FakeSkills({"fast": fails("blocked"), "slow": succeeds(running=1)})

    @plan(achieve("there"))
    def fast_way(b: Bindings) -> Body:
        """Try the short way."""
        moved = yield act("fast")
        if not moved:
            return failure(moved.reason)
        return None

    @plan(achieve("there"))
    def slow_way(b: Bindings) -> Body:
        """Take the long way."""
        yield act("slow")
        return None

    ex = Executive([fast_way, slow_way], skills)
    i = ex.post(achieve("there"))
    assert ticks(ex, i, [0.0, 1.0]) == [RUNNING, SUCCESS]
    assert skills.log.names() == ["start fast", "start slow"]
    assert ex.database.facts(PLAN_FAILED)[0].args[:2] == ("fast_way", "fast failed: blocked")


def test_no_applicable_plan_says_why() -> None:
    @plan(achieve("align", Var("M")), context=[fact("running")])
    def align(b: Bindings) -> Body:
        """Needs the game running."""
        yield act("align")
        return None

    ex = Executive([align], FakeSkills())
    a = ex.post(achieve("align", "C-CS1"))
    b = ex.post(achieve("fly"))
    ex.tick(0.0)
    assert a.outcome is not None and "its context does not hold" in a.outcome.reason
    assert b.outcome is not None and "no applicable plan for (fly)" in b.outcome.reason


def test_sub_goals_nest_and_a_retry_loop_reads_like_the_thesis_plans() -> None:
    """failSafeWaypoint: retry the way-point movement; succeeds on the third try."""
    skills = FakeSkills({"move_to_waypoint": fails_then_succeeds(2)})
    wp, retries = Var[str]("WP"), Var[int]("RETRIES")

    @plan(achieve("failSafeWaypoint", wp, retries))
    def fail_safe_waypoint(b: Bindings) -> Body:
        """Move to a way-point, retrying."""
        for _ in range(b[retries]):
            moved = yield act("move_to_waypoint", wp)
            if moved:
                return None
        yield assert_("moveToWayPoint", "failed")
        return failure("gave up")

    @plan(achieve("visit", wp))
    def visit(b: Bindings) -> Body:
        """Visit a way-point."""
        moved = yield achieve("failSafeWaypoint", wp, 10)
        if not moved:
            return failure(moved.reason)
        return None

    ex = Executive([fail_safe_waypoint, visit], skills)
    i = ex.post(achieve("visit", "Z10"))
    assert ticks(ex, i, [0.0]) == [SUCCESS]  # fakes answer at once: three tries in one tick
    assert skills.log.starts() == [("Z10",)] * 3
    assert ex.database.facts("moveToWayPoint") == []


# --- failures as facts ------------------------------------------------------------------------


def test_a_failed_skill_is_written_as_a_fact_with_what_where_and_when() -> None:
    skills = FakeSkills({"gripper": fails("nothing there", running=1)})

    @plan(achieve("grab", Var("M")))
    def grab(b: Bindings) -> Body:
        """Grab at a machine."""
        grabbed = yield act("gripper", "pick", Var("M"))
        if not grabbed:
            return failure(grabbed.reason)
        return None

    ex = Executive([grab], skills)
    ex.database.add(fact(ROBOT_POSE, 1.0, 2.0, 0.0))
    i = ex.post(achieve("grab", "C-BS"))
    assert ticks(ex, i, [5.0, 5.5]) == [RUNNING, FAILURE]
    [failed] = ex.database.facts(SKILL_FAILED)
    what, where, when = ("gripper", ("pick", "C-BS"), "nothing there"), "grab", 5.5
    assert failed.args == (*what, where, (1.0, 2.0, 0.0), when)
    [plan_failed] = ex.database.facts(PLAN_FAILED)
    assert plan_failed.args == ("grab", "gripper failed: nothing there", "grab", 5.5)


def test_a_skill_running_past_its_timeout_is_cancelled_and_recorded() -> None:
    skills = FakeSkills({"align": succeeds(running=100)})
    ex = Executive([], skills)
    i = ex.post(act("align", "C-CS1", timeout=3.0))
    assert ticks(ex, i, [0.0, 1.0, 2.0, 3.0]) == [RUNNING, RUNNING, RUNNING, FAILURE]
    assert skills.log.names() == ["start align", "cancel align"]
    [failed] = ex.database.facts(SKILL_FAILED)
    assert failed.args[0] == "align" and failed.args[2] == "timed out after 3 s"
    assert failed.args[4] is None  # no pose known
    assert skills.running_calls == 0


def test_a_skill_that_raises_fails_its_call() -> None:
    class Broken:
        def update(self, now: float) -> SkillState:
            raise ZeroDivisionError("bug")

        def cancel(self, now: float) -> None:
            return None

    skills = SkillTable({"broken": lambda args, now: Broken()})
    ex = Executive([], skills)
    i = ex.post(act("broken"))
    assert ticks(ex, i, [0.0]) == [FAILURE]
    assert i.outcome is not None and "skill raised ZeroDivisionError('bug')" in i.outcome.reason
    assert skills.running_calls == 0


def test_a_faulty_plan_body_fails_its_goal_and_the_executive_goes_on() -> None:
    @plan(achieve("crash"))
    def crash(b: Bindings) -> Body:
        """Raises."""
        yield assert_("before")
        raise RuntimeError("bug")

    @plan(achieve("spin"))
    def spin(b: Bindings) -> Body:
        """Loops without ever waiting."""
        while True:
            yield test("nothing")

    ex = Executive([crash, spin], FakeSkills())
    a, b = ex.post(achieve("crash")), ex.post(achieve("spin"))
    ex.tick(0.0)
    assert a.outcome is not None and "raised RuntimeError('bug')" in a.outcome.reason
    assert b.outcome is not None and "loops without waiting" in b.outcome.reason


# --- preserve and maintain ----------------------------------------------------------------


def test_preserve_fails_the_guarded_goal_as_soon_as_the_condition_goes() -> None:
    skills = FakeSkills({"gripper": succeeds(running=10)})

    @plan(achieve("gripperOpened"))
    def open_gripper(b: Bindings) -> Body:
        """Open the gripper."""
        yield act("gripper", "open")
        return None

    ex = Executive([open_gripper], skills)
    ex.database.add(fact("robotStatus", "running"))
    i = ex.post(achieve("gripperOpened") & preserve("robotStatus", "running"))
    assert ticks(ex, i, [0.0, 0.1]) == [RUNNING, RUNNING]
    ex.database.remove(fact("robotStatus", "running"))
    assert ticks(ex, i, [0.2]) == [FAILURE]
    assert i.outcome is not None
    assert i.outcome.reason == "preserved condition (robotStatus running) no longer holds"
    assert skills.log.names() == ["start gripper", "cancel gripper"]


def test_maintain_interrupts_the_intention_restores_the_condition_and_resumes_it() -> None:
    """(& (! (robotPositioned 10 20 0)) (% (battery_ok))): the battery drops while driving."""
    skills = FakeSkills({"drive": succeeds(running=3), "recharge": succeeds(running=1)})

    @plan(achieve("robotPositioned", X, Y, THETA), asserts=[fact("robotPositioned", X, Y, THETA)])
    def drive_to(b: Bindings) -> Body:
        """Drive to a pose."""
        driven = yield act("drive", X, Y, THETA)
        if not driven:
            return failure(driven.reason)
        return None

    @plan(achieve("battery_ok"), asserts=[fact("battery_ok")])
    def recharge(b: Bindings) -> Body:
        """Go and recharge."""
        yield act("recharge")
        return None

    ex = Executive([drive_to, recharge], skills)
    ex.database.add(fact("battery_ok"))
    i = ex.post(achieve("robotPositioned", 10.0, 20.0, 0.0) & maintain("battery_ok"))
    assert ticks(ex, i, [0.0, 1.0]) == [RUNNING, RUNNING]
    assert skills.log.names() == ["start drive"]

    ex.database.remove(fact("battery_ok"))  # the battery level drops below 20 %
    assert ticks(ex, i, [2.0]) == [RUNNING]
    assert skills.log.names() == ["start drive", "cancel drive", "start recharge"]
    assert ticks(ex, i, [3.0]) == [RUNNING]  # recharging; its effect restores battery_ok
    assert ex.database.holds(fact("battery_ok")) is not None
    assert skills.log.names()[-1] == "start drive"  # resumed in the same tick
    assert ticks(ex, i, [4.0, 5.0, 6.0]) == [RUNNING, RUNNING, SUCCESS]
    assert skills.log.starts("drive") == [(10.0, 20.0, 0.0)] * 2
    assert ex.database.holds(fact("robotPositioned", 10.0, 20.0, 0.0)) is not None


def test_maintain_fails_when_the_condition_cannot_be_restored() -> None:
    skills = FakeSkills({"drive": succeeds(running=5), "recharge": fails("no charger")})

    @plan(achieve("battery_ok"))
    def recharge(b: Bindings) -> Body:
        """Go and recharge."""
        charged = yield act("recharge")
        if not charged:
            return failure(charged.reason)
        return None

    ex = Executive([recharge], skills)
    i = ex.post(act("drive") & maintain("battery_ok"))
    assert ticks(ex, i, [0.0]) == [FAILURE]
    assert i.outcome is not None
    assert i.outcome.reason == "could not maintain (battery_ok): recharge failed: no charger"
    assert skills.running_calls == 0


# --- task graph -----------------------------------------------------------------------------


def test_intentions_run_concurrently_and_talk_through_the_database() -> None:
    skills = FakeSkills({"drive": succeeds(running=2), "scan": succeeds(running=0)})

    @plan(achieve("delivered"))
    def deliver(b: Bindings) -> Body:
        """Drive, then wait until the watcher saw the machine ready."""
        yield act("drive")
        ready = yield wait("machine_ready", WHERE, timeout=10.0)
        if not ready:
            return failure(ready.reason)
        yield assert_("delivered_at", WHERE)
        return None

    @plan(achieve("watched"))
    def watch(b: Bindings) -> Body:
        """Scan three times, then announce the machine."""
        for _ in range(3):
            yield act("scan")
            yield wait(timeout=1.0)
        yield assert_("machine_ready", "C-DS")
        return None

    ex = Executive([deliver, watch], skills)
    a, b = ex.post(achieve("delivered"), "deliver"), ex.post(achieve("watched"), "watch")
    history = []
    for t in range(6):
        ex.tick(float(t))
        history.append((a.status, b.status))
    assert history == [
        (RUNNING, RUNNING),
        (RUNNING, RUNNING),
        (RUNNING, RUNNING),  # deliver now waits for the watcher
        (RUNNING, SUCCESS),  # the watcher asserts after deliver ran in this tick
        (SUCCESS, SUCCESS),  # deliver sees the fact at its next tick
        (SUCCESS, SUCCESS),
    ]
    assert ex.intentions == []
    assert ex.database.facts("delivered_at") == [fact("delivered_at", "C-DS")]
    assert [n.split()[1] for n in skills.log.names()] == ["drive", "scan", "scan", "scan"]


def test_dropping_an_intention_cancels_its_skill() -> None:
    skills = FakeSkills({"drive": succeeds(running=10)})
    ex = Executive([], skills)
    i = ex.post(act("drive"), "drive")
    ex.tick(0.0)
    assert [x.name for x in ex.intentions] == ["drive"]
    ex.drop(i)
    assert ex.intentions == [] and i.status is FAILURE
    assert skills.log.names() == ["start drive", "cancel drive"]
