"""Atomic file writes, shared by every module that writes output; checked npz reads.

A file is written under a temporary name in its own folder and renamed into
place, so a reader (or a resumed experiment) never sees half a file, and an
interrupted write leaves only a hidden ``.NAME.*.tmp.EXT`` file that the
next run removes.  The temporary file is created with mode 0o666 filtered by
the process umask, so the result has the permissions of any other file the
user writes (``tempfile.mkstemp`` would leave it readable by its owner only).
The extension is kept last because some writers (Pillow) choose the format
by it.

:func:`npz_headers` reads the shape and dtype of every array of an npz from
its header, and checks it against the size of its zip member, before any
array is read: a damaged header cannot make a reader allocate more than the
file holds.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.lib import format as npy

from ._errors import CondpercError, InputFileError, OutputFileError

__all__ = ["LOCK_NAME", "TEMPORARY_GLOB", "FolderLock", "atomic_path", "atomic_write_npz",
           "atomic_write_text", "make_folder", "npz_headers", "refuse_links"]

#: Glob of the temporary files :func:`atomic_path` creates.
TEMPORARY_GLOB = ".*.tmp*"
#: The lock file of an output folder (see :class:`FolderLock`).
LOCK_NAME = ".lock"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The file is flushed to disk before the rename, so what a reader finds under
    ``path`` is complete even after a power cut, whoever wrote it (numpy,
    pandas, netCDF, matplotlib).  Any OSError (a missing or read-only folder,
    a folder in the way, a full disk, a name too long) becomes a one-line
    :class:`~condperc._errors.OutputFileError` (an InputFileError and an
    OSError) naming ``path``, with the temporary file removed.
    """
    path = Path(path)
    # the name is cut so that a long (but valid) file name still leaves room for the rest
    tmp = path.with_name(f".{path.name[:150]}.{os.getpid()}.{secrets.token_hex(4)}"
                         f".tmp{path.suffix[:20]}")
    try:
        if path.is_dir():
            raise IsADirectoryError(errno.EISDIR, "it is a folder; give a file name")
        os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    except OSError as exc:
        raise _cannot_write(path, exc) from None
    try:
        yield tmp
        _sync(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError):  # a missing or read-only folder, a full disk, ...
            raise _cannot_write(path, exc) from None
        raise


def _cannot_write(path: Path, why) -> Exception:
    """The one-line error (an OSError too) for a file that cannot be written."""

    if isinstance(why, OutputFileError):
        return why
    errno_ = None
    if isinstance(why, OSError):
        errno_, why = why.errno, why.strerror or " ".join(str(why).split())
    return OutputFileError(path, why, errno_)


def _sync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically, flushed to disk."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)


def atomic_write_npz(path: str | os.PathLike, arrays: dict, *, compressed: bool = False) -> None:
    """Write ``arrays`` to ``path`` as npz (no pickles) atomically, flushed to disk."""
    # a file object, not the name: numpy would append ".npz" to other names
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        (np.savez_compressed if compressed else np.savez)(fh, **arrays)


def npz_headers(path: str | os.PathLike, *,
                max_bytes: int | None = None) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shape and dtype of each array of the npz at ``path``, read from the headers only.

    Every array's declared size (shape times item size, plus its header)
    must be what its zip member holds, so that loading it allocates no more
    than the file stores; with ``max_bytes``, no array may declare more.
    Object arrays (pickles) are refused.

    Raises
    ------
    InputFileError
        One line naming ``path``: not a zip archive, a member that is not
        an ``.npy`` array, a malformed header, or a declared size that the
        member does not hold (truncated, damaged) or above ``max_bytes``.
    """

    path = Path(path)
    out = {}
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                name = info.filename.removesuffix(".npy")
                if name == info.filename:
                    raise InputFileError(f"{path}: {info.filename!r} is not an npy array")
                with zf.open(info) as fh:
                    version = npy.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = npy.read_array_header_1_0(fh)
                    elif version == (2, 0):
                        shape, _, dtype = npy.read_array_header_2_0(fh)
                    else:
                        raise InputFileError(f"{path}: {name} is npy format {version}, "
                                             "not 1.0 or 2.0")
                    header = fh.tell()
                if dtype.hasobject:
                    raise InputFileError(f"{path}: {name} holds Python objects (a pickle)")
                declared = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if max_bytes is not None and declared > max_bytes:
                    raise InputFileError(f"{path}: {name} declares {declared} bytes; at most "
                                         f"{max_bytes} are expected")
                if header + declared != info.file_size:
                    raise InputFileError(f"{path}: {name} declares {declared} bytes of data "
                                         f"but holds {info.file_size - header} (damaged)")
                out[name] = (tuple(int(n) for n in shape), dtype)
    except InputFileError:
        raise
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file") from None
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        text = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise InputFileError(f"{path}: not a readable npz archive ({text})") from None
    return out


def make_folder(path: str | os.PathLike) -> Path:
    """Create ``path`` (and its parents) or raise a one-line InputFileError."""

    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputFileError(f"{path}: cannot write the output folder "
                             f"({exc.strerror or exc})") from None
    return path


def refuse_links(folder: str | os.PathLike, names) -> None:
    """Raise a one-line InputFileError if any ``folder / name`` is a symbolic link.

    condperc follows no link inside an output folder: a ``contacts`` folder
    that points elsewhere would have files outside the folder overwritten.
    """

    for name in names:
        path = Path(folder, name)
        if path.is_symlink():
            raise InputFileError(f"{path}: is a symbolic link; condperc follows no link "
                                 "inside an output folder (replace it by a real folder or file)")


class FolderLock:
    """An advisory lock on an output folder: ``flock`` on ``FOLDER/.lock``.

    One condperc process at a time writes a folder.  The holder writes its
    pid into the file; a second process is refused in one line naming that
    pid, before it touches anything (in particular before the start-up
    removal of temporary files, which are then known to belong to a process
    that has ended).  The kernel drops the lock when the holder exits,
    however it exits, so a kill -9 leaves no stale lock.  The file itself
    stays (removing it would let two processes lock two different files).
    Without ``fcntl`` (Windows) the lock is a no-op.
    """

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock (creating the lock file), or raise naming the holder's pid."""
        fd = self._open(create=True)
        if fd is not None:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            self._fd = fd
        return self

    def probe(self) -> None:
        """Raise, naming the holder, if another process holds the lock; create nothing."""
        fd = self._open(create=False)
        if fd is not None:
            os.close(fd)

    def _open(self, *, create: bool) -> int | None:
        try:
            import fcntl  # lazy: POSIX only
        except ImportError:  # pragma: no cover (not POSIX)
            return None
        path = self.folder / LOCK_NAME
        if not create and not (path.exists() or path.is_symlink()):
            return None
        try:
            fd = os.open(path, os.O_RDWR | (os.O_CREAT if create else 0) | os.O_NOFOLLOW, 0o666)
        except OSError as exc:
            raise _cannot_write(path, exc) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            raise CondpercError(f"{self.folder}: in use by another condperc process (pid "
                                f"{holder[:20]}); wait for it to end or choose another "
                                "output folder") from None
        return fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
