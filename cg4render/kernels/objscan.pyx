# cython: language_level=3
"""OBJ text to its tables in two passes over the bytes: geometry.objfast.obj_tables' twin.

The scan reads the plain OBJ a writer produces: `v`, `vn` and `f` lines of decimal
numbers (`f` corners `i`, `i/t`, `i/t/n`, `i//n`), any other line skipped, `#` to the end
of a line a comment. Anything else it declines (count_tables gives None, read_tables
False), and the numpy reader, the reference, reads the file and names the line of any
problem: a NUL or non-ASCII byte, a token that is not a plain decimal (nan, inf, `+1`,
`0x1p3`, `1.5` as a corner), a slash outside a face corner, a corner with more than two
slashes or none before its first slash, an integer of more than 15 digits.

Numbers are the ones numpy's parser gives. A decimal d1 d2 ... dk x 10^e whose digits
make an integer m < 2^53 and whose |e| <= 22 is m * 10^e (or m / 10^-e): both operands
exact, so the one IEEE operation is the correctly rounded value, the double every
correct parser returns (Clinger's fast path). Any other decimal goes to Python's own
parser, PyOS_string_to_double, which numpy's parser calls.

Whitespace is numpy's: space, tab, CR, form feed and vertical tab separate tokens, a
newline ends a line.
"""

from cpython.object cimport PyObject
from libc.stdint cimport int64_t, uint8_t

cdef extern from "Python.h":
    # overflow_exception NULL: an overflow gives +-inf, as in numpy's parser
    double PyOS_string_to_double(const char *s, char **endptr,
                                 PyObject *overflow_exception) except? -1.0

# 10^0 .. 10^22: the powers of ten a double holds exactly
cdef double[23] POW10 = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
                         1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22]

# the largest integer significand that is exact in a double: 2^53
cdef int64_t EXACT_SIGNIFICAND = 9007199254740992
# the most digits a corner index may have (below 2^53, as the numpy reader requires)
cdef int MAX_INDEX_DIGITS = 15

# line kinds, as objfast names them
cdef uint8_t KIND_V = 118     # ord("v")
cdef uint8_t KIND_N = 110     # ord("n"): vn
cdef uint8_t KIND_F = 102     # ord("f")


cdef inline bint is_space(uint8_t c) noexcept nogil:
    """numpy's separators within a line: space, tab, CR, form feed, vertical tab."""
    return c == 32 or c == 9 or c == 13 or c == 12 or c == 11


cdef inline bint ends_token(uint8_t c) noexcept nogil:
    """A token ends at whitespace, a newline or a comment's `#`."""
    return is_space(c) or c == 10 or c == 35


cdef inline bint is_digit(uint8_t c) noexcept nogil:
    return 48 <= c <= 57


cdef Py_ssize_t decimal_end(const uint8_t[::1] text, Py_ssize_t i) noexcept nogil:
    """The end of the plain decimal -?d*[.d*][(e|E)[+-]d+] (at least one mantissa digit)
    starting at i, if the token ends there; else -1."""
    cdef Py_ssize_t n = text.shape[0]
    cdef int digits = 0
    if i < n and text[i] == 45:                                   # '-'
        i += 1
    while i < n and is_digit(text[i]):
        i += 1
        digits += 1
    if i < n and text[i] == 46:                                   # '.'
        i += 1
        while i < n and is_digit(text[i]):
            i += 1
            digits += 1
    if digits == 0:
        return -1
    if i < n and (text[i] == 101 or text[i] == 69):               # 'e' or 'E'
        i += 1
        if i < n and (text[i] == 43 or text[i] == 45):
            i += 1
        if not (i < n and is_digit(text[i])):
            return -1
        while i < n and is_digit(text[i]):
            i += 1
    if i < n and not ends_token(text[i]):
        return -1
    return i


