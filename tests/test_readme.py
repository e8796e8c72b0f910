"""Every ``offsetik ...`` command of README.md runs as written.

The commands are read from the README's fenced ``bash`` blocks (continuation lines joined,
comments dropped, ``a && b`` split; segments that do not start with ``offsetik`` — ``pip
install``, ``pytest`` — are left out) and run in README order, in one temporary folder, with
the installed ``offsetik`` script, so a file one command writes (``--out rect.npz``) is there
for the next.  Input files the README names but no earlier command writes are made the way the
README describes them (a command the README repeats runs once):

* a ``.csv``, ``.npy`` or ``.json`` pose file: a short smooth path of the command's robot,
  written by :func:`offsetik.save_poses` (CSV with the header ``x y z qw qx qy qz``);
* a ``.urdf`` path that is not in the repository (``path/to/arm.urdf``): a copy of the
  bundled HSR-BR606's URDF (its tip is ``tool0``);
* a path that exists in the repository (``robots/...``) is linked from there.

``offsetik view`` gets ``--once`` (draw, then stop the server).  Each command must exit 0
within :data:`TIMEOUT` seconds without a traceback; a ``--json`` command must print JSON and
an ``--out`` file must exist afterwards.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO

README = REPO / "README.md"
#: seconds per command (the slowest, ``offsetik view``, takes ~6 s on a loaded 2-core machine)
TIMEOUT = 180
POSE_SUFFIXES = (".csv", ".npy", ".json")
INPUT_SUFFIXES = (*POSE_SUFFIXES, ".urdf", ".npz", ".yaml")  # .yaml: scene files in robots/
OUTPUT_OPTIONS = ("--out",)


def readme_commands(text: str) -> list[list[str]]:
    """The ``offsetik`` commands of the fenced bash blocks of ``text``, as argument lists."""
    out = []
    for block in re.findall(r"^```(?:bash|sh|shell|console)\n(.*?)^```", text, re.M | re.S):
        joined = re.sub(r"\\\n\s*", " ", block)
        for line in joined.splitlines():
            words = shlex.split(line, comments=True)
            segment: list[str] = []
            for w in [*words, "&&"]:
                if w in ("&&", ";", "||"):
                    if segment and segment[0] == "offsetik":
                        out.append(segment)
                    segment = []
                else:
                    segment.append(w)
    return out


def test_the_extraction_finds_the_commands():
    """Guards the parser: continuation lines, comments and && are handled."""
    text = ("```bash\npip install -e . && offsetik demo\n```\n"
            "```bash\noffsetik info x   # joints\noffsetik track a --b 1 \\\n    --c 2  # c\n```\n"
            "```python\noffsetik.load('x')\n```\n")
    assert readme_commands(text) == [["offsetik", "demo"], ["offsetik", "info", "x"],
                                     ["offsetik", "track", "a", "--b", "1", "--c", "2"]]


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("offsetik")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("offsetik")
    return [found] if found else [sys.executable, "-m", "offsetik"]


def _pose_file(path: Path, robot: str) -> None:
    """A 20-point smooth path of ``robot`` (joint-space line near mid-range, through FK)."""
    import offsetik

    arm = offsetik.load(robot) if robot in offsetik.bundled_robots() else offsetik.Arm.from_urdf(robot)
    mid = 0.5 * (arm.lower + arm.upper)
    q0 = np.clip(mid + 0.3, arm.lower, arm.upper)
    Q = q0 + np.outer(np.linspace(0.0, 1.0, 20), np.full(6, 0.1))
    offsetik.save_poses(path, np.array([arm.fk(q) for q in Q]))


def _prepare_inputs(cmd: list[str], cwd: Path) -> None:
    robot = cmd[2] if len(cmd) > 2 else ""
    for prev, word in zip(["", *cmd], cmd):
        path = cwd / word
        if prev in OUTPUT_OPTIONS or not word.endswith(INPUT_SUFFIXES) or path.exists():
            continue
        in_repo = REPO / word
        if in_repo.exists():
            top = Path(word).parts[0]
            os.symlink(REPO / top, cwd / top)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        if word.endswith(".urdf"):
            shutil.copy(REPO / "robots" / "hsr_br606.urdf", path)
        elif word.endswith(POSE_SUFFIXES):
            _pose_file(path, robot)
        else:
            pytest.fail(f"README command {shlex.join(cmd)!r} reads {word}, which no earlier "
                        "README command writes")


def test_every_readme_command_runs_as_written(tmp_path):
    commands = readme_commands(README.read_text(encoding="utf-8"))
    assert len(commands) >= 8, commands  # the README's command-line section and set-up
    env = dict(os.environ, PYTHONWARNINGS="default")
    env.pop("OFFSETIK_VIEW_ONCE", None)
    done = set()
    for cmd in commands:
        if tuple(cmd) in done:  # the README repeats some commands; once is enough
            continue
        done.add(tuple(cmd))
        _prepare_inputs(cmd, tmp_path)
        args = [*_script(), *cmd[1:]]
        if cmd[1] == "view" and "--once" not in cmd:
            args.append("--once")
        shown = shlex.join(cmd)
        try:
            run = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, env=env,
                                 timeout=TIMEOUT, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            pytest.fail(f"README command {shown!r} did not finish within {TIMEOUT} s")
        where = f"README command {shown!r} (exit {run.returncode}):\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}"
        assert run.returncode == 0, where
        assert "Traceback" not in run.stderr, where
        if "--json" in cmd:
            json.loads(run.stdout)
        for prev, word in zip(cmd, cmd[1:]):
            if prev in OUTPUT_OPTIONS:
                assert (tmp_path / word).exists(), f"{where}\n{word} was not written"
