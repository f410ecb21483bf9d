"""OBJ files read by numpy, in place, validated by the parse itself.

The file is read once into one numpy byte buffer; every step works on it through
numpy views and masks (line ends, keywords, token starts), never on a list of Python
lines. What is read: `v x y z [w | r g b]`, `vn`, `f` with `i`, `i/t`, `i/t/n` or `i//n`
corners (1-based, or negative = relative to the vertices read so far), polygons of any
size (triangulated by geometry.polygon). Everything else (`vt`, `o`, `g`, `s`, `usemtl`,
`mtllib`, `l`, `p`, comments, and a `#` to the end of any line) is skipped. Tabs, CR line
ends and a UTF-8 byte-order mark are whitespace. Every problem is an ObjError naming the
1-based line.

Numbers are read by numpy's C parser in two passes: the `v` and `vn` lines' as floats,
the `f` lines' (two thirds of a mesh's numbers) as integers, four times faster (as
floats again, to name the line, when one of them is not an integer).

Cost: the file is read once into one numpy buffer, blanked and parsed in place; at
the peak a load holds about 6 bytes per byte of the file, most of it the int64 faces
and float64 vertices (docs/stability.md).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from cg4render.geometry.polygon import PolygonError, triangulate_polygons
from cg4render.kernels import kernel

SPACE, NEWLINE, SLASH, HASH = ord(" "), ord("\n"), ord("/"), ord("#")
_OTHER_SPACE = b"\t\r\f\v"


class ObjError(ValueError):
    """A malformed OBJ; the message starts with the 1-based line when there is one."""


HEAD_BYTES = 64 * 1024


def read_obj_file(path: str):
    """(vertices (v, 3) float64, faces (f, 3) int64, vertex_normals (v, 3) or None).

    The file is read once into the buffer that is then parsed in place; its first 64 KiB
    are checked first, so a binary file is refused without reading it. Vertices no face
    uses are dropped (file order kept), like trimesh; with `vn` normals on every corner,
    a vertex is split where its corners carry different normals.
    """
    head = np.fromfile(path, dtype=np.uint8, count=HEAD_BYTES)
    check_text(head, cut=len(head) == HEAD_BYTES)
    text = read_terminated(path)
    tables = obj_tables(text)
    del text                                         # the numbers are parsed: free it
    return mesh_from_tables(*tables)


def read_terminated(path: str) -> np.ndarray:
    """(n + 1,) uint8: the file's n bytes and a newline, so that numpy's number parser,
    which reads C strings, always meets a separator before the buffer's end."""
    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        text = np.empty(size + 1, np.uint8)
        got = fh.readinto(memoryview(text)[:size])
    text[got] = NEWLINE
    return text[:got + 1]


def obj_tables(text: np.ndarray):
    """(kind (l,), counts (l,), values (the numbers of v and vn lines, float64), face
    values (the numbers of f lines, int64 or float64), normal indices or None): every
    line's keyword and number count, read from `text`, the file ending in a newline
    (read_terminated), which the numpy reader overwrites (whitespace and keywords
    blanked). The compiled scan reads the plain OBJ files it accepts; numpy reads the
    rest (parsed_tables), and names the line of any problem."""
    if text[:3].tobytes() == b"\xef\xbb\xbf":
        text = text[3:]
    tables = scanned_tables(text)
    return tables if tables is not None else parsed_tables(text)


def scanned_tables(text: np.ndarray):
    """obj_tables by the compiled scan (cg4render.kernels.objscan), two passes over the
    bytes, or None where it is not built or declines the file. `text` is not changed."""
    scan = kernel("objscan")
    if scan is None:
        return None
    kind = np.empty(np.count_nonzero(text == NEWLINE) + 1, np.uint8)     # (l,)
    counts = np.empty(len(kind), np.int64)                                # (l,)
    sizes = scan.count_tables(text, kind, counts)
    if sizes is None or not np.any(kind == ord("f")):   # no faces: numpy says which error
        return None
    values, face_values, normal_index = (np.empty(n, dtype) for n, dtype in
                                         zip(sizes, (np.float64, np.int64, np.int64)))
    if not scan.read_tables(text, kind, values, face_values, normal_index):
        return None
    return kind, counts, values, face_values, \
        normal_index if np.any(kind == ord("n")) else None


