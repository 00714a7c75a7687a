"""A vectorised first pass over a SPICE resistor deck, for large machine-written decks.

:func:`scan_deck` splits the bytes of a deck into tokens with NumPy (no
Python statement per line), and returns the elements of a deck that uses
only the plain subset of what :func:`condperc.circuit.read_netlist` reads:
ASCII text, resistor lines of exactly four tokens, DC source lines, ``*``
comments, ``.op`` and ``.end``.  Anything else (a ``+`` continuation, an
inline ``;`` or ``$`` comment, a backquote, another element or dot card,
a node name SPICE would not accept, a duplicate name, a self-loop, two
voltage sources, a token over :data:`MAX_TOKEN`) makes it return ``None``,
and the line-by-line reader then parses the deck and names the offending
line.  So the scan only decides how fast a deck is read, never what it
reads to.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Longest token (bytes) the scan handles; longer ones go to the line-by-line reader.
MAX_TOKEN = 64

# bytes of a node name once lower-cased (condperc.circuit._netlist._NODE), and 0,
# the padding of the token matrices
_NODE_BYTE = np.zeros(256, dtype=bool)
_NODE_BYTE[list(b"abcdefghijklmnopqrstuvwxyz0123456789_.:#[]+-")] = True
_NODE_BYTE[0] = True
# ';' and '$' start inline comments and '`' a shell command: lines with them go to
# the line-by-line reader
_MARKS = (b";", b"$", b"`")
_GND = np.frombuffer(b"gnd\0\0\0\0\0", dtype=np.uint64)[0]


class DeckScan(NamedTuple):
    """The elements of a plain deck, in line order (see :func:`scan_deck`)."""

    title: str
    node_names: list[str]          # lower case, ground as "0", in order of first use
    edges: np.ndarray              # (R, 2) node indices of the resistors
    resistor_names: list[str]
    value_tokens: list[str]        # the distinct resistance tokens ...
    value_index: np.ndarray        # ... and which one each resistor has
    sources: list[tuple[str, str, int, int, list[str]]]  # kind, name, n+, n-, all tokens
    ground: int | None


def _token_matrix(win: np.ndarray, start: np.ndarray, stop: np.ndarray) -> np.ndarray:
    """Tokens ``[start, stop)`` as rows of a zero-padded (n, width) byte matrix.

    ``win`` is the (len, MAX_TOKEN) sliding-window view of the deck's bytes.
    """
    length = stop - start
    width = int(length.max()) if start.size else 1
    mat = win[start, :width]
    mat *= np.arange(width) < length[:, None]
    return mat


def _lower(mat: np.ndarray) -> np.ndarray:
    upper = (mat >= ord("A")) & (mat <= ord("Z"))
    return mat | (upper.view(np.uint8) << 5)


def _keys(mat: np.ndarray) -> np.ndarray:
    """One hashable scalar per row: uint64 for up to 8 bytes, else a bytes string."""
    n, width = mat.shape
    if width <= 8:
        pad = np.zeros((n, 8), dtype=np.uint8)
        pad[:, :width] = mat
        return pad.view(np.uint64).ravel()
    return np.ascontiguousarray(mat).view(f"S{width}").ravel()


def _strings(mat: np.ndarray) -> list[str]:
    """The rows of a token matrix as str (the zero padding dropped)."""
    if mat.shape[0] == 0:
        return []
    lines = np.empty((mat.shape[0], mat.shape[1] + 1), dtype=np.uint8)
    lines[:, :-1] = mat
    lines[:, -1] = 10
    return lines.tobytes().replace(b"\0", b"").decode("ascii").split("\n")[:-1]


def _first_rows(codes: np.ndarray, n_distinct: int) -> np.ndarray:
    """The first row of each code (codes numbered in order of first appearance)."""
    first = np.empty(n_distinct, dtype=np.int64)
    first[codes[::-1]] = np.arange(codes.size - 1, -1, -1)
    return first


def scan_deck(text: str) -> DeckScan | None:
    """The elements of a plain deck, or ``None`` for the line-by-line reader.

    A plain deck is ASCII with CR LF or LF line breaks; after the title line
    every line before the first ``.end`` is blank, a ``*`` comment, ``.op``,
    ``R<name> <node> <node> <value>``, or a ``V``/``I`` source of at least
    four tokens, with no ``;``, ``$`` or backquote outside comments; names
    are distinct (case-insensitive), node names valid, and no resistor joins
    a node to itself.  Values are returned as tokens, parsed by the caller.
    """
    if not text.isascii():
        return None
    data = text.encode("ascii")
    cut = data.find(b"\n")
    if cut < 0:
        return None
    title = data[:cut].decode("ascii").strip()
    # the body between two line feeds, and MAX_TOKEN bytes of slack for the windows
    body = b"\n" + data[cut + 1:] + b"\n" * (MAX_TOKEN + 1)
    buf = np.frombuffer(body, dtype=np.uint8)
    newline, tab, cr = buf == 10, buf == 9, buf == 13
    # control bytes: only tab, line feed, and carriage return before a line feed
    if (np.count_nonzero(buf < 32) != np.count_nonzero(newline | tab | cr)
            or b"\x7f" in body or np.any(cr[:-1] & ~newline[1:])):
        return None
    tok = ~(newline | tab | cr | (buf == 32))
    # token starts and line feeds in one sorted pass: the line of a token is the
    # number of line feeds before it (line 0 starts after the title's)
    begins = tok[1:] & ~tok[:-1]
    event = np.flatnonzero(begins | newline[1:]) + 1
    is_nl = newline[event]
    line_no = np.cumsum(is_nl)
    start = event[~is_nl]
    line_of = line_no[~is_nl]
    stop = np.flatnonzero(tok[:-1] & ~tok[1:]) + 1
    line_end = event[is_nl]
    n_tok = np.bincount(line_of, minlength=line_end.size)
    first_tok = np.concatenate(([0], np.cumsum(n_tok)[:-1]))
    lines = np.flatnonzero(n_tok)
    # the first byte of a line, lower-cased: '*', '.', 'r', 'v', 'i' (| 0x20 maps no
    # other accepted byte onto these)
    kind = buf[start[first_tok[lines]]] | 0x20
    # the dot cards up to the first .end: only .op alone on its line
    n_lines = line_end.size
    for line in lines[kind == ord(".")]:
        words = body[start[first_tok[line]]: line_end[line]].split()
        head = words[0].lower()
        if head == b".end":
            n_lines = int(line)
            break
        if head != b".op" or len(words) != 1:
            return None
    live = lines < n_lines
    lines, kind = lines[live], kind[live]
    if any(mark in body for mark in _MARKS):
        marks = np.flatnonzero((buf == 59) | (buf == 36) | (buf == 96))
        marked = np.searchsorted(line_end, marks)
        marked = marked[marked <= n_lines]  # the .end line too (a backquote on it is refused)
        # a marked line that is not a comment
        if marked.size and np.any(buf[start[first_tok[marked]]] != ord("*")):
            return None
    is_r = kind == ord("r")
    element = is_r | (kind == ord("v")) | (kind == ord("i"))
    if not np.all(element | (kind == ord("*")) | (kind == ord("."))):
        return None
    el_lines = lines[element]
    el_first = first_tok[el_lines]
    el_r = is_r[element]
    if np.any(n_tok[el_lines[el_r]] != 4) or np.any(n_tok[el_lines[~el_r]] < 4):
        return None
    if np.all(el_r):
        return None  # no voltage source
    n_el = el_lines.size
    # name, n+, n- of every element and the value of every resistor
    tokens = np.concatenate((el_first, el_first + 1, el_first + 2, el_first[el_r] + 3))
    if int((stop[tokens] - start[tokens]).max()) > MAX_TOKEN:
        return None
    win = np.lib.stride_tricks.sliding_window_view(buf, MAX_TOKEN)
    # nodes: n+ and n- of every element in line order, numbered by first use
    node_tok = np.empty(2 * n_el, dtype=np.int64)
    node_tok[0::2] = el_first + 1
    node_tok[1::2] = el_first + 2
    nodes = _lower(_token_matrix(win, start[node_tok], stop[node_tok]))
    keys = _keys(nodes)
    gnd = keys == (_GND if keys.dtype == np.uint64 else b"gnd")
    if gnd.any():  # gnd is node 0
        nodes[gnd] = 0
        nodes[gnd, 0] = ord("0")
        keys = _keys(nodes)
    import pandas as pd  # heavy (0.4 s): its hash factorisation, loaded by the first deck

    codes, distinct = pd.factorize(keys)
    node_rows = nodes[_first_rows(codes, len(distinct))]
    if not np.all(_NODE_BYTE[node_rows]):
        return None
    node_names = _strings(node_rows)
    ends = codes.reshape(-1, 2)
    r_edges = ends[el_r]
    if np.any(r_edges[:, 0] == r_edges[:, 1]):
        return None
    # element names: distinct without regard to case
    names_mat = _token_matrix(win, start[el_first], stop[el_first])
    if pd.unique(_keys(_lower(names_mat))).size != n_el:
        return None
    values = _token_matrix(win, start[el_first[el_r] + 3], stop[el_first[el_r] + 3])
    value_index, distinct = pd.factorize(_keys(values))
    value_tokens = _strings(values[_first_rows(value_index, len(distinct))])
    sources = []
    for j in np.flatnonzero(~el_r):
        line = int(el_lines[j])
        words = body[start[first_tok[line]]: line_end[line]].decode("ascii").split()
        sources.append((words[0][0].lower(), words[0], int(ends[j, 0]), int(ends[j, 1]), words))
    ground = node_names.index("0") if "0" in node_names else None
    return DeckScan(title, node_names, r_edges.astype(np.int64).reshape(-1, 2),
                    _strings(names_mat[el_r]), value_tokens, value_index.astype(np.int64),
                    sources, ground)
