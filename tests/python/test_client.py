"""The Python client against the real server: every method, NumPy shapes and dtypes, errors as
exceptions with the gRPC code and the server's message, arrays and files giving the same id, and
a 400k-vertex mesh through a client with gRPC's default 4 MiB receive limit."""

import math
import os

import grpc
import numpy as np
import pytest

import fuzzygeo
from meshes import ARMS_A, ARMS_B, grid, icosphere, star, write_off


@pytest.fixture(scope="module")
def sphere(tmp_path_factory):
    """A unit icosphere (162 vertices) as arrays and as an OFF file."""
    v, f = icosphere(2)
    path = tmp_path_factory.mktemp("meshes") / "sphere.off"
    write_off(path, v, f)
    return v, f, str(path)


@pytest.fixture(scope="module")
def ellipsoid():
    """Semi-axes 3, 1.5, 1: the HKS has its two largest maxima at the ends of the x axis."""
    v, f = icosphere(3)
    return v * np.array([3.0, 1.5, 1.0]), f


def test_upload_from_arrays_has_the_id_of_the_same_mesh_as_a_file(client, sphere):
    v, f, path = sphere
    from_file = client.upload(path)
    from_arrays = client.upload(vertices=v, faces=f)
    assert from_arrays == from_file
    assert len(from_file) == 64 and all(ch in "0123456789abcdef" for ch in from_file)
    info = client.info(from_file)
    assert (info.mesh_id, info.num_vertices, info.num_faces) == (from_file, 162, 320)
    assert info.name == "sphere.off"
    assert info.surface_area == pytest.approx(4 * math.pi, rel=0.05)
    assert info.bbox_min.shape == (3,) and info.bbox_min.dtype == np.float64
    # A file argument is uploaded (once) and resolved to the same id.
    assert client.info(path).mesh_id == from_file
    assert from_file in [m.mesh_id for m in client.list()]


def test_geometry_comes_back_exactly(client, sphere):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v, faces=f)
    positions, faces = client.geometry(mesh_id)
    assert positions.dtype == np.float64 and positions.shape == (162, 3)
    assert faces.dtype == np.int32 and faces.shape == (320, 3)
    np.testing.assert_array_equal(positions, v)
    np.testing.assert_array_equal(faces, f)
    positions[0, 0] = 7.0  # the arrays are the caller's to change


def test_distances(client, sphere):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v, faces=f)
    d = client.distances(mesh_id, sources=[0, 5], method="dijkstra")
    assert d.shape == (162, 2) and d.dtype == np.float64
    assert d[0, 0] == 0.0 and d[5, 1] == 0.0
    assert d[5, 0] == pytest.approx(d[0, 1], abs=1e-12)
    # Paths along edges (chords): never shorter than the straight line, and at most 25%
    # longer than the great circle on this sphere (up to 21% measured at 162 vertices).
    great_circle = np.arccos(np.clip(v @ v[0], -1, 1))
    assert np.all(d[:, 0] >= np.linalg.norm(v - v[0], axis=1) - 1e-9)
    assert np.all(d[:, 0] <= great_circle * 1.25 + 1e-9)
    heat = client.distances(mesh_id, [3])
    assert heat.shape == (162, 1)
    great3 = np.arccos(np.clip(v @ v[3], -1, 1))
    assert np.abs(heat[:, 0] - great3).mean() < 0.05  # the heat method is within a few %


def test_fuzzy_geodesics(client, sphere):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v, faces=f)
    g = client.fuzzy_geodesic(mesh_id, 0, 11, sigma_fraction=0.1)
    assert g.shape == (162,) and g.dtype == np.float64
    assert g.max() <= 1.0 + 1e-12 and g.min() >= 0.0
    assert g[0] == pytest.approx(1.0) and g[11] == pytest.approx(1.0)
    s = client.fuzzy_geodesic_sum(mesh_id, [0, 3, 7, 11])
    assert s.shape == (162,)
    assert s.max() <= 6.0 + 1e-9 and s[0] >= 3.0 - 1e-6  # 6 pairs, 3 of them end at vertex 0


def test_intersection_configuration(client, sphere):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v, faces=f)
    ic = client.intersection_configuration(mesh_id, [0, 3, 7, 11], p=2, normalization="cosine")
    assert ic.shape == (10, 10) and ic.dtype == np.float64
    np.testing.assert_allclose(ic, ic.T, rtol=1e-12, atol=1e-15)
    # Cosine-normalised: the pairs' own entries are 1 where the pair is not a single point.
    pairs = [(i, j) for i in range(4) for j in range(i, 4)]
    for a, (i, j) in enumerate(pairs):
        if i != j:
            assert ic[a, a] == pytest.approx(1.0)