def parsed_tables(text: np.ndarray):
    """obj_tables by numpy, in place over `text` (the reference of the compiled scan)."""
    check_text(text)
    for c in _OTHER_SPACE:                                             # tabs, CR: spaces
        text[text == c] = SPACE
    line_end = np.flatnonzero(text == NEWLINE)
    blank_comments(text, line_end)
    starts = np.concatenate([[0], line_end + 1])                       # (l,) line starts
    ends = np.concatenate([line_end, [len(text)]])
    kind, first = line_kinds(text, starts, ends)
    if not np.any(kind == ord("f")):
        raise ObjError("loads as points only (no faces)" if np.any(kind == ord("v")) else
                       "holds no triangles")
    normal_index = corner_normals(text, starts, kind, first) if np.any(kind == ord("n")) \
        else None
    blank_all_but_numbers(text, starts, ends, kind, first)
    counts = tokens_per_line(text, starts)
    # the face lines' numbers apart: integers parse several times faster than floats
    face = kind == ord("f")
    face_text = np.where(np.repeat(face, np.diff(np.append(starts, len(text)))), text,
                         np.uint8(SPACE))
    text[face_text != SPACE] = SPACE
    text[-1] = face_text[-1] = NEWLINE
    numbered = counts > 0
    values = numbers_of(text, starts, ends, numbered & ~face, np.float64, counts[~face].sum())
    face_values = numbers_of(face_text, starts, ends, face, np.int64, counts[face].sum())
    if face_values is None or np.any(np.abs(face_values) >= 2 ** 53):
        # not all integers (or absurdly large): as floats, for face_indices to name the line
        face_values = numbers_of(face_text, starts, ends, face, np.float64,
                                 counts[face].sum())
    if values is None or face_values is None:   # the first line, of either text, that fails
        stops = np.append(starts[1:], len(text))
        bad = min(first_bad_line(t, stops) for t, v in ((text, values),
                                                        (face_text, face_values)) if v is None)
        raise ObjError(f"line {bad + 1}: not a number")
    return kind, counts, values, face_values, normal_index


def mesh_from_tables(kind, counts, values, face_values, normal_index):
    """read_obj_file's result from obj_tables' tables."""
    face = kind == ord("f")
    other_counts = np.where(face, 0, counts)                 # offsets into `values`
    vertices = line_numbers(kind == ord("v"), other_counts, values, 3, "a vertex needs 3 "
                            "coordinates (truncated file?)")
    normals = line_numbers(kind == ord("n"), other_counts, values, 3, "a normal needs 3 "
                           "coordinates") if np.any(kind == ord("n")) else None
    face_line = np.flatnonzero(face)
    size = counts[face_line]
    if np.any(size < 3):
        raise ObjError(f"line {face_line[np.argmax(size < 3)] + 1}: a face needs at least "
                       "3 corners (truncated file?)")
    corners = face_indices(face_line, size, np.where(face, counts, 0), face_values)  # (c,)
    del values, face_values
    if normal_index is not None and len(normal_index) != len(corners):
        normal_index = None                      # not every corner names a normal
    if np.any(corners <= 0):
        polygon = np.repeat(np.arange(len(size)), size)                  # (c,)
        if np.any(corners == 0):
            bad = face_line[polygon[np.argmax(corners == 0)]] + 1
            raise ObjError(f"line {bad}: face corner index 0 (OBJ indices count from 1)")
        # relative indices count back from the vertices read before the face's line
        before = np.cumsum(kind == ord("v"))[face_line][polygon]         # (c,)
        corners = np.where(corners < 0, corners + before, corners - 1)
    else:
        corners -= 1
    if corners.min() < 0 or corners.max() >= len(vertices):
        raise ObjError(f"face indices out of range (1..{len(vertices)})")
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise ObjError(f"{bad} vertices have NaN or Inf coordinates")
    try:
        triangles = triangulate_polygons(vertices, corners, size)        # (f, 3) corner ids
    except PolygonError as exc:
        raise ObjError(f"line {face_line[exc.polygon] + 1}: {exc}") from None
    triangulated = corners.reshape(-1, 3) if len(triangles) * 3 == len(corners) else \
        corners[triangles]                                                # all triangles: a view
    if normal_index is not None and np.all(normal_index != 0):
        n_corner = np.where(normal_index < 0, normal_index + len(normals), normal_index - 1)
        if n_corner.min() >= 0 and n_corner.max() < len(normals):
            return split_by_normal(vertices, triangulated, n_corner[triangles], normals)
    return (*used_vertices(vertices, triangulated), None)


