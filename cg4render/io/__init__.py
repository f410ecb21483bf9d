"""Image files: one reader, one writer (OpenImageIO), atomic paths, banded output."""
