"""The committed generated protobuf code is what protos/generate.py produces now."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.conftest import UNIT

ROOT = Path(__file__).resolve().parent.parent


def test_generated_code_is_up_to_date() -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "protos" / "generate.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120 * UNIT,
    )
    assert done.returncode == 0, done.stderr