def check_text(text: np.ndarray, cut: bool = False) -> None:
    """ObjError at the first NUL byte or invalid UTF-8 sequence (a binary file).

    cut : the text is the head of a longer file (may end inside a UTF-8 sequence).
    """
    nul = np.flatnonzero(text == 0)
    bad = int(nul[0]) if len(nul) else -1
    if len(text) and text.max() >= 0x80:                  # not ASCII: check the UTF-8
        try:
            text.tobytes().decode("utf-8")
        except UnicodeDecodeError as exc:
            if not (cut and exc.reason == "unexpected end of data"):
                bad = exc.start if bad < 0 else min(bad, exc.start)
    if bad >= 0:
        line = int(np.count_nonzero(text[:bad] == NEWLINE)) + 1
        raise ObjError(f"line {line}: not a text OBJ file (binary data)")


def blank_comments(text: np.ndarray, line_end: np.ndarray) -> None:
    """In place: spaces from each line's first `#` to its end (`f 1 2 3 # a note`).

    line_end : (l,) the positions of the newlines; the text ends in one.
    """
    hashes = np.flatnonzero(text == HASH)
    if not len(hashes):
        return
    stop = line_end[np.searchsorted(line_end, hashes)]                 # the newline after each #
    first = np.concatenate([[True], stop[1:] != stop[:-1]])            # one run per line
    step = np.zeros(len(text) + 1, np.int8)                            # +1 in, -1 out
    step[hashes[first]] = 1
    step[stop[first]] -= 1
    text[np.cumsum(step[:-1], dtype=np.int8).view(bool)] = SPACE


def line_kinds(text: np.ndarray, starts: np.ndarray, ends: np.ndarray):
    """((l,) uint8 per line: ord('v') vertex, ord('n') normal, ord('f') face, 0 other;
    (l,) index of each line's first non-space byte). A keyword is the first token."""
    first = first_nonspace(text, starts, ends)                          # (l,)
    padded = np.concatenate([text, np.full(3, SPACE, np.uint8)])
    c0, c1, c2 = padded[first], padded[first + 1], padded[first + 2]
    c1_ends = (c1 == SPACE) | (first + 1 >= ends)                       # a 1-letter keyword
    c2_ends = (c2 == SPACE) | (first + 2 >= ends)
    kind = np.zeros(len(starts), np.uint8)
    kind[(c0 == ord("v")) & c1_ends] = ord("v")
    kind[(c0 == ord("f")) & c1_ends] = ord("f")
    kind[(c0 == ord("v")) & (c1 == ord("n")) & c2_ends] = ord("n")
    return kind, first


