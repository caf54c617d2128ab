#!/usr/bin/python3
"""Match two meshes with the fuzzygeo service, save the dense map, write coloured PLYs.

    export PYTHONPATH=$PWD/build/python          # the fuzzygeo package the build makes
    examples/match_meshes.py A.off B.off --out out/ [--server HOST:PORT] [--count 8]

The paper's automatic pipeline (Section 5.2) through the Python client: the most persistent HKS
maxima on A (m of them) and on B (m + 2), a beam search for the consistent injective map of A's
points into B's, then a dense map by nearest neighbours in geodesic coordinates: vertex v of A
is described by its geodesic distances to the matched points of A, each vertex of B by its
distances to their images, and v goes to the vertex of B whose description is closest (the
matched points themselves go to their images). Writes

    out/dense_map.npy     int32 (#V_A,): the vertex of B each vertex of A maps to
    out/target.ply        B coloured by position (x, y, z in its bounding box as R, G, B)
    out/source.ply        A coloured by the colour of its image: where the map is right, both
                          show the same colours at corresponding places
    out/matches.json      the sparse matches and the map's score
"""

import argparse
import json
import os

import numpy as np

import fuzzygeo


def position_colors(vertices: np.ndarray) -> np.ndarray:
    """(#V, 3) uint8: each vertex's position in the bounding box as RGB, in [38, 242]."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    t = (vertices - lo) / np.where(hi > lo, hi - lo, 1.0)
    return (255 * (0.15 + 0.8 * t)).round().astype(np.uint8)


def write_colored_ply(path: str, vertices: np.ndarray, faces: np.ndarray,
                      colors: np.ndarray) -> None:
    """A binary little-endian PLY with per-vertex RGB."""
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(vertices)}\n"
              "property double x\nproperty double y\nproperty double z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    vertex = np.zeros(len(vertices), dtype=[("p", "<f8", 3), ("c", "u1", 3)])
    vertex["p"], vertex["c"] = vertices, colors
    face = np.zeros(len(faces), dtype=[("n", "u1"), ("v", "<i4", 3)])
    face["n"], face["v"] = 3, faces
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(vertex.tobytes())
        f.write(face.tobytes())


def dense_map(d_source: np.ndarray, d_target: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """Nearest neighbours: row v of d_source (#V_A, k) against the rows of d_target (#V_B, k),
    both divided by their mean so that meshes at different scales compare."""
    a = d_source / d_source[np.isfinite(d_source)].mean()
    b = d_target / d_target[np.isfinite(d_target)].mean()
    b_norms = (b * b).sum(axis=1)
    out = np.empty(len(a), dtype=np.int32)
    for start in range(0, len(a), chunk):
        block = a[start:start + chunk]
        # |x - y|^2 = |x|^2 - 2 x.y + |y|^2; |x|^2 is constant per row.
        out[start:start + chunk] = np.argmin(b_norms[None, :] - 2.0 * block @ b.T, axis=1)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source")
    parser.add_argument("target")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--server", default=None, help="HOST:PORT (default $FUZZYGEO_SERVER)")
    parser.add_argument("--count", type=int, default=6, help="feature points m on the source")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    with fuzzygeo.Client(args.server, timeout=600) as c:
        a, b = c.upload(args.source), c.upload(args.target)
        fa = c.features(a, count=args.count)
        fb = c.features(b, count=args.count + 2)
        if len(fa.vertices) < 2 or len(fb.vertices) < len(fa.vertices):
            raise SystemExit(f"too few feature points: {len(fa.vertices)} on the source, "
                             f"{len(fb.vertices)} on the target")
        best = c.beam(a, b, fa.vertices, fb.vertices, top=1)[0]
        source_points = fa.vertices
        target_points = fb.vertices[best.map]
        # Geodesic coordinates: distances to the matched points, (#V, m) on each mesh.
        dense = dense_map(c.distances(a, source_points), c.distances(b, target_points))
        dense[source_points] = target_points
        va, faces_a = c.geometry(a)
        vb, faces_b = c.geometry(b)

    np.save(os.path.join(args.out, "dense_map.npy"), dense)
    target_colors = position_colors(vb)
    write_colored_ply(os.path.join(args.out, "target.ply"), vb, faces_b, target_colors)
    write_colored_ply(os.path.join(args.out, "source.ply"), va, faces_a, target_colors[dense])
    with open(os.path.join(args.out, "matches.json"), "w") as f:
        json.dump({"source": source_points.tolist(), "target": target_points.tolist(),
                   "score": best.score}, f)
    print(f"{len(source_points)} matches (score {best.score:.6g}):")
    for s, t in zip(source_points, target_points):
        print(f"  {s} -> {t}")
    print(f"dense map of {len(dense)} vertices and coloured PLYs in {args.out}")


if __name__ == "__main__":
    main()