cdef double fast_decimal(const uint8_t[::1] text, Py_ssize_t i, Py_ssize_t end,
                         bint *exact) noexcept nogil:
    """The value of the plain decimal text[i:end] by Clinger's fast path; exact[0] is
    False where the path does not apply (too many digits, |exponent| > 22)."""
    cdef bint negative = text[i] == 45
    cdef int64_t m = 0
    cdef int scale = 0                 # the power of ten: -(digits after the point) + e
    cdef int e = 0
    cdef bint e_negative = False
    cdef bint point = False
    cdef uint8_t c
    cdef double value
    exact[0] = True
    if negative:
        i += 1
    while i < end:
        c = text[i]
        if c == 46:
            point = True
        elif is_digit(c):
            if m > (EXACT_SIGNIFICAND - 9) // 10:
                exact[0] = False
                return 0.0
            m = m * 10 + (c - 48)
            if point:
                scale -= 1
        else:                                                     # the exponent
            i += 1
            if text[i] == 45 or text[i] == 43:
                e_negative = text[i] == 45
                i += 1
            while i < end:
                if e > 1000:
                    exact[0] = False
                    return 0.0
                e = e * 10 + (text[i] - 48)
                i += 1
            break
        i += 1
    scale += -e if e_negative else e
    if m == 0:
        value = 0.0
    elif 0 <= scale <= 22:
        value = <double>m * POW10[scale]
    elif -22 <= scale < 0:
        value = <double>m / POW10[-scale]
    else:
        exact[0] = False
        return 0.0
    return -value if negative else value


cdef Py_ssize_t integer_end(const uint8_t[::1] text, Py_ssize_t i, int64_t *value) noexcept nogil:
    """The end of the integer -?d+ (at most MAX_INDEX_DIGITS digits) at i, its value in
    value[0]; -1 if there is none."""
    cdef Py_ssize_t n = text.shape[0]
    cdef bint negative = False
    cdef int digits = 0
    cdef int64_t v = 0
    if i < n and text[i] == 45:
        negative = True
        i += 1
    while i < n and is_digit(text[i]):
        v = v * 10 + (text[i] - 48)
        i += 1
        digits += 1
        if digits > MAX_INDEX_DIGITS:
            return -1
    if digits == 0:
        return -1
    value[0] = -v if negative else v
    return i


cdef Py_ssize_t line_kind(const uint8_t[::1] text, Py_ssize_t i, uint8_t *kind) noexcept nogil:
    """The kind of the line whose first non-space byte is at i (v, vn, f or 0 for any
    other line) and the position after its keyword."""
    cdef Py_ssize_t n = text.shape[0]
    kind[0] = 0
    if i >= n:
        return i
    if text[i] == 118 and i + 1 < n and text[i + 1] == 110 and \
            (i + 2 >= n or ends_token(text[i + 2])):
        kind[0] = KIND_N
        return i + 2
    if (text[i] == 118 or text[i] == 102) and (i + 1 >= n or ends_token(text[i + 1])):
        kind[0] = KIND_V if text[i] == 118 else KIND_F
        return i + 1
    return i