def first_nonspace(text, starts, ends) -> np.ndarray:
    """(l,) index of each line's first non-space byte (its end if it has none)."""
    first = starts.copy()
    last = len(text) - 1
    lead = np.flatnonzero((first < ends) & (text[np.minimum(first, last)] == SPACE))
    while len(lead):                  # one pass per leading space, over those lines only
        first[lead] += 1
        lead = lead[(first[lead] < ends[lead]) & (text[np.minimum(first[lead], last)] == SPACE)]
    return first


def blank_all_but_numbers(text, starts, ends, kind, first) -> None:
    """In place: spaces over keywords, over every line not v/vn/f, and over the /t/n
    fields of face corners, so that only the numbers to read are left."""
    other = kind == 0
    if other.any():                                     # comments, vt, o, g, s, usemtl...
        length = np.diff(np.concatenate([starts, [len(text)]]))
        text[np.repeat(other, length)] = SPACE
    text[first[kind != 0]] = SPACE                                      # v, f, the v of vn
    text[first[kind == ord("n")] + 1] = SPACE                           # the n of vn
    slash = np.flatnonzero(text == SLASH)
    if len(slash):            # blank from each corner's first slash to the corner's end
        blank_fields(text, slash, slash)


def blank_fields(text, slash, start) -> None:
    """In place: spaces from each `start` (a position at or after one of the sorted
    `slash` positions) to the end of its token."""
    blank = np.flatnonzero((text == SPACE) | (text == NEWLINE))
    stop = np.append(blank, len(text))[np.searchsorted(blank, start)]   # token ends
    first = np.concatenate([[True], stop[1:] != stop[:-1]])            # one run per token
    step = np.zeros(len(text) + 1, np.int8)                            # +1 in, -1 out
    step[start[first]] = 1
    step[stop[first]] -= 1
    text[np.cumsum(step[:-1], dtype=np.int8).view(bool)] = SPACE


def tokens_per_line(text, starts) -> np.ndarray:
    """(l,) token count per line."""
    blank = (text == SPACE) | (text == NEWLINE)
    token_start = ~blank
    token_start[1:] &= blank[:-1]
    # token starts (one int per token) counted between line starts
    return np.diff(np.searchsorted(np.flatnonzero(token_start),
                                   np.append(starts, len(text))))


def numbers_of(text, starts, ends, lines, dtype, count: int):
    """All `count` numbers of `text` in file order, as `dtype`; None if a token is not
    one (for int64: not an integer). Only the bytes from the first to the last of the
    chosen `lines` (l,) bool are read: `text` is blank outside them."""
    chosen = np.flatnonzero(lines)
    if not len(chosen):
        return np.zeros(0, dtype) if count == 0 else None
    a, b = starts[chosen[0]], ends[chosen[-1]] + 1        # through the last line's newline
    inside = starts[chosen[0]:chosen[-1] + 1] - a
    values = parse_chunked(text[a:b], inside, dtype)
    return values if values is not None and len(values) == count else None


def line_numbers(lines, counts, values, need, message):
    """(l, need) the first `need` numbers of each chosen line."""
    line_no = np.flatnonzero(lines)
    have = counts[line_no]
    if np.any(have < need):
        raise ObjError(f"line {line_no[np.argmax(have < need)] + 1}: {message}")
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])[line_no]       # (l,)
    return values[first[:, None] + np.arange(need)]


def face_indices(face_line, size, counts, values):
    """(c,) int64 corner indices of the faces, as written (checked to be integers)."""
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])[face_line]
    at = np.repeat(first - np.concatenate([[0], np.cumsum(size)[:-1]]), size) + \
        np.arange(int(size.sum()))
    raw = values[at]
    if raw.dtype.kind == "i":                      # parsed as integers
        return raw
    whole = (raw == np.floor(raw)) & (np.abs(raw) < 2.0 ** 53)
    if not whole.all():
        bad = face_line[np.repeat(np.arange(len(size)), size)[np.argmax(~whole)]] + 1
        raise ObjError(f"line {bad}: a face corner is not an integer index")
    return raw.astype(np.int64)


