"""Verified per-run checkpoints: what a resumed experiment may take as finished.

A finished run ``k`` leaves two files: ``contacts/run-K.npz`` (its etch,
written by :meth:`condperc.EtchRun.save`) and ``runs/run-K.npz`` (its
per-time values, written last, the mark of a finished run).  The second
carries, besides the values:

``_run``
    the run index ``k``;
``_seed``
    the run's seed (``entropy/spawn_key`` of its ``SeedSequence``);
``_contacts_sha256``
    the SHA-256 of the contacts file's bytes;
``_checksum``
    the SHA-256 of every other array (name, dtype, shape and bytes).

On resume a checkpoint is used only if the archive reads, every array
declares (in its header, checked before any array is read) the shape the
experiment expects and holds that much data, the checksum holds, the index and seed
are this run's and the contacts file's hash matches.  Anything else is a
one-line reason; the run is then computed again and both files replaced.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
import zlib
from pathlib import Path

import numpy as np

from ._errors import InputFileError
from ._io import npz_headers

__all__ = ["CHECKPOINT_KEYS", "checkpoint_arrays", "contacts_hash", "etch_checkpoint_problem",
           "file_sha256", "read_checkpoint", "run_seed_text"]

#: The bookkeeping arrays of a checkpoint, beside the experiment's variables.
CHECKPOINT_KEYS = ("_run", "_seed", "_contacts_sha256", "_checksum")


def run_seed_text(seed: np.random.SeedSequence) -> str:
    """``entropy/spawn_key`` of a run's seed, as stored in its checkpoint."""
    return f"{seed.entropy}/{','.join(str(int(x)) for x in seed.spawn_key)}"


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def checkpoint_arrays(values: dict[str, np.ndarray], k: int, seed_text: str,
                      contacts_sha256: str) -> dict[str, np.ndarray]:
    """The arrays of run ``k``'s checkpoint: its values and the bookkeeping."""
    out = {name: np.asarray(v) for name, v in values.items()}
    out.update(_run=np.array(k, dtype=np.int64), _seed=np.array(seed_text),
               _contacts_sha256=np.array(contacts_sha256))
    out["_checksum"] = np.array(_checksum(out))
    return out


#: Largest bookkeeping array of a checkpoint (the seed text and the two hashes).
_BOOKKEEPING_BYTES = 4096


def _largest(shapes: dict[str, tuple[int, ...]]) -> int:
    """Bytes of the largest variable of these shapes, at 8 bytes an item."""
    return max((8 * int(np.prod(shape)) for shape in shapes.values()), default=0)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:200]


def read_checkpoint(path: Path, contacts: Path, k: int, seed_text: str,
                    shapes: dict[str, tuple[int, ...]]):
    """Run ``k``'s values from its checkpoint, or ``(None, reason)``.

    ``shapes``: the shape each variable must have.  Returns ``(values,
    None)`` for a checkpoint that passes every check.  Arrays are checked
    against their expected shapes in their headers, and the headers
    against the zip members' sizes (:func:`condperc._io.npz_headers`),
    before any is read, so a damaged header cannot make the reader
    allocate more than the checkpoint should hold.
    """
    if path.is_symlink() or contacts.is_symlink():
        return None, "a symbolic link"
    if not contacts.is_file():
        return None, f"its contacts file {contacts.name} is missing"
    names = (*shapes, *CHECKPOINT_KEYS)
    try:
        if path.stat().st_size == 0:
            return None, "an empty file"
        with zipfile.ZipFile(path) as zf:
            members = {info.filename for info in zf.infolist()}
        for name in names:
            if f"{name}.npy" not in members:
                return None, f"not a condperc checkpoint (no {name})"
        headers = npz_headers(path, max_bytes=_largest(shapes) + _BOOKKEEPING_BYTES)
        for name, shape in shapes.items():
            if headers[name][0] != shape:
                return None, f"{name} has shape {headers[name][0]}, expected {shape}"
        for name in CHECKPOINT_KEYS:
            if headers[name][0] != ():
                return None, f"{name} has shape {headers[name][0]}, expected ()"
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
            arrays = {name: data[name] for name in names}
    except InputFileError as exc:  # from npz_headers: the headers or sizes are wrong
        return None, f"unreadable ({_one_line(exc).removeprefix(f'{path}: ')})"
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        return None, f"unreadable ({_one_line(exc)})"
    stored = arrays.pop("_checksum")
    if stored.shape != () or str(stored) != _checksum(arrays):
        return None, "its checksum does not match its content"
    run = arrays.pop("_run")
    if run.shape != () or not np.issubdtype(run.dtype, np.integer):
        return None, "its run index is malformed"
    if int(run) != k:
        return None, f"it belongs to run {int(run)}, not run {k}"
    if str(arrays.pop("_seed")) != seed_text:
        return None, "it belongs to another seed"
    try:
        if str(arrays.pop("_contacts_sha256")) != file_sha256(contacts):
            return None, f"contacts/{contacts.name} does not match it (changed or damaged)"
    except OSError as exc:
        return None, f"contacts/{contacts.name} unreadable ({_one_line(exc)})"
    return arrays, None


def contacts_hash(path: Path) -> str | None:
    """The contacts hash a checkpoint records; None if it cannot be read."""
    try:
        with zipfile.ZipFile(path) as zf:
            info = zf.getinfo("_contacts_sha256.npy")
            if info.file_size > 4096:
                return None
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
            return str(data["_contacts_sha256"])
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error):
        return None


#: The ``format`` entry of an etch checkpoint (see :mod:`condperc.mechanics`).
ETCH_FORMAT = "condperc.etch-checkpoint"


def etch_checkpoint_problem(path: Path, params_json: dict) -> str | None:
    """Why the unfinished-etch state at ``path`` cannot be resumed from, or None.

    Reads every array (as the etch would), so that a truncated or flipped
    file is found here rather than half-way into the etch; a state of other
    parameters is a problem too.
    """
    if path.is_symlink():
        return "a symbolic link"
    try:
        if path.stat().st_size == 0:
            return "an empty file"
        npz_headers(path)  # every array holds what its header declares, before any is read
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
            state = {name: data[name] for name in data.files}
    except InputFileError as exc:
        return f"unreadable ({_one_line(exc).removeprefix(f'{path}: ')})"
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error,
            AttributeError) as exc:
        return f"unreadable ({_one_line(exc)})"
    if str(state.get("format", "")) != ETCH_FORMAT:
        return "not an etch checkpoint"
    try:
        same = json.loads(str(state["params_json"])) == params_json
    except (KeyError, ValueError):
        same = False
    return None if same else "a checkpoint of other parameters"