def test_features(client, ellipsoid):
    v, f = ellipsoid
    mesh_id = client.upload(vertices=v, faces=f)
    feats = client.features(mesh_id, count=2, hks_field=True)
    assert feats.vertices.dtype == np.int32 and feats.vertices.shape == (2,)
    assert feats.hks.shape == (2,) and feats.persistence.shape == (2,)
    assert np.all(np.isfinite(feats.persistence))
    assert feats.essential.tolist() == [True, False]
    assert feats.hks_field.shape == (len(v),)
    np.testing.assert_allclose(feats.hks, feats.hks_field[feats.vertices])
    # The two tips of the long axis, one on each side.
    x = v[feats.vertices, 0]
    assert np.all(np.abs(x) > 0.95 * 3.0) and x[0] * x[1] < 0


def test_rank_finds_the_identity_between_a_mesh_and_itself(client, ellipsoid):
    v, f = ellipsoid
    mesh_id = client.upload(vertices=v, faces=f)
    points = [0, 57, 200, 401, 590]
    r = client.rank(mesh_id, mesh_id, points, points, top=5, search="exhaustive",
                    rank_of=[[0, 1, 2, 3, 4], [1, 0, 2, 3, 4]])
    assert isinstance(r, fuzzygeo.Ranking) and len(r) == 5 and r.nodes > 0
    best, score = r[0]
    assert best.dtype == np.int32 and best.tolist() == [0, 1, 2, 3, 4]
    assert score == pytest.approx(0.0, abs=1e-12)
    scores = [s for _, s in r]
    assert scores == sorted(scores)
    assert r.ranks[0]["rank"] == 1 and r.ranks[1]["rank"] > 1
    exact = client.rank(mesh_id, mesh_id, points, points, top=5)
    assert [m.tolist() for m, _ in exact] == [m.tolist() for m, _ in r]


def test_beam_search_places_each_point_on_itself(client, ellipsoid):
    v, f = ellipsoid
    mesh_id = client.upload(vertices=v, faces=f)
    source = [0, 57, 200]
    target = [401, 200, 590, 0, 57]  # the source points at positions 3, 4, 1
    # An absolute sigma: the default is a fraction of each point set's diameter, and the two
    # sets differ, so only with one sigma on both does the right map score exactly 0.
    r = client.beam(mesh_id, mesh_id, source, target, top=3, sigma=0.5)
    assert len(r) >= 1
    assert r[0].map.tolist() == [3, 4, 1]
    assert r[0].score == pytest.approx(0.0, abs=1e-12)


def test_errors_carry_the_code_and_the_servers_message(client, sphere, tmp_path):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v, faces=f)
    with pytest.raises(fuzzygeo.NotFound) as e:
        client.info("a" * 64)
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    assert isinstance(e.value, fuzzygeo.FuzzyGeoError)
    with pytest.raises(fuzzygeo.InvalidArgument) as e:
        client.distances(mesh_id, [0, 99999])
    assert "source_vertex_ids[1] = 99999 is out of range" in e.value.message
    assert str(e.value).startswith("INVALID_ARGUMENT: ")
    with pytest.raises(fuzzygeo.InvalidArgument, match="method: 'exact' is not one of"):
        client.distances(mesh_id, [0], method="exact")
    garbage = tmp_path / "garbage.off"
    garbage.write_text("this is not a mesh\n")
    with pytest.raises(fuzzygeo.InvalidArgument, match="OFF"):
        client.upload(garbage)
    with pytest.raises(fuzzygeo.InvalidArgument, match="faces: expected shape"):
        client.upload(vertices=v, faces=f[:, :2])
    # Points on different connected components.
    w = np.concatenate([v, v + [5.0, 0, 0]])
    g = np.concatenate([f, f + len(v)])
    two = client.upload(vertices=w, faces=g)
    with pytest.raises(fuzzygeo.FailedPrecondition, match="different connected components"):
        client.fuzzy_geodesic(two, 0, len(v) + 1)
    # Too many points for an exhaustive search: over a server limit.
    many = list(range(0, 162, 10))
    with pytest.raises(fuzzygeo.ResourceExhausted, match="--max-exhaustive-points"):
        client.rank(mesh_id, mesh_id, many, many, search="exhaustive")
    with pytest.raises(fuzzygeo.Unavailable):
        fuzzygeo.Client("127.0.0.1:1", timeout=5).list()


