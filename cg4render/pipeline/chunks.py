"""Per-triangle work split into row chunks over a thread pool (numpy releases the GIL).

Every step that runs chunked is elementwise per row, so a chunk computes the same bits
as the whole array would: chunking changes the time, never the image.
"""

from __future__ import annotations

import numpy as np

# rows per chunk: small enough for two threads to share work, large enough that the
# Python overhead per chunk stays negligible
CHUNK_ROWS = 1 << 14


def chunk_bounds(n: int, parts: int, min_rows: int | None = None):
    """[(start, stop)] covering range(n) in about `parts` equal chunks of >= min_rows."""
    min_rows = CHUNK_ROWS if min_rows is None else min_rows
    k = max(1, min(parts, n // max(min_rows, 1)))
    cuts = np.linspace(0, n, k + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:])]


def map_chunks(pool, workers: int, fn, n: int, min_rows: int | None = None):
    """[fn(start, stop)] over chunks of range(n), in order.

    Chunks go to the pool; the calling thread runs the first one and then every chunk
    the pool has not started yet (a pool worker busy elsewhere never stalls it).
    """
    bounds = chunk_bounds(n, 2 * workers if pool is not None and workers > 1 else 1,
                          min_rows)
    if len(bounds) == 1 or pool is None:
        return [fn(a, b) for a, b in bounds]
    futures = [pool.submit(fn, a, b) for a, b in bounds[1:]]
    results = [fn(*bounds[0])]
    for (a, b), future in zip(bounds[1:], futures):
        results.append(fn(a, b) if future.cancel() else future.result())
    return results
