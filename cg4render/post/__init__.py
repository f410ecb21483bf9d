"""Image-to-image stages that take the resolved image: halftone.

The names of the halftone methods live here, apart from their numpy code in
`cg4render.post.halftone`, so the option lists of a render can name them without
importing it.
"""

#: The halftone methods (`--halftone`).
HALFTONE_METHODS = ("2x2", "3x3", "bayer2", "bayer4", "bayer8", "floyd-steinberg", "cmyk")
#: The pattern-cell methods: each pixel grows into a cell unless keep_size.
HALFTONE_CELL_METHODS = ("2x2", "3x3")
