"""Messages <-> JSON and one-line text, as the command line shows them.

JSON uses protobuf's JSON mapping with the .proto field names and enum value names.
"""

from __future__ import annotations

import json
from typing import Any

from google.protobuf import json_format, text_format
from google.protobuf.message import Message

from wireformat.errors import MissingRequiredFields, UsageError
from wireformat.registry import missing_fields


def to_json_dict(message: Message) -> dict[str, Any]:
    return json_format.MessageToDict(message, preserving_proto_field_name=True)


def from_json(text: str, message: Message) -> Message:
    """Fill ``message`` from JSON text; raises UsageError with the reason on bad input."""
    try:
        json_format.Parse(text, message)
    except (json_format.ParseError, json.JSONDecodeError) as exc:
        raise UsageError(f"bad JSON for {message.DESCRIPTOR.full_name}: {exc}") from None
    if not message.IsInitialized():
        raise MissingRequiredFields(
            f"{message.DESCRIPTOR.full_name} lacks required fields: {missing_fields(message)}"
        )
    return message


def one_line(message: Message) -> str:
    """The message's fields in protobuf text format on one line."""
    return text_format.MessageToString(message, as_one_line=True)
