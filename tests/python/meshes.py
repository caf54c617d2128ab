"""Generated meshes for the Python client's tests: the examples' generators, and a grid."""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples"))
from make_stars import ARMS_A, ARMS_B, icosphere, star, write_off  # noqa: E402,F401


def grid(nx: int, ny: int, spacing: float = 1.0):
    """An nx x ny vertex grid in the plane z = 0, two triangles per cell: (V, F); vertex
    (i, j) (column i, row j) is j * nx + i at (i * spacing, j * spacing, 0)."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    vertices = np.stack([i.ravel() * spacing, j.ravel() * spacing, np.zeros(i.size)], axis=1)
    c = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    faces = np.concatenate([np.stack([c, c + 1, c + nx + 1], 1), np.stack([c, c + nx + 1, c + nx], 1)])
    return vertices, faces.astype(np.int32)
