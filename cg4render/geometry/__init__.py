"""Meshes: loading (trimesh and fast paths), normals, world transforms."""
