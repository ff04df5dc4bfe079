"""Generate the Python message modules and typed stubs from the .proto files in this folder.

Usage (from the project root):

    python protos/generate.py            # (re)write wireformat/msgs/<package>/*_pb2.py(i)
    python protos/generate.py --check    # exit 1 if the committed generated code is stale

Each sub-folder of ``protos/`` is one protobuf package (``llsf_msgs``, ``llsf_log_msgs``, ...).
Files import each other by bare file name (``import "Team.proto";``) exactly as the referee box's
own message folder does, so a folder can be swapped for the refbox's ``src/msgs``. protoc then
emits top-level imports (``import Team_pb2``); we rewrite them to package-relative imports so
that the generated code lives inside ``wireformat.msgs`` without touching ``sys.path``.
"""

from __future__ import annotations

import argparse
import filecmp
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROTO_DIR = ROOT / "protos"
OUT_DIR = ROOT / "wireformat" / "msgs"

_IMPORT_RE = re.compile(r"^import (\w+_pb2)( as \w+)?$", re.MULTILINE)


def _packages() -> list[Path]:
    return sorted(p for p in PROTO_DIR.iterdir() if p.is_dir() and any(p.glob("*.proto")))


def _module_owner() -> dict[str, str]:
    """Map each generated module name (``Team_pb2``) to the package folder that defines it."""
    owner: dict[str, str] = {}
    for pkg in _packages():
        for proto in pkg.glob("*.proto"):
            module = proto.stem + "_pb2"
            if module in owner:
                raise SystemExit(f"proto file name {proto.name} is used by two packages")
            owner[module] = pkg.name
    return owner


def _rewrite_imports(text: str, owner: dict[str, str]) -> str:
    def replace(match: re.Match[str]) -> str:
        module, alias = match.group(1), match.group(2) or ""
        if module not in owner:
            return match.group(0)
        return f"from wireformat.msgs.{owner[module]} import {module}{alias}"

    return _IMPORT_RE.sub(replace, text)


def mypy_plugin() -> str:
    """Path of mypy-protobuf's protoc-gen-mypy: beside this Python's scripts first (a venv's
    python called by its full path has no venv on PATH), else wherever PATH finds it."""
    name = "protoc-gen-mypy.exe" if sys.platform == "win32" else "protoc-gen-mypy"
    folders = [sysconfig.get_path("scripts"), str(Path(sys.executable).parent)]
    for folder in folders:
        candidate = Path(folder) / name
        if candidate.is_file():
            return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise SystemExit(f"{name} not found: install the dev extras (mypy-protobuf)")
    return found


def generate(out_dir: Path) -> None:
    """Run protoc for every package folder and write the post-processed modules to out_dir."""
    owner = _module_owner()
    include_paths = [f"-I{pkg}" for pkg in _packages()]
    for pkg in _packages():
        target = out_dir / pkg.name
        target.mkdir(parents=True, exist_ok=True)
        protos = sorted(str(p) for p in pkg.glob("*.proto"))
        args = [
            sys.executable,
            "-m",
            "grpc_tools.protoc",
            f"--plugin=protoc-gen-mypy={mypy_plugin()}",
            *include_paths,
            f"--python_out={target}",
            f"--mypy_out={target}",
            *protos,
        ]
        done = subprocess.run(args, capture_output=True, text=True, check=False)
        # protoc warns that files without a syntax line default to proto2: that is intended.
        noise = ("No edition or syntax specified", "absl::InitializeLog", "Writing mypy to")
        for line in done.stderr.splitlines():
            if not any(n in line for n in noise):
                print(line, file=sys.stderr)
        if done.returncode != 0:
            raise SystemExit(f"protoc failed for {pkg.name}")
        for path in sorted(target.glob("*_pb2.py*")):
            path.write_text(_rewrite_imports(path.read_text(), owner))
        (target / "__init__.py").write_text(
            f'"""Generated protobuf modules of package {pkg.name} (see protos/generate.py)."""\n'
        )


def _stale_files(fresh: Path) -> list[str]:
    stale: list[str] = []
    for pkg in _packages():
        a, b = fresh / pkg.name, OUT_DIR / pkg.name
        names = {p.name for p in a.glob("*")} | {p.name for p in b.glob("*")}
        for name in sorted(names):
            if name == "__pycache__":
                continue
            pa, pb = a / name, b / name
            if not (pa.exists() and pb.exists() and filecmp.cmp(pa, pb, shallow=False)):
                stale.append(f"{pkg.name}/{name}")
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--check", action="store_true", help="only compare with the committed code; exit 1 if stale"
    )
    args = parser.parse_args(argv)
    if args.check:
        with tempfile.TemporaryDirectory() as tmp:
            generate(Path(tmp))
            stale = _stale_files(Path(tmp))
        if stale:
            print("generated code is stale; run: python protos/generate.py", file=sys.stderr)
            for name in stale:
                print(f"  {name}", file=sys.stderr)
            return 1
        print("generated code is up to date")
        return 0
    for pkg in _packages():
        shutil.rmtree(OUT_DIR / pkg.name, ignore_errors=True)
    generate(OUT_DIR)
    print(f"generated {len(_packages())} packages into {OUT_DIR.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