def corner_normals(text, starts, kind, first) -> np.ndarray:
    """(k,) int64 normal index n of each face corner i/t/n or i//n, in file order, read
    from the face lines before they are blanked; k < corners if some corner has none."""
    slash = np.flatnonzero(text == SLASH)
    line = np.searchsorted(starts, slash, side="right") - 1
    slash = slash[kind[line] == ord("f")]                              # in face lines only
    blank = np.flatnonzero((text == SPACE) | (text == NEWLINE))
    token = np.searchsorted(blank, slash)                              # token id per slash
    second = np.zeros(len(slash), bool)                                # 2nd slash of token
    second[1:] = token[1:] == token[:-1]
    keep = np.full(len(text), SPACE, np.uint8)
    runs = slash[second] + 1
    stop = np.append(blank, len(text))[token[second]]
    step = np.zeros(len(text) + 1, np.int8)
    step[runs] = 1
    step[stop] -= 1
    inside = np.cumsum(step[:-1], dtype=np.int8).view(bool)
    keep[inside] = text[inside]
    values = parse(keep, np.int64) if inside.any() else np.zeros(0, np.int64)
    if values is None or len(values) != len(runs):
        raise ObjError("a face corner's normal index is not an integer")
    return values


def parse(text: np.ndarray, dtype):
    """All space-separated numbers of `text` (uint8), or None if a token is not one."""
    if not len(text) or text.max() <= SPACE:  # blank (numpy would read one -1 from it)
        return np.zeros(0, dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            text.flags.writeable = False             # fromstring reads it without a copy
            return np.fromstring(text, dtype=dtype, sep=" ")
        except (ValueError, TypeError):
            return None


# numpy's text parser holds about 10 bytes per byte of its input while it works: parsing
# 1 MiB at a time bounds that to a constant
PARSE_CHUNK = 1 << 20


def parse_chunked(text: np.ndarray, starts: np.ndarray, dtype=np.float64):
    """parse(text, dtype) in pieces of about PARSE_CHUNK bytes cut at line starts."""
    cuts = np.concatenate([[0], starts[np.searchsorted(
        starts, np.arange(PARSE_CHUNK, len(text), PARSE_CHUNK))], [len(text)]])
    cuts = cuts[np.append(True, cuts[1:] > cuts[:-1])]      # ascending, without repeats
    pieces = []
    for a, b in zip(cuts[:-1], cuts[1:]):     # one pass per MiB of the file
        piece = parse(text[a:b], dtype)
        if piece is None:
            return None
        pieces.append(piece)
    return np.concatenate(pieces) if pieces else np.zeros(0, dtype)


def first_bad_line(text: np.ndarray, ends: np.ndarray) -> int:
    """0-based index of the first line whose numbers do not parse (bisection over the
    line ends: a few parses of prefixes, on the error path only)."""
    lo, hi = 0, len(ends) - 1                      # the prefix through line hi fails
    while lo < hi:
        mid = (lo + hi) // 2
        if parse(text[:ends[mid] + 1], np.float64) is None:      # with its newline
            hi = mid
        else:
            lo = mid + 1
    return lo


def used_vertices(vertices, faces):
    """Only the vertices some face uses, in file order, and the faces renumbered."""
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if used.all():
        return vertices, faces
    return vertices[used], (np.cumsum(used) - 1)[faces]


def split_by_normal(vertices, faces, face_normal, normals):
    """(vertices, faces, normals) with one vertex per (vertex, normal) pair the faces use,
    in file order of the vertices: a vertex whose corners carry different normals (a
    crease the file draws) is split.

    faces, face_normal : (f, 3) vertex and normal index of each triangle corner.
    """
    n = len(normals)
    unique_pair, row = np.unique(faces * n + face_normal, return_inverse=True)
    return (vertices[unique_pair // n], row.reshape(-1, 3).astype(np.int64),
            normals[unique_pair % n])
