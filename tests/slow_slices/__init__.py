"""The rotation slices' geometry as it was before its fast paths (main at 200b69f): ``pieces``, ``minkowski`` and
``rotation_slices`` copied unchanged but for their imports of each other, so that ``tests/test_fast_paths.py``
can check the fast code against them bit for bit. Not used by the package."""
