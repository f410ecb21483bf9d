"""Write cg4render/color/data/css_colors.csv, the CSS named colours, from matplotlib's copy.

    .venv/bin/python tools/make_css_colors_csv.py

The names and sRGB hex values are those of CSS Color Module Level 4 (W3C), section 6.1
"Named Colors" (148 names, the grey/gray pairs both spelled); matplotlib's CSS4_COLORS is
only the digitisation read here, and the file is what the package ships and reads.
"""

from __future__ import annotations

import os
import sys

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                   "cg4render", "color", "data", "css_colors.csv")

HEADER = """\
# CSS Color Module Level 4 named colours (W3C, section 6.1 "Named Colors": 148 names),
# sRGB-encoded hex as the specification lists them; grey/gray spellings both listed.
# Digitisation used: matplotlib.colors.CSS4_COLORS, written by tools/make_css_colors_csv.py.
name,hex
"""


def main() -> int:
    from matplotlib.colors import CSS4_COLORS

    rows = "".join(f"{name},{CSS4_COLORS[name].lower()}\n" for name in sorted(CSS4_COLORS))
    with open(OUT, "w") as fh:
        fh.write(HEADER + rows)
    print(f"wrote {len(CSS4_COLORS)} names to {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
