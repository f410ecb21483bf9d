"""Image-to-image stages that take the resolved image: halftone."""
