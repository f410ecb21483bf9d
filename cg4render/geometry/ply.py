"""PLY files (ASCII and binary, either byte order) read by numpy, checked as they are read.

Any elements and properties are accepted; what is kept is the vertex element's x, y, z
(and nx, ny, nz when all three are there) and the face element's `vertex_indices` (or
`vertex_index`) lists, of any sizes, triangulated by geometry.polygon. Binary records
whose lists all have one size are one strided numpy view; records of mixed sizes (a
mesh of triangles and quads) are found by following each record's length from the
first one, by pointer doubling (about log2(records) passes over the element's bytes).
ASCII elements are one line each, checked token by token against the header.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from cg4render.geometry.polygon import PolygonError, triangulate_polygons

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
          "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
          "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
          "float64": "f8"}


class PlyError(ValueError):
    """A malformed PLY file."""


@dataclass
class Property:
    name: str
    type: str                      # numpy type code without byte order ("u1", "f4", ...)
    count_type: str | None = None  # for a list: the type of its length


@dataclass
class Element:
    name: str
    count: int
    properties: list


def read_ply_file(path: str):
    """(vertices (v, 3) float64, faces (f, 3) int64, vertex normals (v, 3) or None)."""
    data = np.fromfile(path, dtype=np.uint8)
    return read_ply(data)


def read_ply(data: np.ndarray):
    fmt, elements, body = parse_header(data)
    if fmt == "ascii":
        columns = read_ascii(data, body, elements)
    else:
        columns = read_binary(data, body, elements, "<" if "little" in fmt else ">")
    return mesh_arrays(elements, columns)


def parse_header(data: np.ndarray):
    """(format, [Element], offset of the body) from the header's lines."""
    head = data[:64 * 1024].tobytes()
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        raise PlyError("PLY header has no end_header (truncated or not a PLY file)")
    body = head.index(b"\n", end) + 1 if b"\n" in head[end:] else len(head)
    fmt, elements = None, []
    for raw in head[:end].decode("ascii", "replace").splitlines()[1:]:
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append(Element(words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            if words[1] == "list" and len(words) == 5 and words[2] in _TYPES \
                    and words[3] in _TYPES:
                elements[-1].properties.append(Property(words[4], _TYPES[words[3]],
                                                        _TYPES[words[2]]))
            elif len(words) == 3 and words[1] in _TYPES:
                elements[-1].properties.append(Property(words[2], _TYPES[words[1]]))
            else:
                raise PlyError(f"PLY header: cannot read {raw.strip()[:60]!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise PlyError(f"PLY header: unknown format {fmt!r}")
    return fmt, elements, body


# ---------------------------------------------------------------------------------------
# ASCII: one element per line

def read_ascii(data, body, elements):
    """{(element, property): values} for the vertex coordinates and face lists."""
    text = np.append(data[body:], np.uint8(ord("\n")))   # a separator at the end
    for c in b"\t\r":
        text[text == c] = ord(" ")
    line_end = np.flatnonzero(text == ord("\n"))
    starts = np.concatenate([[0], line_end + 1])
    blank = (text == ord(" ")) | (text == ord("\n"))
    token_start = ~blank
    token_start[1:] &= blank[:-1]
    counts = np.diff(np.searchsorted(np.flatnonzero(token_start),
                                     np.append(starts, len(text))))   # tokens per line
    lines = np.flatnonzero(counts > 0)                  # blank lines carry nothing
    text.flags.writeable = False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            values = np.fromstring(text, dtype=np.float64, sep=" ")
        except ValueError:
            raise PlyError("PLY body holds a token that is not a number") from None
    first_token = np.concatenate([[0], np.cumsum(counts)[:-1]])[lines]
    n_tokens = counts[lines]
    columns, row = {}, 0
    header_lines = int(np.count_nonzero(data[:body] == ord("\n")))
    for el in elements:
        if row + el.count > len(lines):
            raise PlyError(f"truncated: the header says {el.count} {el.name} lines, the "
                           f"file has {max(len(lines) - row, 0)}")
        at = first_token[row:row + el.count].copy()     # (n,) token offsets of the lines
        end = at + n_tokens[row:row + el.count]
        for prop in el.properties:
            if prop.count_type is None:
                check_inside(at, end, el, row, header_lines, lines)
                columns[el.name, prop.name] = values[at]
                at = at + 1
            else:
                check_inside(at, end, el, row, header_lines, lines)
                size = values[at]
                if np.any(size != np.floor(size)) or np.any(size < 0):
                    bad = int(np.argmax((size != np.floor(size)) | (size < 0)))
                    raise PlyError(f"line {header_lines + lines[row + bad] + 1}: "
                                   f"bad list length {size[bad]:g}")
                size = size.astype(np.int64)
                check_inside(at + size, end, el, row, header_lines, lines)
                items = np.repeat(at + 1 - np.concatenate([[0], np.cumsum(size)[:-1]]),
                                  size) + np.arange(int(size.sum()))
                columns[el.name, prop.name] = (size, values[items])
                at = at + 1 + size
        extra = np.flatnonzero(at != end)
        if len(extra):
            raise PlyError(f"line {header_lines + lines[row + extra[0]] + 1}: {el.name} "
                           f"has {int(end[extra[0]] - at[extra[0]])} values more than the "
                           "header lists")
        row += el.count
    if row < len(lines):     # a header count too small would drop the rest unseen
        raise PlyError(f"line {header_lines + lines[row] + 1}: more lines than the header "
                       f"counts ({', '.join(f'{el.count} {el.name}' for el in elements)})")
    return columns


def check_inside(at, end, el, row, header_lines, lines):
    """PlyError at the first line whose next value (at) is past its end."""
    short = at >= end
    if short.any():
        bad = int(np.argmax(short))
        raise PlyError(f"line {header_lines + lines[row + bad] + 1}: a {el.name} line has "
                       "fewer values than the header lists (truncated?)")


# ---------------------------------------------------------------------------------------
# Binary: records, fixed or of varying length

def read_binary(data, body, elements, order):
    """{(element, property): values} for every element up to the face element."""
    columns, offset = {}, body
    for el in elements:
        if el.name not in ("vertex", "face") and all(p.count_type is None
                                                     for p in el.properties):
            offset += el.count * sum(np.dtype(p.type).itemsize for p in el.properties)
            continue
        fixed = fixed_records(data, offset, el, order)
        if fixed is not None:
            records, offset = fixed
            for prop in el.properties:
                columns[el.name, prop.name] = records[prop.name] if prop.count_type is None \
                    else (records[prop.name + "\0n"].astype(np.int64),
                          records[prop.name].reshape(-1))
            if el.name == "face":
                break
            continue
        starts, offset = record_starts(data, offset, el, order)
        pos = starts
        for prop in el.properties:
            if prop.count_type is None:
                columns[el.name, prop.name] = gather(data, pos, order + prop.type)
                pos = pos + np.dtype(prop.type).itemsize
            else:
                size = gather(data, pos, order + prop.count_type).astype(np.int64)
                pos = pos + np.dtype(prop.count_type).itemsize
                item = np.dtype(prop.type).itemsize
                at = np.repeat(pos - np.concatenate([[0], np.cumsum(size)[:-1]]) * item,
                               size) + np.arange(int(size.sum())) * item
                columns[el.name, prop.name] = (size, gather(data, at, order + prop.type))
                pos = pos + size * item
        if el.name == "face":
            break
    return columns


def gather(data, pos, code):
    """(n,) values of numpy type `code` starting at byte offsets `pos` of `data`."""
    size = np.dtype(code).itemsize
    if len(pos) and (pos.min() < 0 or pos.max() + size > len(data)):
        raise PlyError("truncated: the data ends before the header's elements do")
    index = pos[:, None] + np.arange(size)
    return data[index].copy().view(code).reshape(-1)


def fixed_records(data, offset, el, order):
    """(structured view of the records, offset after them) when every list of `el` has
    the length it has in the first record; else None. No copy: a numpy view."""
    if el.count == 0 or offset >= len(data):
        return None
    fields, at = [], offset
    for prop in el.properties:
        if prop.count_type is None:
            fields.append((prop.name, order + prop.type))
            at += np.dtype(prop.type).itemsize
        else:
            csize = np.dtype(prop.count_type).itemsize
            if at + csize > len(data):
                return None
            n = int(data[at:at + csize].view(order + prop.count_type)[0])
            fields += [(prop.name + "\0n", order + prop.count_type),
                       (prop.name, order + prop.type, (n,))]
            at += csize + n * np.dtype(prop.type).itemsize
    dtype = np.dtype(fields)
    end = offset + el.count * dtype.itemsize
    if end > len(data):
        return None
    records = data[offset:end].view(dtype)
    for prop in el.properties:
        if prop.count_type is not None and \
                np.any(records[prop.name + "\0n"] != records[prop.name].shape[1]):
            return None
    return records, end


def record_length(data, pos, el, order):
    """(n,) byte length of a record starting at each of `pos` (reading its list sizes)."""
    length = np.zeros(len(pos), np.int64)
    for prop in el.properties:
        if prop.count_type is None:
            length += np.dtype(prop.type).itemsize
        else:
            csize = np.dtype(prop.count_type).itemsize
            at = np.minimum(pos + length, len(data) - csize)
            count = data[at[:, None] + np.arange(csize)].copy().view(
                order + prop.count_type).reshape(-1).astype(np.int64)
            length += csize + count * np.dtype(prop.type).itemsize
    return length


def record_starts(data, offset, el, order):
    """((count,) byte offset of each record of `el`, the offset after its last record)."""
    if el.count == 0:
        return np.zeros(0, np.int64), offset
    first = record_length(data, np.array([offset]), el, order)[0]
    uniform = offset + np.arange(el.count, dtype=np.int64) * first
    if uniform[-1] + first <= len(data) and \
            np.all(record_length(data, uniform, el, order) == first):
        return uniform, offset + el.count * first
    # lengths vary: next(p) = p + length(p) for every byte p of the rest of the file,
    # then the chain from `offset` by doubling: 2^k records known after k passes
    rest = np.arange(offset, len(data), dtype=np.int64)
    nxt = np.minimum(rest + np.maximum(record_length(data, rest, el, order), 1),
                     len(data)) - offset
    nxt = np.append(nxt, len(rest))                     # len(rest): past the end
    chain = np.array([0], np.int64)
    jump = nxt
    while len(chain) < el.count + 1:
        more = jump[chain]
        chain = np.concatenate([chain, more])
        jump = jump[jump]
    chain = chain[:el.count + 1]
    if chain[-1] > len(rest) or np.any(chain[:-1] >= len(rest)):
        raise PlyError(f"truncated: the data ends before {el.count} {el.name} records do")
    return chain[:-1] + offset, int(chain[-1]) + offset


# ---------------------------------------------------------------------------------------
# Columns to a mesh

def mesh_arrays(elements, columns):
    names = {el.name for el in elements}
    if "vertex" not in names:
        raise PlyError("holds no vertex element")
    if not all(("vertex", a) in columns for a in "xyz"):
        raise PlyError("the vertex element has no x, y, z")
    vertices = np.column_stack([columns["vertex", a] for a in "xyz"]).astype(np.float64)
    lists = columns.get(("face", "vertex_indices"), columns.get(("face", "vertex_index")))
    if lists is None:
        raise PlyError("loads as points only (no faces)")
    size, corners = lists
    if len(size) == 0:
        raise PlyError("holds no triangles")
    if np.any(size < 3):
        raise PlyError(f"face {int(np.argmax(size < 3))} has {int(size[size < 3][0])} "
                       "corners (at least 3 are needed)")
    if np.any(corners != np.floor(corners)):
        raise PlyError("a face corner index is not an integer")
    corners = corners.astype(np.int64)
    if corners.min() < 0 or corners.max() >= len(vertices):
        raise PlyError(f"face indices out of range (0..{len(vertices) - 1})")
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise PlyError(f"{bad} vertices have NaN or Inf coordinates")
    try:
        faces = corners[triangulate_polygons(vertices, corners, size)]
    except PolygonError as exc:
        raise PlyError(f"face {exc.polygon}: {exc}") from None
    normals = None
    if all(("vertex", a) in columns for a in ("nx", "ny", "nz")):
        normals = np.column_stack([columns["vertex", a] for a in ("nx", "ny", "nz")]
                                  ).astype(np.float64)
        if not np.isfinite(normals).all():
            normals = None
    return vertices, faces, normals
