"""Mutation testing of the rule and format modules with mutmut (outside CI).

    python tools/mutation.py                  # every target below
    python tools/mutation.py wireformat/crypto.py physics_sim/link.py   # some targets only

It copies the working tree (tracked and untracked, not ignored files) to a scratch folder, appends
a ``[tool.mutmut]`` table built from ``TARGETS`` to the copy's pyproject.toml, runs ``mutmut run``
there under ``nice`` and prints the score of each target. A surviving mutant must be killed by a
test or explained, one line each, in docs/mutation-survivors.md; the command exits 1 while a
survivor is neither. Needs the dev extras (``pip install -e ".[dev]"``).

To add a module: append a ``Target`` with its file, the test folders that judge it and, if only
part of the file holds rules, the functions to mutate. A run uses the test folders of the targets
it mutates (the team layer's tests are not run for a mutant of the wire format, and back).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SURVIVORS_DOC = ROOT / "docs" / "mutation-survivors.md"
#: The packages the tests import; all are copied so that the tests use the scratch copy.
PACKAGES = (
    "wireformat",
    "field_model",
    "refbox_emulator",
    "physics_sim",
    "rcll_cli",
    "match_runner",
    "teamserver",
    "robot_agent",
)
WIRE, REFBOX, SIM = ("tests/wireformat",), ("tests/refbox_emulator",), ("tests/physics_sim",)
TEAMSERVER, AGENT = ("tests/teamserver",), ("tests/robot_agent",)
#: Network tests repeat the unit tests' rules through sockets, and tests that start a program as a
#: subprocess do not see the mutants; leaving them out keeps a run short and its verdicts free of
#: timing on a loaded machine. The light classifier's held-out image tests judge a trained model,
#: not a rule a one-line mutant could break (the executive's and schedulers' tests do not reach it).
PYTEST_ARGS = (
    "-m",
    "not network and not e2e",
    "--ignore=tests/refbox_emulator/test_referee_cli.py",
    "--ignore=tests/teamserver/test_settings_cli.py",
    "--ignore=tests/robot_agent/test_agent_process.py",
    "--ignore=tests/robot_agent/vision",
    "--deselect=tests/wireformat/test_cli.py::test_module_and_rcll_entry_points",
    "--deselect=tests/wireformat/test_cli.py::test_sniff_prints_udp_and_tcp_messages",
    "-p",
    "no:cacheprovider",
    # mutants run in parallel: no session may remove another's temporary folders (pytest keeps
    # only the newest three by default, and a removed tmp_path would count as a kill)
    "-o",
    "tmp_path_retention_count=1000000",
    "-q",
)
#: Verdicts that mean the tests noticed the mutant. A timeout is mutmut's CPU-time limit (15x
#: the tests' own time): the mutant made a test loop or hang, which a test run would report.
DETECTED = frozenset({"killed", "timeout", "segfault"})


@dataclass(frozen=True)
class Target:
    """A source file to mutate, the test folders that judge its mutants (each mutant runs only
    the tests there that reach its function); ``functions`` limits it (``Class.method`` or
    ``function``)."""

    path: str
    tests: tuple[str, ...]
    functions: tuple[str, ...] = ()

    @property
    def module(self) -> str:
        return self.path.removesuffix(".py").replace("/", ".")

    def mutant_globs(self) -> list[str]:
        """mutmut's names for this target's mutants (``mod.x_func__mutmut_3``,
        ``mod.xǁClassǁmethod__mutmut_3``)."""
        if not self.functions:
            return [f"{self.module}.*"]
        globs = []
        for name in self.functions:
            cls, _, func = name.rpartition(".")
            mangled = f"x\u01c1{cls}\u01c1{func}" if cls else f"x_{func}"
            globs.append(f"{self.module}.{mangled}__mutmut_*")
        return globs

    def owns(self, mutant: str) -> bool:
        return any(fnmatch.fnmatchcase(mutant, g) for g in self.mutant_globs())


TARGETS = (
    Target("wireformat/codec.py", WIRE),
    Target("wireformat/crypto.py", WIRE),
    Target("wireformat/frame.py", WIRE),
    Target("refbox_emulator/scoring.py", REFBOX),
    Target("refbox_emulator/delivery.py", REFBOX),
    Target("refbox_emulator/exploration.py", REFBOX),
    Target("refbox_emulator/machines.py", REFBOX),
    # The gripper rules live in the world: which point, tolerance, outcome, where a workpiece falls.
    Target(
        "physics_sim/world.py",
        SIM,
        ("World._target", "World._finish_grip", "World._drop", "World._grip_result"),
    ),
    Target("physics_sim/lidar.py", SIM),
    Target("physics_sim/link.py", SIM),
    # The team layer's rules: the knowledge base, the schedulers, the plan executive.
    Target("teamserver/knowledge.py", TEAMSERVER),
    Target("teamserver/schedulers/exploration.py", TEAMSERVER),
    Target("teamserver/schedulers/random_baseline.py", TEAMSERVER),
    Target("teamserver/schedulers/production.py", TEAMSERVER),
    Target("robot_agent/executive/kernel.py", AGENT),
    Target("robot_agent/executive/goals.py", AGENT),
    Target("robot_agent/executive/steps.py", AGENT),
    Target("robot_agent/executive/plans.py", AGENT),
)


def _copy_tree(dest: Path) -> None:
    listed = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for old in dest.iterdir() if dest.exists() else []:
        if old.name != "mutants":  # mutmut's results: kept for --survivors
            shutil.rmtree(old) if old.is_dir() else old.unlink()
    for raw in listed:
        rel = raw.decode()
        src = ROOT / rel
        if rel and src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


def _toml_list(items: list[str] | tuple[str, ...]) -> str:
    return "[" + ", ".join(json.dumps(i) for i in items) + "]"


def _test_dirs(targets: list[Target]) -> list[str]:
    """The test folders of the chosen targets, each once, in their order."""
    return list(dict.fromkeys(d for t in targets for d in t.tests))


def _mutmut_table(targets: list[Target]) -> str:
    return (
        "\n[tool.mutmut]\n"
        f"source_paths = {_toml_list(PACKAGES)}\n"
        f"only_mutate = {_toml_list([t.path for t in targets])}\n"
        f"pytest_add_cli_args = {_toml_list(PYTEST_ARGS)}\n"
        f"pytest_add_cli_args_test_selection = {_toml_list(_test_dirs(targets))}\n"
        "use_git_change_detection = false\n"
    )


def _justified() -> set[str]:
    """Mutant names explained in docs/mutation-survivors.md (lines starting ``- `name```)."""
    names = set()
    for line in SURVIVORS_DOC.read_text().splitlines() if SURVIVORS_DOC.exists() else []:
        if line.startswith("- `"):
            names.add(line[3:].split("`", 1)[0])
    return names


def _results(work: Path, targets: list[Target]) -> dict[str, dict[str, str]]:
    """Per target path: mutant name -> mutmut status (from ``mutmut results --all true``)."""
    listed = subprocess.run(
        [sys.executable, "-m", "mutmut", "results", "--all", "true"],
        cwd=work,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    statuses = {}
    for line in listed.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep:
            statuses[name] = status
    return {t.path: {n: s for n, s in sorted(statuses.items()) if t.owns(n)} for t in targets}


def _not_killed(work: Path, targets: list[Target]) -> list[str]:
    statuses = _results(work, targets).values()
    return [n for st in statuses for n, s in st.items() if s not in DETECTED]


def _run(work: Path, targets: list[Target], jobs: int, survivors: bool) -> None:
    rerun = _not_killed(work, targets) if survivors else []
    if not survivors:
        shutil.rmtree(work / "mutants", ignore_errors=True)
    _copy_tree(work)
    with (work / "pyproject.toml").open("a") as f:
        f.write(_mutmut_table(targets))
    (work / "tmp").mkdir(exist_ok=True)  # temporary folders of this run only (see PYTEST_ARGS)
    env = dict(os.environ, HYPOTHESIS_PROFILE="mutation", PYTHONPATH="", TMPDIR=str(work / "tmp"))
    env.setdefault("RCLL_SHARED", str(ROOT.parent / "shared"))
    cmd = ["nice", "-n", "19", sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs)]
    names = rerun or [g for t in targets for g in t.mutant_globs()]
    subprocess.run([*cmd, *names], cwd=work, env=env, check=False)
    if survivors:  # mutants of functions changed since the last run have no verdict yet
        fresh = [n for n in _not_killed(work, targets) if n not in rerun]
        if fresh:
            subprocess.run([*cmd, *fresh], cwd=work, env=env, check=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="*", help="paths of TARGETS to run (default: all)")
    parser.add_argument(
        "--workdir", type=Path, default=Path(tempfile.gettempdir()) / "rcll-fleet-mutation"
    )
    parser.add_argument("--jobs", type=int, default=2, help="mutants run at once")
    parser.add_argument("--report-only", action="store_true", help="read the last run's results")
    parser.add_argument(
        "--survivors",
        action="store_true",
        help="rerun only the last run's surviving mutants (after adding tests); new and changed "
        "functions are mutated afresh",
    )
    args = parser.parse_args(argv)
    chosen = [t for t in TARGETS if not args.targets or t.path in args.targets]
    if unknown := set(args.targets) - {t.path for t in TARGETS}:
        parser.error(f"not a target: {', '.join(sorted(unknown))}")
    if not args.report_only:
        _run(args.workdir, chosen, args.jobs, args.survivors)
    results = _results(args.workdir, chosen)
    justified = _justified()
    unexplained = 0
    print(f"\n{'target':34} {'mutants':>7} {'killed':>6} {'survived':>8} {'justified':>9} score")
    for path, statuses in results.items():
        survivors = [n for n, s in statuses.items() if s not in DETECTED]
        explained = [n for n in survivors if n in justified]
        unexplained += len(survivors) - len(explained)
        total, left = len(statuses), len(survivors)
        score = f"{100 * (total - left) / total:5.1f}%" if total else "  -"
        print(f"{path:34} {total:7} {total - left:6} {left:8} {len(explained):9} {score}")
        for name in survivors:
            if name not in justified:
                print(f"    {statuses[name]:10} {name}   (mutmut show {name})")
    print(f"\nunexplained survivors: {unexplained} (work folder {args.workdir})")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main())