def test_delete_stats_health(client, sphere):
    v, f, _ = sphere
    mesh_id = client.upload(vertices=v * 2.0, faces=f)
    client.delete(mesh_id)
    with pytest.raises(fuzzygeo.NotFound):
        client.delete(mesh_id)
    assert mesh_id not in [m.mesh_id for m in client.list()]
    stats = client.stats()
    assert stats["version"].startswith("fuzzygeo ") and stats["requests"] > 0
    assert client.health() is True


def test_match_two_stars_without_landmarks(client):
    """MatchShapes on two stars that correspond vertex by vertex (one icosphere, arms of
    different lengths): the tips map to the same arms' tips (the best map or, the stars being
    symmetric, one of the alternatives it lists), and the dense map of that solution is near
    the identity."""
    va, fa = star(ARMS_A)
    vb, fb = star(ARMS_B)
    a = client.upload(vertices=va, faces=fa)
    b = client.upload(vertices=vb, faces=fb)
    m = client.match(a, b, dense=True)
    assert m.source.dtype == np.int32 and len(m.source) == len(m.target) >= 3
    assert np.all((m.confidence >= 0) & (m.confidence < 1))
    assert m.dense.shape == (len(va),) and m.dense.min() >= 0 and m.dense.max() < len(vb)
    assert m.dense_confidence.shape == (len(va),)
    assert np.all((m.dense_confidence > 0) & (m.dense_confidence <= 1))
    assert all(alt.score >= m.score for alt in m.alternatives)
    solutions = [m] + m.alternatives
    assert any(np.array_equal(s.source, s.target) for s in solutions), \
        [(s.source.tolist(), s.target.tolist()) for s in solutions]
    if np.array_equal(m.source, m.target):
        diagonal = np.linalg.norm(vb.max(axis=0) - vb.min(axis=0))
        error = np.linalg.norm(vb[m.dense] - vb, axis=1) / diagonal
        assert np.median(error) < 0.05, np.percentile(error, [50, 90, 99])
    # Without `dense`, no arrays; the same sparse answer (now from the cache).
    again = client.match(a, b)
    assert again.dense is None
    np.testing.assert_array_equal(again.target, m.target)
    # The sparse proxy's options reach the server, which names a bad one.
    with pytest.raises(fuzzygeo.InvalidArgument, match="sparse_proxy_vertices = 10 must be >= 1000"):
        client.match(a, b, sparse_proxy_vertices=10)
    with pytest.raises(fuzzygeo.InvalidArgument,
                       match="sparse_proxy_above_vertices = -1 must be >= 0"):
        client.match(a, b, sparse_proxy_above_vertices=-1)
    never = client.match(a, b, sparse_proxy_above_vertices=0)  # small meshes: the same answer
    np.testing.assert_array_equal(never.target, m.target)


def test_a_400k_vertex_mesh_through_a_default_limit_client(server):
    """gRPC's default 4 MiB receive limit: geometry (9.6 + 9.6 MB) and a distance field
    (3.2 MB) arrive in chunks."""
    v, f = grid(633, 633, spacing=0.5)  # 400,689 vertices, 798,848 triangles
    with fuzzygeo.Client(server.address, timeout=300) as c:  # no channel options: defaults
        mesh_id = c.upload(vertices=v, faces=f)
        positions, faces = c.geometry(mesh_id)
        assert positions.shape == (400689, 3) and faces.shape == (798848, 3)
        assert positions.nbytes > 4 << 20
        np.testing.assert_array_equal(positions, v)
        np.testing.assert_array_equal(faces, f)
        source = 316 * 633 + 316  # the centre
        d = c.distances(mesh_id, [source], method="dijkstra")
        assert d.shape == (400689, 1)
        # Along the source's row and column the edge graph's shortest path is exact.
        row = d[316 * 633:317 * 633, 0]
        np.testing.assert_allclose(row, 0.5 * np.abs(np.arange(633) - 316), atol=1e-9)
        column = d[316::633, 0]
        np.testing.assert_allclose(column, 0.5 * np.abs(np.arange(633) - 316), atol=1e-9)
        c.delete(mesh_id)
