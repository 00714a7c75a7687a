"""Atomic file writes, shared by every module that writes output.

A file is written under a temporary name in its own folder and renamed into
place, so a reader (or a resumed experiment) never sees half a file, and an
interrupted write leaves only a hidden ``.NAME.*.tmp.EXT`` file that the
next run removes.  The temporary file is created with mode 0o666 filtered by
the process umask, so the result has the permissions of any other file the
user writes (``tempfile.mkstemp`` would leave it readable by its owner only).
The extension is kept last because some writers (Pillow) choose the format
by it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

import numpy as np

__all__ = ["TEMPORARY_GLOB", "atomic_path", "atomic_write_npz", "atomic_write_text", "make_folder",
           "refuse_links"]

#: Glob of the temporary files :func:`atomic_path` creates.
TEMPORARY_GLOB = ".*.tmp*"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The file is flushed to disk before the rename, so what a reader finds under
    ``path`` is complete even after a power cut, whoever wrote it (numpy,
    pandas, netCDF, matplotlib).  Any OSError (a missing or read-only folder,
    a folder in the way, a full disk, a name too long) becomes a one-line
    :class:`~condperc.InputFileError` naming ``path``, with the temporary
    file removed.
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
    """The one-line InputFileError for a file that cannot be written (nothing is left)."""
    from ._errors import InputFileError

    if isinstance(why, OSError):
        why = why.strerror or " ".join(str(why).split())
    return InputFileError(f"{path}: cannot write ({why})")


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


def make_folder(path: str | os.PathLike) -> Path:
    """Create ``path`` (and its parents) or raise a one-line InputFileError."""
    from ._errors import InputFileError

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
    from ._errors import InputFileError

    for name in names:
        path = Path(folder, name)
        if path.is_symlink():
            raise InputFileError(f"{path}: is a symbolic link; condperc follows no link "
                                 "inside an output folder (replace it by a real folder or file)")
