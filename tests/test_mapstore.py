"""The capability map's Zarr store (offsetik.mapstore): every tampering of a finished store
is detected by ``load_map`` and by ``offsetik reach --resume``, which recomputes (or
restores) what fails; no voxel is ever silently 0, no command ends in "internal error".

The reference is a clean store computed by the same command; after a repair the store must be
equal to it file for file (the kernel is deterministic, Zarr's encoding too), which no
tampering can satisfy by accident.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from offsetik import MapStoreError, reach
from offsetik.cli import main

pytest.importorskip("zarr", reason="capability maps need the 'scale' extra")
import zarr  # noqa: E402

#: 4 x 3 x 4 = 48 voxels of 0.25 m, 4 orientations, chunks of 4 voxels: 12 chunks.
BOX = [-0.6, -0.4, -0.2, 0.4, 0.35, 0.8]
ARGS = ["reach", "hsr_br606", "--voxel", "0.25", "--orientations", "4", "--box", *map(str, BOX),
        "--chunk", "4", "--scheduler", "serial", "--no-progress"]
VICTIM = 5  # the chunk tampered with (voxels 20..23)


def files(path: Path) -> dict:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def chunk_file(store: Path, array: str, *index) -> Path:
    """The file of one Zarr chunk (format 3: ``array/c/i/j``; format 2: ``array/i.j``)."""
    if (store / array / "zarr.json").exists():
        return store.joinpath(array, "c", *map(str, index))
    return store / array / ".".join(map(str, index))


def meta_file(store: Path, array: str = "") -> Path:
    base = store / array if array else store
    if (base / "zarr.json").exists():
        return base / "zarr.json"
    return base / (".zarray" if array else ".zattrs")


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    out = tmp_path_factory.mktemp("clean") / "map.zarr"
    assert main(ARGS + ["--out", str(out)]) == 0
    m = reach.load_map(out)
    assert m.complete and m.done.size == 12 and (m.column("reachable") > 0).any()
    return out, m


# --------------------------------------------------------------------------- tamperings
def _flip(path: Path, at: float = 0.5) -> None:
    raw = bytearray(path.read_bytes())
    raw[int(len(raw) * at)] ^= 0x5A
    path.write_bytes(bytes(raw))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


def _group(store: Path):
    return zarr.open_group(str(store), mode="r+")


def _edit_attr(store: Path, key: str, value) -> None:
    attrs = _group(store).attrs
    if value is None:
        del attrs[key]
    else:
        attrs[key] = value


def _edit_array_meta(store: Path) -> None:
    f = meta_file(store, "stats")
    meta = json.loads(f.read_text())
    meta["shape"] = [meta["shape"][0] - 4, meta["shape"][1]]
    f.write_text(json.dumps(meta))


# name -> (tampering, what load_map says: "error" or "incomplete", what --resume does:
# "repair" or "error" (the store's layout is damaged: --overwrite))
TAMPER = {
    "stats chunk deleted": (lambda s: chunk_file(s, "stats", VICTIM, 0).unlink(), "error", "repair"),
    "stats chunk truncated": (lambda s: _truncate(chunk_file(s, "stats", VICTIM, 0)), "error", "repair"),
    "stats chunk byte edited": (lambda s: _flip(chunk_file(s, "stats", VICTIM, 0)), "error", "repair"),
    "stats chunk replaced by another": (
        lambda s: shutil.copyfile(chunk_file(s, "stats", 2, 0), chunk_file(s, "stats", VICTIM, 0)),
        "error", "repair"),
    "stats values edited": (
        lambda s: _group(s)["stats"].__setitem__((VICTIM * 4 + 1, 0), 3.0), "error", "repair"),
    "done chunk deleted": (lambda s: chunk_file(s, "done", 0).unlink(), "error", "repair"),
    "done flag cleared": (
        lambda s: _group(s)["done"].__setitem__(VICTIM, 0), "incomplete", "repair"),
    "done flag edited to 7": (
        lambda s: _group(s)["done"].__setitem__(VICTIM, 7), "error", "repair"),
    "checksums chunk deleted": (lambda s: chunk_file(s, "checksums", 0, 0).unlink(), "error", "repair"),
    "checksum edited": (
        lambda s: _group(s)["checksums"].__setitem__((VICTIM, 3), 0), "error", "repair"),
    "orientations edited": (
        lambda s: _group(s)["orientations"].__setitem__((1, 0, 0), 0.5), "error", "repair"),
    "orientations chunk deleted": (
        lambda s: chunk_file(s, "orientations", 0, 0, 0).unlink(), "error", "repair"),
    "attribute edited (tol)": (lambda s: _edit_attr(s, "tol", 1e-6), "error", "repair"),
    "attribute deleted (scene_sha256)": (lambda s: _edit_attr(s, "scene_sha256", None), "error", "repair"),
    "group metadata truncated": (lambda s: _truncate(meta_file(s)), "error", "error"),
    "array metadata edited (stats shape)": (_edit_array_meta, "error", "error"),
}


@pytest.mark.parametrize("kind", list(TAMPER))
def test_a_tampered_store_is_detected_on_load_and_repaired_on_resume(kind, clean, tmp_path, capsys):
    src, ref = clean
    store = tmp_path / "map.zarr"
    shutil.copytree(src, store)
    tamper, on_load, on_resume = TAMPER[kind]
    tamper(store)
    assert files(store) != files(src)
    # load: a named error naming the chunk (or the array) and the command, or a map that
    # does not claim the chunk: never a wrong value for a voxel it says is done
    if on_load == "error":
        with pytest.raises(MapStoreError) as err:
            reach.load_map(store)
        msg = str(err.value)
        assert "--resume" in msg or "--overwrite" in msg, msg
        assert "\n" not in msg and len(msg) < 2000
        if err.value.chunks:  # the first failing chunk, alone or opening a range
            c = err.value.chunks[0]
            assert f"chunk {c} (voxels {4 * c}.." in msg or f"chunks {c}.." in msg, msg
    else:
        m = reach.load_map(store)
        assert not m.complete and not m.done[VICTIM]
        ok = m.voxel_done()
        np.testing.assert_array_equal(m.stats[ok], ref.stats[ok])
        assert (m.stats[~ok] == 0).all()
    # the command line: one line, exit 1 or a repaired store equal to the clean one
    rc = main(ARGS + ["--out", str(store), "--resume", "--json"])
    out, err = capsys.readouterr()
    assert "internal error" not in err and "Traceback" not in err
    if on_resume == "error":
        assert rc == 1 and "--overwrite" in err and err.count("\n") == 1, err
        assert main(ARGS + ["--out", str(store), "--overwrite"]) == 0
    else:
        assert rc == 0, err
        summary = json.loads(out)
        assert summary["complete"] and summary["repairs"], summary
        assert all(f"offsetik reach: {store}: {line}" in err for line in summary["repairs"])
    m = reach.load_map(store)
    assert m.complete
    np.testing.assert_array_equal(m.stats, ref.stats)
    assert files(store) == files(src)


def test_the_victim_chunk_alone_is_recomputed(clean, tmp_path, capsys):
    """A deleted stats chunk: only that chunk is recomputed, and the report says which."""
    src, _ = clean
    store = tmp_path / "map.zarr"
    shutil.copytree(src, store)
    chunk_file(store, "stats", VICTIM, 0).unlink()
    assert main(ARGS + ["--out", str(store), "--resume", "--json"]) == 0
    out, err = capsys.readouterr()
    summary = json.loads(out)
    assert summary["computed_chunks"] == 1
    assert summary["repairs"] == [f"chunk {VICTIM} (voxels 20..23): its statistics do not match their "
                                  "checksum (deleted, truncated or edited): recomputed"]


def test_a_stopped_store_between_two_writes_is_incomplete_not_corrupt(clean, tmp_path):
    """A run stopped after a chunk's checksum and before its done flag (one chunk): load_map
    calls the map incomplete and the voxels of that chunk not done; resume restores the flag
    without computing."""
    src, ref = clean
    store = tmp_path / "map.zarr"
    shutil.copytree(src, store)
    _group(store)["done"][11] = 0
    m = reach.load_map(store)
    assert not m.complete and m.done.sum() == 11
    import offsetik

    arm = offsetik.load("hsr_br606")
    r = reach.capability_map(arm, np.reshape(BOX, (2, 3)), 0.25, 4, out=store, chunk=4,
                             client="serial", resume=True)
    assert r.complete and r.computed_chunks == () and "flag restored" in r.repairs[0]
    np.testing.assert_array_equal(r.stats, ref.stats)


def test_an_older_store_without_checksums_is_refused_with_the_way_out(clean, tmp_path):
    src, _ = clean
    store = tmp_path / "old.zarr"
    shutil.copytree(src, store)
    g = _group(store)
    attrs = dict(g.attrs)
    attrs["format"] = "offsetik.capability_map/1"
    del attrs["attrs_sha256"]
    g.attrs.put(attrs)
    with pytest.raises(MapStoreError, match="older offsetik .* --overwrite"):
        reach.load_map(store)
