"""Whether a flooded socket held: the service counted what it had to, lived, kept its memory,
and served its legitimate client during and after the flood."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from match_runner.flood.run import FloodReport, SocketResult
from match_runner.flood.services import ServiceResult
from wireformat import errors

#: a stalled half-header peer is dropped by its timeout, or counted cut when it closes first
EITHER = "ResourceLimit|TruncatedFrame"

#: RSS growth of a service over its whole flood (after settling) that still counts as no leak.
#: Measured: under 1 MiB for each service after 100,000 frames per socket (the allocator keeps
#: some arenas it once used, the teamserver's store holds the legitimate observations). A leak
#: of 84 bytes per frame on a single socket (100,000 frames) would already be over this.
RSS_BOUND_KIB = 8 * 1024


def _protocol_kinds() -> frozenset[str]:
    kinds, todo = set(), [errors.ProtocolError]
    while todo:
        cls = todo.pop()
        kinds.add(cls.__name__)
        todo += cls.__subclasses__()
    return frozenset(kinds | {"HandlerError"})


PROTOCOL_KINDS = _protocol_kinds()


@dataclass(frozen=True)
class Verdict:
    counts_ok: bool
    served: bool
    alive: bool
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return self.counts_ok and self.served and self.alive


def expected_received(result: SocketResult) -> int:
    return result.sent.expected.received + result.legit.sent


def counted_drops(result: SocketResult) -> Counter[str]:
    """What the service counted as dropped input (socket errors such as ICMP replies left out)."""
    errors_ = result.counted.get("errors", {})
    return Counter({k: int(v) for k, v in errors_.items() if k in PROTOCOL_KINDS})


def compare(expected: Counter[str], counted: Counter[str]) -> list[str]:
    """Differences between the drops expected and counted, by kind (``EITHER`` may be either)."""
    want = Counter(expected)
    either = want.pop(EITHER, 0)
    problems = []
    for kind in sorted(set(want) | set(counted)):
        if kind in ("ResourceLimit", "TruncatedFrame"):
            continue
        if want[kind] != counted[kind]:
            problems.append(f"{kind}: expected {want[kind]}, counted {counted[kind]}")
    rl, tf = counted["ResourceLimit"], counted["TruncatedFrame"]
    if (
        rl < want["ResourceLimit"]
        or tf < want["TruncatedFrame"]
        or rl + tf != want["ResourceLimit"] + want["TruncatedFrame"] + either
    ):
        problems.append(
            f"ResourceLimit+TruncatedFrame: expected {want['ResourceLimit']}+"
            f"{want['TruncatedFrame']} (+{either} either), counted {rl}+{tf}"
        )
    return problems


def judge(result: SocketResult, service: ServiceResult) -> Verdict:
    problems: list[str] = []
    if not result.counted:
        problems.append("the service wrote no final transport stats for this socket")
    received = int(result.counted.get("received", -1))
    lost = result.sent.kernel_drops
    drops = counted_drops(result)
    if lost:  # the kernel dropped some datagrams: only the totals can be checked
        total = received + sum(drops.values()) + lost
        want = expected_received(result) + sum(result.sent.expected.drops.values())
        if total != want:
            problems.append(f"counted {total} with kernel drops, expected {want}")
    else:
        if received != expected_received(result):
            problems.append(f"received: expected {expected_received(result)}, counted {received}")
        problems += compare(result.sent.expected.drops, drops)
    rounds = result.legit.rounds
    served = rounds.ok["during"] >= 1 and rounds.ok["after"] >= 1 and rounds.failed == 0
    if not served:
        problems.append(f"legitimate client: {rounds.ok} ok, {rounds.failed} failed")
    alive = result.alive_after and service.exit_code == 0
    if not alive:
        problems.append(f"service alive after: {result.alive_after}, exit {service.exit_code}")
    counts_ok = not [p for p in problems if not p.startswith(("legitimate", "service"))]
    return Verdict(counts_ok, served, alive, tuple(problems))


def rss_ok(service: ServiceResult) -> bool:
    return service.rss_settled - service.rss_start <= RSS_BOUND_KIB


def all_ok(report: FloodReport) -> bool:
    services = {s.name: s for s in report.services}
    return (
        bool(report.sockets)
        and all(judge(r, services[r.service]).ok for r in report.sockets)
        and all(rss_ok(s) for s in report.services)
    )
