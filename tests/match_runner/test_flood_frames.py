"""``rcll flood``'s pure parts: the hostile frames, the predictions, the probes, the verdict."""

from __future__ import annotations

import json
import random
from collections import Counter
from pathlib import Path

from match_runner.flood.frames import (
    STREAM_ENDING,
    FrameMaker,
    Kind,
    predict_datagram,
    predict_stream,
)
from match_runner.flood.probe import transport_stats, udp_state
from match_runner.flood.send import STALL_KINDS, expected_stall_drops, stream_plans
from match_runner.flood.services import UNEXPECTED
from match_runner.flood.verdict import EITHER, compare
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher
from wireformat.frame import MAX_DATAGRAM

UDP = UNEXPECTED["refbox-udp"]
KEYED = MessageCodec(crypto=CryptoSettings("randomkey", Cipher.AES_128_CBC))


def test_a_seed_gives_the_same_frames() -> None:
    def frames(seed: int) -> list[bytes]:
        maker = FrameMaker(random.Random(seed), UDP, key="randomkey")
        return [f.data for f in maker.frames(200)]

    assert frames(3) == frames(3)
    assert frames(3) != frames(4)


def test_every_kind_in_equal_shares_and_plaintext_only_on_a_keyed_channel() -> None:
    keyed = FrameMaker(random.Random(0), UDP, key="randomkey")
    plain = FrameMaker(random.Random(0), UDP)
    assert Counter(f.kind for f in keyed.frames(800)) == Counter({k: 100 for k in Kind})
    assert Kind.PLAINTEXT not in plain.kinds


def test_what_each_kind_does_to_a_keyed_channel() -> None:
    maker = FrameMaker(random.Random(1), UDP, key="randomkey")
    by_kind: dict[Kind, Counter[str]] = {k: Counter() for k in Kind}
    for _ in range(300):
        for kind in Kind:
            p = predict_datagram(KEYED, maker.make(kind).data)
            by_kind[kind].update(p.drops if not p.received else {"accepted": 1})
    assert by_kind[Kind.UNEXPECTED] == {"accepted": 300}
    assert set(by_kind[Kind.PLAINTEXT]) == {"CryptoModeMismatch"}
    assert by_kind[Kind.RANDOM]["accepted"] == 0
    assert by_kind[Kind.TRUNCATED]["accepted"] == 0
    assert by_kind[Kind.UNKNOWN]["accepted"] == 0
    # a wrong key mostly fails the padding (255/256); what passes is garbage, dropped later
    assert by_kind[Kind.WRONG_KEY]["accepted"] == 0
    assert by_kind[Kind.WRONG_KEY]["DecryptionError"] > 250


def test_oversized_datagrams_exceed_the_limit_or_lie_in_the_header() -> None:
    maker = FrameMaker(random.Random(2), UDP)
    for _ in range(200):
        data = maker.make(Kind.OVERSIZED).data
        size = int.from_bytes(data[4:8], "big")
        assert len(data) > MAX_DATAGRAM or size != len(data) - 8
        assert predict_datagram(MessageCodec(), data).received == 0


def test_each_tcp_connection_counts_once_per_frame() -> None:
    maker = FrameMaker(random.Random(5), UNEXPECTED["refbox-tcp"], stream=True)
    codec = MessageCodec()
    total = 0
    for plan in stream_plans(maker, 3000, 50):
        assert plan[-1].kind in STREAM_ENDING
        assert all(f.kind not in STREAM_ENDING for f in plan[:-1])
        p = predict_stream(codec, [b"".join(f.data for f in plan)])
        # every in-stream frame is taken or dropped, and the ending one is one drop
        assert p.received + sum(p.drops.values()) == len(plan)
        total += len(plan)
    assert total == 3000


def test_a_prediction_does_not_depend_on_how_the_bytes_arrive() -> None:
    maker = FrameMaker(random.Random(6), UNEXPECTED["simulator-robots"], stream=True)
    codec = MessageCodec()
    for plan in stream_plans(maker, 500, 20):
        data = b"".join(f.data for f in plan)
        whole = predict_stream(codec, [data])
        pieces = predict_stream(codec, [data[i : i + 7] for i in range(0, len(data), 7)])
        assert (whole.received, whole.drops) == (pieces.received, pieces.drops)


def test_stalling_peers_over_the_cap_are_refused() -> None:
    in_turn = [STALL_KINDS[i % 3] for i in range(200)]
    p = expected_stall_drops(in_turn, 127)
    assert p.drops == {"ResourceLimit": 73, EITHER: 42}  # 127 accepted, every third half
    assert expected_stall_drops(in_turn[:6], 127).drops == {EITHER: 2}
    # one that did not connect is no staller: the kinds are those that did, in their order
    assert expected_stall_drops(["silent", "never-reads", "half-header"], 2).drops == {
        "ResourceLimit": 1
    }


def test_compare_allows_either_kind_for_the_half_headers() -> None:
    want = Counter({"ResourceLimit": 3, EITHER: 2, "LengthMismatch": 1})
    assert (
        compare(want, Counter({"ResourceLimit": 4, "TruncatedFrame": 1, "LengthMismatch": 1})) == []
    )
    assert compare(want, Counter({"ResourceLimit": 5, "LengthMismatch": 1})) == []
    assert compare(want, Counter({"ResourceLimit": 4, "LengthMismatch": 1}))
    assert compare(want, Counter({"ResourceLimit": 5, "LengthMismatch": 2}))


def test_udp_state_reads_the_kernel_table(tmp_path: Path) -> None:
    table = tmp_path / "udp"
    table.write_text(
        "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  "
        "timeout inode ref pointer drops\n"
        "  12: 00000000:15B9 00000000:0000 07 00000000:00000A00 00:00000000 00000000     0 "
        "       0 12345 2 0000000000000000 17\n"
    )
    assert udp_state(0x15B9, table) is not None
    state = udp_state(0x15B9, table)
    assert state is not None and (state.rx_queue, state.drops) == (0xA00, 17)
    assert udp_state(4444, table) is None


def test_transport_stats_takes_the_last_line_per_socket(tmp_path: Path) -> None:
    log = tmp_path / "x.log.jsonl"
    lines = [
        {"event": "transport stats", "socket": "tcp:1", "received": 1, "final": False},
        {"event": "something else"},
        {"event": "transport stats", "socket": "tcp:1", "received": 5, "final": True},
        {"event": "transport stats", "socket": "udp:2", "received": 7, "final": False},
    ]
    log.write_text("\n".join(json.dumps(line) for line in lines) + "\nnot json\n")
    assert transport_stats(log)["tcp:1"]["received"] == 5
    assert set(transport_stats(log, final_only=True)) == {"tcp:1"}
    assert transport_stats(tmp_path / "missing") == {}
