"""Writing output files so that nothing is lost: atomically, or not at all.

Every file offsetik writes (``TrajectoryResult.save``, ``paths.save_poses``, the ``track``,
``reach`` and ``batch`` commands' ``--out``) goes through :func:`atomic_file` or
:func:`atomic_dir`: the content is written under a temporary name in the destination's own
folder, flushed to disk, and renamed onto the destination in one step (``os.replace``).  A
reader, or a process killed at any moment, sees the previous complete file or the new
complete file, never a part of one; an earlier file of that name is kept until the new one
is complete.  :func:`check_output` refuses a destination that cannot be written before
any long work starts.

The rename is the moment a job's output is complete: ``on_replace`` (a callback of
:func:`atomic_file` and :func:`atomic_dir`) runs right after it with SIGINT held back, so a
caller can record that its work is done before a Ctrl-C that lands then is delivered.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

from .errors import OffsetIKError, OutputFileError

__all__ = ["atomic_dir", "atomic_file", "check_output", "save_npz"]

#: Prefix of the temporary names (hidden files next to the destination).
TEMP_PREFIX = ".offsetik-tmp-"


def check_output(path, *, inputs=(), directory: bool = False) -> Path:
    """Check that ``path`` can be written; returns it as a :class:`~pathlib.Path`.

    Parameters
    ----------
    path : str or Path
        The destination.
    inputs : iterable of path-like
        Input files of the same job: the output may not be one of them.
    directory : bool
        The output is a directory (else a file).

    Raises
    ------
    OutputFileError
        The folder does not exist or is not writable, the destination is the input, or a
        directory stands where a file goes (or the reverse).
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise OutputFileError(f"cannot write {p}: folder {folder} does not exist (create it first)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFileError(f"cannot write {p}: folder {folder} is not writable")
    try:  # access() says yes to root everywhere, and some folders (/proc, /sys) take no file
        probe = tempfile.NamedTemporaryFile(dir=folder, prefix=".offsetik-probe-")
    except OSError as exc:
        raise OutputFileError(f"cannot write {p}: no file can be created in folder {folder} "
                              f"({exc.strerror or exc}); choose another folder") from None
    probe.close()
    for other in inputs:
        if other is not None and p.exists() and Path(other).exists() and p.resolve() == Path(other).resolve():
            raise OutputFileError(f"cannot write {p}: it is the input file; choose another output name")
    if p.exists():
        if directory and not p.is_dir():
            raise OutputFileError(f"cannot write the directory {p}: a file of that name exists "
                                  "(remove it, or give an output name ending in .npz)")
        if not directory and p.is_dir():
            raise OutputFileError(f"cannot write {p}: it is a directory")
    return p


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not every platform / file system allows it
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _sigint_held():
    """SIGINT is held back (blocked, delivered on exit) in the main thread; elsewhere, or
    where signals cannot be blocked, nothing changes."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, old)


def _replace(src, dst, on_replace) -> None:
    """``os.replace(src, dst)``, then ``on_replace()``, with SIGINT held back between them."""
    with _sigint_held():
        os.replace(src, dst)
        if on_replace is not None:
            on_replace()


@contextlib.contextmanager
def atomic_file(path, mode: str = "wb", *, on_replace=None):
    """Open a temporary file next to ``path``; on a clean exit it replaces ``path``.

    Yields the open file object.  On an exception the temporary file is removed and
    ``path`` is left as it was.  ``on_replace()``, if given, is called right after the
    rename, SIGINT held back until it returns.

    Raises
    ------
    OutputFileError
        ``path`` cannot be written (see :func:`check_output`), or writing failed.
    """
    p = check_output(path)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=TEMP_PREFIX + p.name + ".", dir=folder)
    except OSError as exc:
        raise OutputFileError(f"cannot write {p}: {exc.strerror or exc}") from exc
    tmp = Path(tmp)
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        with contextlib.suppress(OSError):
            os.chmod(tmp, 0o666 & ~_umask())
        _replace(tmp, p, on_replace)
    except OffsetIKError:  # ours already says what is wrong (some are OSErrors)
        tmp.unlink(missing_ok=True)
        raise
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputFileError(f"cannot write {p}: {exc.strerror or exc}") from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(folder)


@contextlib.contextmanager
def atomic_dir(path, *, on_replace=None):
    """A temporary directory next to ``path``; on a clean exit it replaces ``path``.

    Yields the temporary directory's :class:`~pathlib.Path`.  An existing ``path`` is
    moved aside, the new one renamed in, then the old one removed: at any moment ``path``
    is absent, the old directory or the new complete one.  ``on_replace`` as for
    :func:`atomic_file`.
    """
    p = check_output(path, directory=True)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        tmp = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX + p.name + ".", dir=folder))
    except OSError as exc:
        raise OutputFileError(f"cannot write {p}: {exc.strerror or exc}") from exc
    try:
        yield tmp
        old = None
        if p.exists():
            old = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX + p.name + ".old.", dir=folder))
            os.replace(p, old / p.name)
        _replace(tmp, p, on_replace)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except OffsetIKError:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise OutputFileError(f"cannot write {p}: {exc.strerror or exc}") from exc
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _fsync_dir(folder)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def save_npz(path, **arrays) -> Path:
    """``numpy.savez`` written atomically (``.npz`` appended to the name if missing, as
    ``numpy.savez`` does); returns the path written."""
    import numpy as np

    p = Path(path)
    if p.suffix != ".npz":
        p = p.with_name(p.name + ".npz")
    with atomic_file(p) as fh:
        np.savez(fh, **arrays)
    return p
