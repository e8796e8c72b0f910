"""The ``OUT.parts/`` folder of ``offsetik batch``: solved chunks kept with their checksums.

A batch streams its answers chunk by chunk into ``OUT.parts/`` and packs them into ``OUT``
(an ``.npz``, or a directory of ``.npy`` files) at the end, so that a run stopped by a bad
pose, Ctrl-C or a kill keeps what it solved and ``--resume`` continues it.

Layout
------
``run.json``
    the run's signature (input file, pose count, mode, options, robot, scene hash), the
    fields and their types, and the SHA-256 of all that (``sha256``);
``chunk-<first pose>.bin``
    the chunk's answers: each field's rows, one field after the other (little-endian);
``chunk-<first pose>.json``
    its manifest, written after the data (atomically): the pose range, the hash of the run's
    signature, the SHA-256 of the chunk's input poses, per field the byte range and SHA-256 of
    its rows, the chunk's counts for the summary, and the SHA-256 of the manifest itself.

``--resume`` (:meth:`PartsWriter.open`) verifies every chunk: its manifest's own hash, the
run it belongs to, its data file's size and each field's hash (and, in the command, its
input poses' hash against the file); a chunk that fails is removed and recomputed, and
:attr:`PartsWriter.repairs` says which and why.  Packing (:meth:`PartsWriter.close`)
checks every field's hash again as it copies it, and refuses a chunk that changed since
with :class:`~offsetik.errors.MapStoreError`.  In ``--all`` mode the ``offsets`` field is not
stored: it is the running sum of the chunks' ``counts``, rebuilt when packing.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import threading
import zipfile
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, MapStoreError, OutputFileError
from .files import atomic_dir, atomic_file

__all__ = ["PartsWriter"]

#: ``format`` of ``run.json`` and of a chunk manifest.
RUN_FORMAT = "offsetik.batch-parts/2"
CHUNK_FORMAT = "offsetik.batch-chunk/1"
#: Bytes copied at a time when packing.
BLOCK = 1 << 22
_CHUNK_NAME = re.compile(r"^chunk-(\d{12})\.(json|bin)$")


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()


def _digest(doc: dict) -> str:
    """SHA-256 (hex) of a JSON document without its own ``sha256`` key."""
    return hashlib.sha256(_canonical({k: v for k, v in doc.items() if k != "sha256"})).hexdigest()


def _sealed(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    doc["sha256"] = _digest(doc)
    return doc


def _read_json(path: Path):
    """The document in ``path`` when it parses and carries its own valid hash, else None."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("sha256") != _digest(doc):
        return None
    return doc


def input_digest(T: np.ndarray) -> str:
    """SHA-256 of a chunk's input poses (float64, as read from the file)."""
    return hashlib.sha256(np.ascontiguousarray(T, dtype="<f8").tobytes()).hexdigest()


