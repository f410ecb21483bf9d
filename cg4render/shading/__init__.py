"""Shading over a VisibilityBuffer: the Phong illumination model with Warn spots, flat/Gouraud/Phong."""
