"""The client's retries after UNAVAILABLE (a replica restarting behind a router), against an
in-process gRPC server whose ListMeshes and GetMeshGeometry fail a given number of times first,
and the routing key it sends: the mesh id the server gives the arrays (core/mesh/mesh_hash.h)."""

from concurrent import futures

import grpc
import numpy as np
import pytest

import fuzzygeo
from fuzzygeo.client import _canonical_mesh_id
from fuzzygeo.v1 import service_pb2 as pb
from fuzzygeo.v1 import service_pb2_grpc as pb_grpc
from meshes import icosphere


class Flaky(pb_grpc.FuzzyGeoServicer):
    """Fails the first `failures` calls of each method with UNAVAILABLE (geometry: after
    sending one chunk, as a replica killed mid-stream), then answers."""

    def __init__(self, failures: int):
        self.failures = failures
        self.calls = {"ListMeshes": 0, "GetMeshGeometry": 0}
        self.routing_keys = []

    def _attempt(self, name, context):
        self.calls[name] += 1
        self.routing_keys.append(dict(context.invocation_metadata()).get("x-fuzzygeo-mesh"))
        return self.calls[name] <= self.failures

    def ListMeshes(self, request, context):
        if self._attempt("ListMeshes", context):
            context.abort(grpc.StatusCode.UNAVAILABLE, "replica restarting")
        return pb.ListMeshesResponse(meshes=[pb.MeshInfo(mesh_id="b" * 64, name="m")])

    def GetMeshGeometry(self, request, context):
        fail = self._attempt("GetMeshGeometry", context)
        positions = np.arange(6, dtype="<f8").tobytes()  # 2 vertices
        faces = np.array([0, 1, 1], dtype="<i4").tobytes()
        yield pb.GetMeshGeometryResponse(num_vertices=2, num_faces=1, chunk=pb.ArrayChunk(
            array="positions", offset=0, data=positions[:16], total_bytes=len(positions)))
        if fail:
            context.abort(grpc.StatusCode.UNAVAILABLE, "replica killed")
        yield pb.GetMeshGeometryResponse(num_vertices=2, num_faces=1, chunk=pb.ArrayChunk(
            array="positions", offset=16, data=positions[16:], total_bytes=len(positions)))
        yield pb.GetMeshGeometryResponse(num_vertices=2, num_faces=1, chunk=pb.ArrayChunk(
            array="faces", offset=0, data=faces, total_bytes=len(faces)))


@pytest.fixture()
def flaky():
    servers = []

    def start(failures):
        servicer = Flaky(failures)
        server = grpc.server(futures.ThreadPoolExecutor(max_workers=2))
        pb_grpc.add_FuzzyGeoServicer_to_server(servicer, server)
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        servers.append(server)
        return servicer, f"127.0.0.1:{port}"

    yield start
    for server in servers:
        server.stop(None)


def test_a_call_is_repeated_after_unavailable_up_to_retries_times(flaky):
    servicer, address = flaky(2)
    with fuzzygeo.Client(address, timeout=30, retries=2) as c:
        assert [m.mesh_id for m in c.list()] == ["b" * 64]
    assert servicer.calls["ListMeshes"] == 3


def test_after_the_last_retry_the_error_is_raised(flaky):
    servicer, address = flaky(2)
    with fuzzygeo.Client(address, timeout=30, retries=1) as c:
        with pytest.raises(fuzzygeo.Unavailable, match="replica restarting"):
            c.list()
    assert servicer.calls["ListMeshes"] == 2
    servicer, address = flaky(1)
    with fuzzygeo.Client(address, timeout=30, retries=0) as c:
        with pytest.raises(fuzzygeo.Unavailable):
            c.list()
    assert servicer.calls["ListMeshes"] == 1


def test_a_stream_broken_midway_starts_again_and_sends_the_routing_key(flaky):
    servicer, address = flaky(1)
    mesh_id = "c" * 64
    with fuzzygeo.Client(address, timeout=30, retries=2) as c:
        positions, faces = c.geometry(mesh_id)
    assert servicer.calls["GetMeshGeometry"] == 2
    np.testing.assert_array_equal(positions, np.arange(6.0).reshape(2, 3))
    np.testing.assert_array_equal(faces, [[0, 1, 1]])
    assert servicer.routing_keys == [mesh_id, mesh_id]


def test_no_retry_on_other_errors_and_retries_must_not_be_negative(server):
    with fuzzygeo.Client(server.address, timeout=30, retries=3) as c:
        with pytest.raises(fuzzygeo.NotFound):
            c.info("d" * 64)
    with pytest.raises(fuzzygeo.InvalidArgument, match="retries = -1"):
        fuzzygeo.Client(server.address, retries=-1)


def test_the_routing_key_of_an_array_upload_is_the_id_the_server_gives(client):
    v, f = icosphere(2)
    v = v.copy()
    v[v == 0] = -0.0  # the id writes -0.0 as +0.0
    assert np.signbit(v).any()
    mesh_id = client.upload(vertices=v, faces=f)
    positions = np.ascontiguousarray(v, dtype="<f8").tobytes()
    corners = np.ascontiguousarray(f, dtype="<i4").tobytes()
    assert _canonical_mesh_id(positions, corners, len(v), len(f)) == mesh_id
    assert client.upload(vertices=np.abs(v) * np.sign(v + 0.0), faces=f) == mesh_id
