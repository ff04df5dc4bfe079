"""Wire messages the wireformat tests share: the golden frames of the real C++ protobuf_comm
library (spec/wire-vectors.json) with the message each one carries, and a running GameState."""

from __future__ import annotations

import json
from typing import Any

from google.protobuf import json_format
from google.protobuf.message import Message

from tests.conftest import SPEC
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.registry import default_registry

VECTORS = json.loads((SPEC / "wire-vectors.json").read_text())
FRAMES = VECTORS["vectors"]
REGISTRY = default_registry()


def message_of(vector: dict[str, Any]) -> Message:
    cls = REGISTRY.by_name(vector["message_type"])
    return json_format.ParseDict(vector["fields"], cls())


def game_state(sec: int) -> GameState_pb2.GameState:
    msg = GameState_pb2.GameState(
        state=GameState_pb2.GameState.RUNNING, phase=GameState_pb2.GameState.EXPLORATION
    )
    msg.game_time.sec, msg.game_time.nsec = sec, 0
    return msg
