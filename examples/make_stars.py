#!/usr/bin/python3
"""Two generated meshes that correspond vertex by vertex, for trying the client without data:

    examples/make_stars.py OUT_DIR     # writes OUT_DIR/a.off and OUT_DIR/b.off

Each is a unit sphere (an icosphere, 2562 vertices) with six smooth arms along the axes; the two
differ in their arm lengths, so vertex v of one corresponds to vertex v of the other (the
ground truth tests/python/test_examples.py measures a dense map against). NumPy only.
"""

import os
import sys

import numpy as np

ARMS_A = [1.0, 1.3, 1.6, 1.9, 2.2, 2.5]  # +x, -x, +y, -y, +z, -z
ARMS_B = [1.1, 1.3, 1.5, 2.0, 2.1, 2.6]


def icosphere(subdivisions: int, radius: float = 1.0):
    """An icosahedron subdivided `subdivisions` times onto a sphere: (V (#V, 3), F (#F, 3))."""
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    vertices = [np.array(p, dtype=float) / np.linalg.norm(p) for p in v]
    faces = f
    for _ in range(subdivisions):
        midpoint = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                p = vertices[a] + vertices[b]
                vertices.append(p / np.linalg.norm(p))
                midpoint[key] = len(vertices) - 1
            return midpoint[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return radius * np.array(vertices), np.array(faces, dtype=np.int64)


def star(lengths, subdivisions: int = 4, half_angle: float = 0.6):
    """A unit sphere with one smooth arm per axis direction (+x, -x, +y, -y, +z, -z), arm i
    reaching radius 1 + lengths[i]: icosphere vertices moved radially, so two stars of the same
    subdivision correspond vertex by vertex. (V, F)."""
    v, f = icosphere(subdivisions)
    directions = np.array([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)],
                          dtype=float)
    c = np.cos(half_angle)
    bump = np.clip((v @ directions.T - c) / (1 - c), 0, None) ** 2  # (#V, 6)
    return v * (1 + bump @ np.asarray(lengths, dtype=float))[:, None], f


def write_off(path, vertices, faces) -> None:
    """An OFF file whose coordinates read back to the same doubles (repr round-trips)."""
    with open(path, "w") as f:
        f.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        for p in vertices:
            f.write(" ".join(repr(float(x)) for x in p) + "\n")
        for t in faces:
            f.write("3 " + " ".join(str(int(x)) for x in t) + "\n")


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit("usage: make_stars.py OUT_DIR")
    os.makedirs(sys.argv[1], exist_ok=True)
    for name, arms in (("a.off", ARMS_A), ("b.off", ARMS_B)):
        v, f = star(arms)
        write_off(os.path.join(sys.argv[1], name), v, f)
    print(f"wrote {sys.argv[1]}/a.off, {sys.argv[1]}/b.off ({len(v)} vertices each)")


if __name__ == "__main__":
    main()
