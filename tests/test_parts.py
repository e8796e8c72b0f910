"""The parts folder of ``offsetik batch`` (offsetik.parts): every tampering of the chunks a
stopped run kept is detected by ``--resume``, which solves those chunks again and reports
them, and by the final packing, which refuses a chunk that changed after it was verified;
the output is then exactly that of an uninterrupted run (np.array_equal, field by field),
never a silent 0, never an "internal error".
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from offsetik import MapStoreError
from offsetik.cli import main
from offsetik.commands.batch import IK_FIELDS
from offsetik.parts import PartsWriter

N, CHUNK = 50, 10
VICTIM = 20  # the chunk of poses 20..29


def contents(path):
    with np.load(path) as d:
        return {k: d[k].copy() for k in d.files}


def same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.fixture(scope="module")
def setup(hsr, tmp_path_factory):
    """The poses and the clean outputs (ik and --all) of an uninterrupted run."""
    d = tmp_path_factory.mktemp("parts")
    T = hsr.fk_batch(hsr.random_q(N, np.random.default_rng(11)))
    T[7, :3, 3] += 3.0  # one pose out of reach
    np.save(d / "poses.npy", T)
    ref = {}
    for mode in ("ik", "all"):
        assert main(_argv(d / "poses.npy", d / f"ref-{mode}.npz", mode)) == 0
        ref[mode] = contents(d / f"ref-{mode}.npz")
    return T, ref


def _argv(poses, out, mode):
    return ["batch", "hsr_br606", str(poses), "--chunk", str(CHUNK), "--no-progress",
            "--out", str(out)] + (["--all"] if mode == "all" else [])


def _stopped_before_packing(T, tmp_path, mode, monkeypatch):
    """A run stopped just before packing: every chunk solved and kept in OUT.parts/."""
    poses, out = tmp_path / "poses.npy", tmp_path / "out.npz"
    np.save(poses, T)

    def stopped(self):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(PartsWriter, "close", stopped)
        assert main(_argv(poses, out, mode)) == 130
    parts = tmp_path / "out.npz.parts"
    assert len(list(parts.glob("chunk-*.json"))) == N // CHUNK
    return poses, out, parts


def _name(a: int, ext: str) -> str:
    return f"chunk-{a:012d}.{ext}"


def _flip(path: Path, at: float = 0.5) -> None:
    raw = bytearray(path.read_bytes())
    raw[int(len(raw) * at)] ^= 0x5A
    path.write_bytes(bytes(raw))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


def _edit_json(path: Path, edit) -> None:
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))


def _edit_first_field(parts: Path) -> None:
    """Rewrite the first field's rows of the victim with other plausible values."""
    man = json.loads((parts / _name(VICTIM, "json")).read_text())
    first = next(iter(man["fields"].values()))
    with open(parts / _name(VICTIM, "bin"), "r+b") as fh:
        fh.seek(first["offset"])
        fh.write(np.full(first["nbytes"] // 8, 0.25).tobytes()[: first["nbytes"]])


def _swap(parts: Path) -> None:
    for ext in ("json", "bin"):
        a, b = parts / _name(VICTIM, ext), parts / _name(VICTIM + CHUNK, ext)
        tmp = parts / "swap"
        a.rename(tmp)
        b.rename(a)
        tmp.rename(b)


def _stray(parts: Path) -> None:
    for ext in ("json", "bin"):
        shutil.copyfile(parts / _name(VICTIM, ext), parts / _name(VICTIM + 5, ext))


def _foreign(parts: Path) -> None:
    """The victim replaced by the same chunk of a run with other options (tol 1e-9)."""
    _edit_json(parts / _name(VICTIM, "json"), lambda d: d.update(run="0" * 64))
    man = parts / _name(VICTIM, "json")
    doc = json.loads(man.read_text())
    from offsetik.parts import _digest

    doc["sha256"] = _digest(doc)  # a well-formed manifest, of another run
    man.write_text(json.dumps(doc))


def _input_changed(setup_dir: Path) -> None:
    T = np.load(setup_dir / "poses.npy")
    T[VICTIM + 3, :3, 3] += 0.01
    np.save(setup_dir / "poses.npy", T)


# name -> (tampering of the parts folder, the report on stderr (None: nothing to recompute),
# the first pose of the chunk it names (default VICTIM; None: no chunk))
TAMPER = {
    "data file deleted": (lambda p: (p / _name(VICTIM, "bin")).unlink(), "its data file is missing"),
    "data file truncated": (lambda p: _truncate(p / _name(VICTIM, "bin")), "truncated or edited"),
    "data byte edited": (lambda p: _flip(p / _name(VICTIM, "bin")), "does not match its checksum"),
    "data replaced by another chunk's": (
        lambda p: shutil.copyfile(p / _name(0, "bin"), p / _name(VICTIM, "bin")),
        ("does not match its checksum", "truncated or edited")),
    "field values edited": (_edit_first_field, "does not match its checksum"),
    "manifest deleted": (lambda p: (p / _name(VICTIM, "json")).unlink(), "its manifest is missing"),
    "manifest truncated": (lambda p: _truncate(p / _name(VICTIM, "json")), "manifest is unreadable"),
    "manifest counts edited": (
        lambda p: _edit_json(p / _name(VICTIM, "json"), lambda d: d["stats"].update(solved=0)),
        "manifest is unreadable or was edited"),
    "manifest checksum edited": (
        lambda p: _edit_json(p / _name(VICTIM, "json"),
                             lambda d: next(iter(d["fields"].values())).update(sha256="0" * 64)),
        "manifest is unreadable or was edited"),
    "manifest input hash edited": (
        lambda p: _edit_json(p / _name(VICTIM, "json"), lambda d: d.update(input_sha256="0" * 64)),
        "manifest is unreadable or was edited"),
    "chunks swapped": (_swap, "belongs to another chunk"),
    "stray overlapping chunk": (_stray, "belongs to another chunk", VICTIM + 5),
    "chunk of another run": (_foreign, "another input or other options"),
    "run.json deleted": (lambda p: (p / "run.json").unlink(), None),
    "run.json edited": (
        lambda p: _edit_json(p / "run.json", lambda d: d["signature"].update(tol=1e-9)),
        "run.json is unreadable or was edited", None),
    "input poses changed": (None, "its poses changed in the input"),
}


@pytest.mark.parametrize("mode", ["ik", "all"])
@pytest.mark.parametrize("kind", list(TAMPER))
def test_tampered_parts_are_detected_and_solved_again_on_resume(kind, mode, setup, tmp_path, capsys,
                                                                monkeypatch):
    T, ref = setup
    poses, out, parts = _stopped_before_packing(T, tmp_path, mode, monkeypatch)
    capsys.readouterr()
    tamper, report, *where = TAMPER[kind]
    where = where[0] if where else VICTIM
    if tamper is None:
        _input_changed(tmp_path)
    else:
        tamper(parts)
    rc = main(_argv(poses, out, mode) + ["--resume", "--json"])
    stdout, err = capsys.readouterr()
    assert "internal error" not in err and "Traceback" not in err
    assert rc == 0, err
    summary = json.loads(stdout)
    if report is not None:  # the victim is named, with its poses, and why
        reports = (report,) if isinstance(report, str) else report
        named = "" if where is None else rf"^chunk of poses {where}(\.\.\d+)?: "
        assert any(re.search(named, line) and any(r in line for r in reports)
                   for line in summary["repairs"]), summary["repairs"]
    assert all(f"offsetik batch: --resume: {line}" in err for line in summary["repairs"])
    expected = ref[mode]
    if tamper is None:  # the input changed: the answers are those of the new input
        assert main(_argv(poses, tmp_path / "fresh.npz", mode)) == 0
        capsys.readouterr()
        expected = contents(tmp_path / "fresh.npz")
        assert not same(expected, ref[mode])
    assert same(contents(out), expected)
    assert not parts.exists()


@pytest.mark.parametrize("kind", ["data file deleted", "data file truncated", "data byte edited",
                                  "data replaced by another chunk's", "field values edited"])
def test_packing_refuses_a_chunk_that_changed_after_it_was_verified(kind, setup, tmp_path,
                                                                    monkeypatch):
    """The last reader of the parts: a chunk whose data changes between --resume's checks and
    the packing is refused with MapStoreError naming its poses and --resume; nothing is
    written to OUT and the parts stay."""
    T, _ = setup
    _, out, parts = _stopped_before_packing(T, tmp_path, "ik", monkeypatch)
    run = json.loads((parts / "run.json").read_text())
    fields = {k: (v[0], tuple(v[1])) for k, v in run["fields"].items()}
    assert set(fields) == set(IK_FIELDS)
    w = PartsWriter(out, fields, run["signature"], resume=True)
    assert w.repairs == [] and w.done == N
    TAMPER[kind][0](parts)
    with pytest.raises(MapStoreError, match=rf"poses {VICTIM}\.\.{VICTIM + CHUNK - 1} changed since "
                                            r"it was verified .* --resume") as err:
        w.close()
    assert err.value.chunks == (VICTIM,)
    assert not out.exists() and parts.is_dir()
