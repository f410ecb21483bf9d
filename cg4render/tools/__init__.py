"""Tools over renders: image diff, stress checks, algorithm comparison, the golden pytest plugin."""
