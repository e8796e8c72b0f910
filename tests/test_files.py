"""offsetik.files (atomic writes) and the commands that write files: nothing lost.

The kill test runs ``offsetik batch`` in a subprocess, kills it with SIGKILL at random
moments and checks that the output is absent, the previous complete file or the new
complete file (compared with a run that was not interrupted), never a broken one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from offsetik import OutputFileError, TrajectoryResult, save_poses
from offsetik.cli import main
from offsetik.files import atomic_dir, atomic_file, check_output, save_npz


def test_atomic_file_keeps_the_old_file_when_writing_fails(tmp_path):
    p = tmp_path / "a.bin"
    p.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_file(p) as fh:
        fh.write(b"new, half")
        raise RuntimeError("interrupted")
    assert p.read_bytes() == b"old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.bin"]  # no temporary left
    with atomic_file(p) as fh:
        fh.write(b"new")
    assert p.read_bytes() == b"new"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.bin"]


def test_atomic_dir_replaces_the_whole_directory(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    (d / "stale.npy").write_bytes(b"x")
    with pytest.raises(KeyError), atomic_dir(d) as tmp:
        (tmp / "half.npy").write_bytes(b"y")
        raise KeyError("stop")
    assert sorted(x.name for x in d.iterdir()) == ["stale.npy"]
    with atomic_dir(d) as tmp:
        (tmp / "q.npy").write_bytes(b"z")
    assert sorted(x.name for x in d.iterdir()) == ["q.npy"]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out"]


def test_check_output_names_what_is_wrong(tmp_path):
    with pytest.raises(OutputFileError, match="does not exist"):
        check_output(tmp_path / "no" / "x.npz")
    with pytest.raises(OutputFileError, match="is a directory"):
        check_output(tmp_path)
    f = tmp_path / "in.npy"
    f.write_bytes(b"")
    with pytest.raises(OutputFileError, match="input file"):
        check_output(f, inputs=[f])
    with pytest.raises(OutputFileError, match="a file of that name exists"):
        check_output(f, directory=True)
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            with pytest.raises(OutputFileError, match="not writable"):
                save_npz(ro / "x.npz", a=np.zeros(2))
        finally:
            ro.chmod(0o700)


def test_savers_write_complete_files_and_refuse_bad_paths(tmp_path, hsr):
    T = hsr.fk_batch(hsr.random_q(5, np.random.default_rng(0)))
    r = hsr.track(T)
    p = r.save(tmp_path / "t")
    assert p.name == "t.npz"
    back = TrajectoryResult.load(p)
    np.testing.assert_array_equal(back.q, r.q)
    for name in ("p.csv", "p.json", "p.npy"):
        save_poses(tmp_path / name, T)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["p.csv", "p.json", "p.npy", "t.npz"]
    with pytest.raises(OutputFileError, match="does not exist"):
        r.save(tmp_path / "missing" / "t.npz")
    with pytest.raises(OutputFileError, match="does not exist"):
        save_poses(tmp_path / "missing" / "p.csv", T)


@pytest.mark.parametrize("cmd", [
    ["track", "hsr_br606", "--path", "line", "--points", "3", "--out"],
    ["reach", "hsr_br606", "--grid", "2", "--out"],
    ["batch", "hsr_br606", "POSES", "--out"],
])
def test_cli_unwritable_out_is_one_line(tmp_path, capsys, hsr, cmd):
    poses = tmp_path / "p.npy"
    np.save(poses, hsr.fk_batch(hsr.random_q(3, np.random.default_rng(0))))
    argv = [str(poses) if a == "POSES" else a for a in cmd] + [str(tmp_path / "no" / "o.npz")]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "does not exist" in err


def _batch(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "offsetik", "batch", "hsr_br606", *args,
                             "--no-progress"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, **kw)


def _writing(proc, out):
    """Wait until the run starts writing (``OUT.parts`` appears); whether it is still running."""
    parts = out.with_name(out.name + ".parts")
    while not parts.exists() and proc.poll() is None:
        time.sleep(0.002)
    return proc.poll() is None


def _contents(path):
    with np.load(path) as d:
        return {k: d[k].copy() for k in d.files}


def _same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_batch_killed_at_random_moments_never_leaves_a_broken_file(tmp_path, hsr):
    rng = np.random.default_rng(7)
    old_in, new_in = tmp_path / "old.npy", tmp_path / "new.npy"
    np.save(old_in, hsr.fk_batch(hsr.random_q(50, rng)))
    np.save(new_in, hsr.fk_batch(hsr.random_q(1000, rng)))
    out = tmp_path / "out.npz"
    ref_new = tmp_path / "ref.npz"
    t0 = time.perf_counter()  # in this process: how long a run takes once it has started
    assert main(["batch", "hsr_br606", str(new_in), "--out", str(ref_new), "--chunk", "60",
                 "--no-progress"]) == 0
    duration = time.perf_counter() - t0
    assert main(["batch", "hsr_br606", str(old_in), "--out", str(out), "--no-progress"]) == 0
    previous, new = _contents(out), _contents(ref_new)
    assert not _same(previous, new)
    outcomes = set()
    for k in range(10):
        if k % 2:  # half the tries without a previous file: absent is then allowed
            out.unlink(missing_ok=True)
        had = out.exists()
        size = out.stat().st_size if had else -1
        proc = _batch([str(new_in), "--out", str(out), "--chunk", "60"])
        if k % 4 < 2:  # a random moment of the writing (before it: nothing is touched yet)
            if _writing(proc, out):
                time.sleep(rng.uniform(0.0, 1.2) * duration)
        else:  # a random moment of the final packing: OUT, or a temporary of it, changes
            while (proc.poll() is None and (out.exists() if had else True)
                   and (out.stat().st_size == size if out.exists() else True)
                   and not any(p.name.startswith(".offsetik-tmp-") for p in tmp_path.iterdir())):
                time.sleep(0.0005)
            time.sleep(rng.uniform(0.0, 0.01))
        proc.send_signal(signal.SIGKILL)
        proc.wait(60)
        if not out.exists():
            assert not had, "the previous file was deleted"
            outcomes.add("absent")
        else:
            assert zipfile.is_zipfile(out)
            got = _contents(out)
            assert _same(got, new) or (had and _same(got, previous)), f"try {k}: a broken file"
            outcomes.add("new" if _same(got, new) else "previous")
        if k == 4:  # what a killed run kept is continued exactly by --resume
            assert _batch([str(new_in), "--out", str(out), "--chunk", "60", "--resume"]).wait(120) == 0
            assert _same(_contents(out), new)
            assert not (tmp_path / "out.npz.parts").exists()
            out.unlink()
    assert len(outcomes) >= 2  # the kills landed at different stages
    # the next run clears what killed ones left (temporaries, parts) and writes the file
    assert main(["batch", "hsr_br606", str(new_in), "--out", str(out), "--no-progress"]) == 0
    assert _same(_contents(out), new)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.npy", "old.npy", "out.npz", "ref.npz"]


def test_batch_killed_while_removing_its_parts_resumes(tmp_path, hsr, monkeypatch):
    """A run killed after OUT is written, while ``OUT.parts/`` is being removed (a kill
    there once made the next ``--resume`` fail on a half-deleted state): ``--resume``
    then solves what is missing again and writes the same file."""
    import shutil

    poses = tmp_path / "p.npy"
    np.save(poses, hsr.fk_batch(hsr.random_q(30, np.random.default_rng(3))))
    ref, out = tmp_path / "ref.npz", tmp_path / "out.npz"
    argv = ["batch", "hsr_br606", str(poses), "--chunk", "10", "--no-progress", "--out"]
    assert main(argv + [str(ref)]) == 0
    real = shutil.rmtree

    def killed_midway(path, *a, **kw):  # removes one data file, then the kill comes
        path = Path(path)
        if path.name.endswith(".parts") and path.is_dir():
            next(path.glob("chunk-*.bin")).unlink()
            raise SystemExit(137)
        return real(path, *a, **kw)

    monkeypatch.setattr(shutil, "rmtree", killed_midway)
    with pytest.raises(SystemExit):
        main(argv + [str(out)])
    monkeypatch.setattr(shutil, "rmtree", real)
    assert (tmp_path / "out.npz.parts").is_dir()  # what the killed run left
    assert main(argv + [str(out), "--resume"]) == 0
    assert _same(_contents(out), _contents(ref))
    assert not (tmp_path / "out.npz.parts").exists()


@pytest.mark.usefixtures("python_handles_sigint")
@pytest.mark.parametrize("how", ["raised", "signal"])
def test_batch_interrupted_after_its_output_is_renamed_finishes_cleanly(tmp_path, hsr, monkeypatch,
                                                                        capsys, how):
    """A Ctrl-C that lands once OUT has been renamed (the output is complete) neither prints
    "interrupted" nor exits 130 nor leaves ``OUT.parts/``: the run finishes (exit 0).  It
    lands right after the rename: as a KeyboardInterrupt raised there, and as a real SIGINT
    sent to this process there."""
    import offsetik.files as files

    poses = tmp_path / "p.npy"
    np.save(poses, hsr.fk_batch(hsr.random_q(25, np.random.default_rng(4))))
    ref, out = tmp_path / "ref.npz", tmp_path / "out.npz"
    argv = ["batch", "hsr_br606", str(poses), "--chunk", "10", "--no-progress", "--out"]
    assert main(argv + [str(ref)]) == 0
    capsys.readouterr()
    real = files._fsync_dir
    hits = []

    def interrupted(folder):  # runs right after os.replace(tmp, OUT)
        if out.exists() and not hits:
            hits.append(folder)
            if how == "raised":
                raise KeyboardInterrupt
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here, if SIGINT is not ignored
        return real(folder)

    monkeypatch.setattr(files, "_fsync_dir", interrupted)
    assert main(argv + [str(out)]) == 0
    err = capsys.readouterr().err
    assert hits and "interrupted" not in err
    assert _same(_contents(out), _contents(ref))
    assert not (tmp_path / "out.npz.parts").exists()
    # and Ctrl-C works again afterwards: the handler is given back
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