def count_tables(const uint8_t[::1] text, uint8_t[::1] kind, int64_t[::1] counts):
    """First pass: each line's kind (l,) and number count (l,), in place.

    text : (n,) uint8, the OBJ's bytes (after any byte-order mark), ending in a newline;
    kind, counts : (l,) with l = the newlines in `text` plus one (the empty line after
    the last newline).
    Returns (number count of the v and vn lines, of the f lines, f corners that name a
    normal), or None where the scan declines the file.
    """
    cdef Py_ssize_t n = text.shape[0], i = 0, line = 0, slashes
    cdef int64_t values = 0, face_values = 0, normal_refs = 0, count
    cdef uint8_t k, c
    cdef bint declined = False
    with nogil:
        while i < n and not declined:
            while i < n and is_space(text[i]):
                i += 1
            i = line_kind(text, i, &k)
            count = 0
            while i < n and text[i] != 10:
                c = text[i]
                if c == 0 or c >= 0x80:
                    declined = True
                    break
                if c == 35:                                       # '#': a comment
                    while i < n and text[i] != 10:
                        if text[i] == 0 or text[i] >= 0x80:
                            declined = True
                        i += 1
                    break
                if is_space(c):
                    i += 1
                    continue
                if k == 0:                                        # a skipped line
                    i += 1
                    continue
                if c == 47:                                       # a token starting with /
                    declined = True
                    break
                count += 1
                slashes = 0
                while i < n and not ends_token(text[i]):
                    if text[i] == 47:
                        if k != KIND_F:
                            declined = True
                        slashes += 1
                    elif text[i] == 0 or text[i] >= 0x80:
                        declined = True
                    i += 1
                if slashes > 2:
                    declined = True
                if slashes == 2:
                    normal_refs += 1
            kind[line] = k
            counts[line] = count
            if k == KIND_F:
                face_values += count
            else:
                values += count
            line += 1
            i += 1                                                # past the newline
        if not declined and line < kind.shape[0]:                 # the empty last line
            kind[line] = 0
            counts[line] = 0
            line += 1
    if declined or line != kind.shape[0]:
        return None
    return values, face_values, normal_refs


def read_tables(const uint8_t[::1] text, const uint8_t[::1] kind, double[::1] values,
                int64_t[::1] face_values, int64_t[::1] normal_index):
    """Second pass: the numbers, in place; True if every one was read, False where the
    scan declines the file.

    values : the numbers of the v and vn lines, in file order; face_values : each f
    corner's vertex index; normal_index : the normal index n of each corner i/t/n or
    i//n, in file order (sized by count_tables; unused without vn lines).
    """
    cdef Py_ssize_t n = text.shape[0], i = 0, line = 0, end, slash2
    cdef Py_ssize_t nv = 0, nf = 0, nn = 0
    cdef uint8_t k
    cdef double x
    cdef bint exact, declined = False
    cdef int64_t index
    cdef char *base = <char *> &text[0]
    cdef char *stop
    with nogil:
        while i < n and not declined:
            k = kind[line]
            if k != 0:
                while is_space(text[i]):
                    i += 1
                i += 2 if k == KIND_N else 1                      # past the keyword
            while i < n and text[i] != 10:
                if text[i] == 35 or k == 0:                       # a comment, a skipped line
                    while i < n and text[i] != 10:
                        i += 1
                    break
                if is_space(text[i]):
                    i += 1
                    continue
                if k == KIND_F:               # i, i/t, i/t/n, i//n: the vertex index first
                    end = integer_end(text, i, &index)
                    if end < 0 or not (ends_token(text[end]) or text[end] == 47) or \
                            nf == face_values.shape[0]:   # full: the passes disagree
                        declined = True
                        break
                    face_values[nf] = index
                    nf += 1
                    slash2 = -1
                    i = end
                    if text[i] == 47:                             # /t/n: the n after the 2nd /
                        i += 1
                        while not ends_token(text[i]) and text[i] != 47:
                            i += 1
                        if text[i] == 47:
                            slash2 = i
                    if slash2 >= 0:
                        end = integer_end(text, slash2 + 1, &index)
                        if end < 0 or not ends_token(text[end]) or \
                                nn == normal_index.shape[0]:
                            declined = True
                            break
                        normal_index[nn] = index
                        nn += 1
                        i = end
                    continue
                end = decimal_end(text, i)                        # v, vn: a decimal
                if end < 0 or nv == values.shape[0]:
                    declined = True
                    break
                x = fast_decimal(text, i, end, &exact)
                if not exact:
                    with gil:
                        x = PyOS_string_to_double(base + i, &stop, NULL)
                        if stop != base + end:
                            declined = True
                values[nv] = x
                nv += 1
                i = end
            line += 1
            i += 1
    return not declined and nv == values.shape[0] and nf == face_values.shape[0] and \
        nn == normal_index.shape[0]
