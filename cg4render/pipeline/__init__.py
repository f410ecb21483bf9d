"""The pipeline stages between the scene and the HSR: camera, cull, clip, screen mapping, the scanline core."""
