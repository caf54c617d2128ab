"""examples/match_meshes.py on two generated stars that correspond vertex by vertex (the same
icosphere, arms of different lengths): the files it writes, and how close its dense map is to
that ground truth."""

import json
import os
import subprocess
import sys

import numpy as np

from meshes import ARMS_A, ARMS_B, star, write_off

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "match_meshes.py")


def read_ply_header(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n")
    return data[:end].decode("ascii").split("\n"), len(data) - end - len(b"end_header\n")


def test_match_meshes_example(server, tmp_path):
    va, fa = star(ARMS_A)
    vb, fb = star(ARMS_B)
    write_off(tmp_path / "a.off", va, fa)
    write_off(tmp_path / "b.off", vb, fb)
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, EXAMPLE, str(tmp_path / "a.off"), str(tmp_path / "b.off"),
                          "--out", str(out), "--server", server.address],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "dense map of" in run.stdout
    dense = np.load(out / "dense_map.npy")
    assert dense.dtype == np.int32 and dense.shape == (len(va),)
    assert dense.min() >= 0 and dense.max() < len(vb)
    matches = json.loads((out / "matches.json").read_text())
    assert len(matches["source"]) == 6
    np.testing.assert_array_equal(dense[matches["source"]], matches["target"])
    # The stars correspond vertex by vertex: every match is the tip of the same arm, and the
    # dense map is near the identity.
    assert matches["target"] == matches["source"]
    diagonal = np.linalg.norm(vb.max(axis=0) - vb.min(axis=0))
    error = np.linalg.norm(vb[dense] - vb, axis=1) / diagonal
    assert np.median(error) < 0.05, np.percentile(error, [50, 90, 99])
    for name, n in (("source.ply", len(va)), ("target.ply", len(vb))):
        header, body = read_ply_header(out / name)
        assert f"element vertex {n}" in header and "property uchar red" in header
        assert body == n * 27 + len(fa) * 13  # 3 doubles + 3 bytes; count + 3 int32
