"""Wire-format benchmark: frames/s for encode+decode, plain and AES-128-CBC, against bare protobuf.

Run: ``python benchmarks/bench_wire.py [--seconds S]``. Everything is measured in this process,
one core, so the ratios are comparable across machines even where absolute figures are not.
Targets (issue 2): plain framing at most 1.5x the time of bare SerializeToString+ParseFromString;
AES-128-CBC at least 50,000 frames/s encode+decode.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from google.protobuf.message import Message

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, GameState_pb2, Pose2D_pb2, Team_pb2


def sample_beacon() -> BeaconSignal_pb2.BeaconSignal:
    msg = BeaconSignal_pb2.BeaconSignal(
        seq=4711, team_name="Carologistics", peer_name="R-1", number=1
    )
    msg.time.sec, msg.time.nsec = 1450000000, 250000000
    msg.team_color = Team_pb2.CYAN
    msg.pose.CopyFrom(Pose2D_pb2.Pose2D(x=1.5, y=2.25, ori=0.7))
    msg.pose.timestamp.sec, msg.pose.timestamp.nsec = 1450000000, 0
    return msg


def sample_game_state() -> GameState_pb2.GameState:
    msg = GameState_pb2.GameState(
        state=GameState_pb2.GameState.RUNNING,
        phase=GameState_pb2.GameState.EXPLORATION,
        points_cyan=8,
        team_cyan="Carologistics",
        points_magenta=0,
        team_magenta="GRIPS",
    )
    msg.game_time.sec, msg.game_time.nsec = 125, 500000000
    return msg


def rate(fn: Callable[[], None], seconds: float) -> float:
    """Calls per second of fn, best of three rounds of about seconds/3 each."""
    n = 1000
    while True:  # calibrate a batch size of about 20 ms
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt > 0.02:
            break
        n *= 2
    batch = n
    best = 0.0
    for _ in range(3):
        count, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds / 3:
            for _ in range(batch):
                fn()
            count += batch
        best = max(best, count / (time.perf_counter() - t0))
    return best


def bench(name: str, msg: Message, seconds: float) -> dict[str, float]:
    cls = type(msg)
    plain = MessageCodec()
    cbc = MessageCodec(crypto=CryptoSettings("randomkey", Cipher.AES_128_CBC))

    def bare() -> None:
        cls().ParseFromString(msg.SerializeToString())

    def framed_plain() -> None:
        plain.decode(plain.encode(msg))

    def framed_cbc() -> None:
        cbc.decode(cbc.encode(msg))

    r_bare = rate(bare, seconds)
    r_plain = rate(framed_plain, seconds)
    r_cbc = rate(framed_cbc, seconds)
    print(
        f"{name:<13} bare protobuf {r_bare:>10,.0f}/s | plain frames {r_plain:>10,.0f}/s "
        f"(overhead {r_bare / r_plain:4.2f}x) | aes-128-cbc {r_cbc:>9,.0f}/s "
        f"({r_bare / r_cbc:4.1f}x)"
    )
    return {"bare": r_bare, "plain": r_plain, "cbc": r_cbc}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.5, help="time per measurement")
    args = parser.parse_args()
    print("encode+decode round trips per second, one core (higher is better)")
    results = {
        "BeaconSignal": bench("BeaconSignal", sample_beacon(), args.seconds),
        "GameState": bench("GameState", sample_game_state(), args.seconds),
    }
    worst_overhead = max(r["bare"] / r["plain"] for r in results.values())
    slowest_cbc = min(r["cbc"] for r in results.values())
    print(
        f"plain framing overhead (worst): {worst_overhead:.2f}x   target <= 1.50x   "
        f"{'OK' if worst_overhead <= 1.5 else 'MISSED'}"
    )
    print(
        f"aes-128-cbc frames/s (slowest): {slowest_cbc:,.0f}   target >= 50,000   "
        f"{'OK' if slowest_cbc >= 50_000 else 'MISSED'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
