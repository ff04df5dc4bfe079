"""The committed generated protobuf code is what protos/generate.py produces now."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import UNIT

ROOT = Path(__file__).resolve().parent.parent


def test_generated_code_is_up_to_date(tmp_path: Path) -> None:
    # PATH leads nowhere: the generator must find protoc-gen-mypy beside this Python, as when a
    # venv's python is called by its full path without the venv on PATH.
    env = dict(os.environ, PATH=str(tmp_path))
    done = subprocess.run(
        [sys.executable, str(ROOT / "protos" / "generate.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120 * UNIT,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert "up to date" in done.stdout