class PartsWriter:
    """Chunks of answers kept under ``OUT.parts/`` with their checksums, packed into ``OUT``.

    Parameters
    ----------
    out : path-like
        The output (``.npz``, else a directory of ``.npy`` files).
    fields : dict
        name -> (dtype, trailing shape) of the per-pose (or per-solution) fields, in order;
        ``offsets``, when present, is rebuilt from ``counts`` and not stored.
    signature : dict
        What the answers depend on (input, mode, options): a resumed run must match it.
    resume : bool
        Keep and verify the chunks an earlier run left (else they are discarded).

    Attributes
    ----------
    chunks : dict
        first pose -> manifest of each verified chunk.
    repairs : list of str
        What ``resume`` found failing its checks, and that it is recomputed.

    Raises
    ------
    OutputFileError
        ``resume`` on parts of a run with another signature (input, options).
    """

    def __init__(self, out, fields: dict, signature: dict, resume: bool = False):
        self.out = Path(out)
        self.npz = self.out.suffix.lower() == ".npz"
        self.parts = self.out.with_name(self.out.name + ".parts")
        self.run_file = self.parts / "run.json"
        self.fields = dict(fields)
        self.stored = [k for k in self.fields if k != "offsets"]
        self.signature = json.loads(json.dumps(signature))
        self.run = hashlib.sha256(_canonical(self.signature)).hexdigest()
        self.chunks: dict = {}
        self.repairs: list = []
        self.extra: dict = {}
        self.renamed = False
        self._sigint = None
        if resume and self.parts.is_dir():
            self._verify()
        else:
            self.remove()
            self.parts.mkdir(parents=True)
            self._write_run()

    # ------------------------------------------------------------------ resume
    def _write_run(self) -> None:
        doc = _sealed({"format": RUN_FORMAT, "signature": self.signature,
                       "fields": {k: [d, list(t)] for k, (d, t) in self.fields.items()}})
        with atomic_file(self.run_file, "w") as fh:
            json.dump(doc, fh)

    def _verify(self) -> None:
        run = _read_json(self.run_file)
        if run is not None and run.get("format") == RUN_FORMAT:
            if run.get("signature") != self.signature or \
                    run.get("fields") != {k: [d, list(t)] for k, (d, t) in self.fields.items()}:
                raise OutputFileError(
                    f"cannot --resume from {self.parts}: it was written by a run with another "
                    "input or other options; run without --resume to start again")
        else:
            if self.run_file.exists():
                self.repairs.append(f"{self.run_file.name} is unreadable or was edited: rewritten; "
                                    "every chunk is checked against this run")
            self._write_run()
        names: dict = {}
        for p in self.parts.iterdir():
            m = _CHUNK_NAME.match(p.name)
            if m is None:
                if p.name != "run.json":  # an older layout's files, or a stray temporary
                    shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
                continue
            names.setdefault(int(m.group(1)), set()).add(m.group(2))
        for a in sorted(names):
            why = self._check(a) if "json" in names[a] else (
                "its manifest is missing (the run stopped while writing the chunk, or it was deleted)")
            if why is not None:
                self.discard(a, why, self._stop_of(a))

    def _check(self, a: int):
        """None when chunk ``a`` verifies, else why not (one line)."""
        man = _read_json(self._man(a))
        if man is None:
            return "its manifest is unreadable or was edited (it does not match its own hash)"
        if man.get("format") != CHUNK_FORMAT or man.get("start") != a:
            return "its manifest belongs to another chunk (renamed or copied)"
        if man.get("run") != self.run:
            return "it was solved by a run with another input or other options"
        try:
            stop = int(man["stop"])
            fields = man["fields"]
            if sorted(fields) != sorted(self.stored) or not a < stop <= int(self.signature["poses"]):
                return "its manifest lists other fields or poses"
            need = sum(int(f["nbytes"]) for f in fields.values())
        except (KeyError, TypeError, ValueError):
            return "its manifest lacks a field's rows or hash"
        data = self._data(a)
        if not data.is_file():
            return "its data file is missing"
        size = data.stat().st_size
        if size != need:
            return f"its data file holds {size} bytes, not {need} (truncated or edited)"
        with open(data, "rb") as fh:
            for name in self.stored:
                f = fields[name]
                fh.seek(int(f["offset"]))
                if hashlib.sha256(fh.read(int(f["nbytes"]))).hexdigest() != f["sha256"]:
                    return f"its field {name!r} does not match its checksum (edited)"
        self.chunks[a] = man
        return None

    def _stop_of(self, a: int):
        """The last pose a damaged manifest still names, for the report (None if none)."""
        try:
            man = json.loads(self._man(a).read_text(encoding="utf-8"))
            start, stop = int(man["start"]), int(man["stop"])
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return stop if start == a < stop else None

    def _man(self, a: int) -> Path:
        return self.parts / f"chunk-{a:012d}.json"

    def _data(self, a: int) -> Path:
        return self.parts / f"chunk-{a:012d}.bin"

    def _drop(self, a: int) -> None:
        self.chunks.pop(a, None)
        self._man(a).unlink(missing_ok=True)  # the manifest first: no manifest, no chunk
        self._data(a).unlink(missing_ok=True)

    def discard(self, a: int, why: str, stop: int | None = None) -> None:
        """Remove chunk ``a`` (it will be recomputed) and report ``why``."""
        man = self.chunks.get(a)
        stop = int(man["stop"]) if man else stop
        stop = f"..{stop - 1}" if stop else ""
        self._drop(a)
        self.repairs.append(f"chunk of poses {a}{stop}: {why}: recomputed")

    # ------------------------------------------------------------------ writing
    @property
    def done(self) -> int:
        """Poses solved and kept."""
        return sum(int(m["stop"]) - a for a, m in self.chunks.items())

    def write(self, a: int, b: int, arrays: dict, input_sha: str, stats: dict) -> None:
        """Keep poses ``a:b``: ``arrays`` (field -> rows) to the data file, flushed, then the
        manifest (atomically) with the checksums, ``input_sha`` and ``stats``."""
        fields, offset = {}, 0
        with open(self._data(a), "wb") as fh:
            for name in self.stored:
                dtype, tail = self.fields[name]
                x = np.ascontiguousarray(arrays[name], dtype=np.dtype(dtype))
                if x.shape[1:] != tuple(tail):
                    raise InvalidInputError(f"field {name}: rows of shape {tail} expected, got {x.shape[1:]}")
                raw = x.tobytes()
                fh.write(raw)
                fields[name] = {"offset": offset, "nbytes": len(raw), "rows": int(x.shape[0]),
                                "sha256": hashlib.sha256(raw).hexdigest()}
                offset += len(raw)
            fh.flush()
            os.fsync(fh.fileno())
        man = _sealed({"format": CHUNK_FORMAT, "start": int(a), "stop": int(b), "run": self.run,
                       "input_sha256": input_sha, "fields": fields, "stats": stats})
        with atomic_file(self._man(a), "w") as fh:
            json.dump(man, fh)
        self.chunks[a] = man

    def add(self, name: str, arr) -> None:
        """A small array written as it is at the end (tables, metadata)."""
        self.extra[name] = np.asarray(arr)

    # ------------------------------------------------------------------ packing
    def _order(self) -> list:
        n = int(self.signature["poses"])
        order, p = [], 0
        for a in sorted(self.chunks):
            if a != p:
                raise OutputFileError(f"{self.parts}: poses {p}..{a - 1} are missing; "
                                      "run the same command with --resume")
            order.append(a)
            p = int(self.chunks[a]["stop"])
        if p != n:
            raise OutputFileError(f"{self.parts}: poses {p}..{n - 1} are missing; "
                                  "run the same command with --resume")
        return order

    def _rows(self, name: str, order: list) -> int:
        if name == "offsets":
            return 1 + sum(int(self.chunks[a]["fields"]["counts"]["rows"]) for a in order)
        return sum(int(self.chunks[a]["fields"][name]["rows"]) for a in order)

    def _copy(self, dst, a: int, name: str, transform=None) -> None:
        """Copy field ``name`` of chunk ``a`` to ``dst``, checking its hash on the way."""
        f = self.chunks[a]["fields"][name]
        h, left = hashlib.sha256(), int(f["nbytes"])
        buf = bytearray()
        try:
            with open(self._data(a), "rb") as src:
                src.seek(int(f["offset"]))
                while left > 0:
                    raw = src.read(min(left, BLOCK))
                    if not raw:
                        break
                    h.update(raw)
                    left -= len(raw)
                    if transform is None:
                        dst.write(raw)
                    else:
                        buf += raw
        except FileNotFoundError:
            left = -1
        if left or h.hexdigest() != f["sha256"]:
            stop = int(self.chunks[a]["stop"]) - 1
            raise MapStoreError(
                f"{self._data(a)}: the field {name!r} of poses {a}..{stop} changed since it was "
                "verified (deleted, truncated or edited): run the same command with --resume to "
                "recompute it", path=self.parts, chunks=(a,), command="--resume")
        if transform is not None:
            dst.write(transform(bytes(buf)))

    def _write_field(self, fh, name: str, order: list) -> None:
        dtype, tail = self.fields[name]
        header = {"descr": np.dtype(dtype).str, "fortran_order": False,
                  "shape": (self._rows(name, order),) + tuple(tail)}
        np.lib.format.write_array_header_2_0(fh, header)
        if name != "offsets":
            for a in order:
                self._copy(fh, a, name)
            return
        base = [0]
        fh.write(np.zeros(1, "<i8").tobytes())

        def offsets(raw):
            c = np.cumsum(np.frombuffer(raw, dtype=np.dtype(self.fields["counts"][0])), dtype="<i8")
            out = c + base[0]
            if out.size:
                base[0] = int(out[-1])
            return out.tobytes()

        for a in order:
            self._copy(fh, a, "counts", offsets)

    def _mark_renamed(self) -> None:
        """``OUT`` is complete: from now on a Ctrl-C is ignored (it is held back while this
        runs, and discarded), until :meth:`release_interrupt`."""
        self.renamed = True
        if threading.current_thread() is threading.main_thread():
            self._sigint = signal.signal(signal.SIGINT, signal.SIG_IGN)

    def release_interrupt(self) -> None:
        """Give Ctrl-C back its handler, after the clean-up and the summary that follow the
        rename."""
        if self._sigint is not None:
            signal.signal(signal.SIGINT, self._sigint)
            self._sigint = None

    def close(self) -> Path:
        """Pack every chunk into ``OUT`` (atomically), then remove ``OUT.parts/``.

        Raises
        ------
        MapStoreError
            A chunk's data changed since it was written or verified (the parts are kept:
            ``--resume`` recomputes it).
        OutputFileError
            Poses are missing, or ``OUT`` cannot be written.
        """
        order = self._order()
        if self.npz:
            with atomic_file(self.out, on_replace=self._mark_renamed) as raw, \
                    zipfile.ZipFile(raw, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name in self.fields:
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                        self._write_field(fh, name, order)
                for name, arr in self.extra.items():
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                        np.lib.format.write_array(fh, arr, allow_pickle=False)
        else:
            with atomic_dir(self.out, on_replace=self._mark_renamed) as tmp:
                for name in self.fields:
                    with open(tmp / f"{name}.npy", "wb") as fh:
                        self._write_field(fh, name, order)
                        fh.flush()
                        os.fsync(fh.fileno())
                for name, arr in self.extra.items():
                    with open(tmp / f"{name}.npy", "wb") as fh:
                        np.lib.format.write_array(fh, arr, allow_pickle=False)
                        fh.flush()
                        os.fsync(fh.fileno())
        self.remove()
        return self.out

    def remove(self) -> None:
        """Remove ``OUT.parts/``, the manifests first: a run killed during the removal leaves
        data files without manifests, which the next ``--resume`` discards."""
        if self.parts.is_dir():
            for p in self.parts.glob("chunk-*.json"):
                p.unlink(missing_ok=True)
        shutil.rmtree(self.parts, ignore_errors=True)

    def abort(self) -> bool:
        """Keep the parts when some poses are done (for ``--resume``), else remove them.
        Returns whether they were kept."""
        if self.chunks:
            return True
        self.remove()
        return False
