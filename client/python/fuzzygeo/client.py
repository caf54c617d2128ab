"""The fuzzygeo client: NumPy arrays in and out of the fuzzygeo.v1 service.

A MESH argument is a mesh id (64 hex digits, as ``upload`` returns) or the path of a mesh file
(OFF, OBJ, PLY, STL), uploaded once per client and file version. Vertex ids are 0-based rows of
the mesh's vertex array; lengths (distances, sigma) are in the mesh's own length unit. Options
left as ``None`` are not sent, and the server applies the library's defaults (documented in
proto/fuzzygeo/v1/service.proto). Every failure raises a :class:`fuzzygeo.FuzzyGeoError`
subclass carrying the gRPC code and the server's message.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import os
import re
import time
from typing import Iterable, Iterator, Optional, Sequence, Union

import grpc
import numpy as np

from . import errors
from .v1 import service_pb2 as pb
from .v1 import service_pb2_grpc as pb_grpc

__all__ = ["Client", "MeshInfo", "Features", "ScoredMap", "Ranking", "Match"]

MeshArg = Union[str, "os.PathLike[str]"]

_MESH_ID = re.compile(r"^[0-9a-f]{64}$")
_FORMATS = {".off": pb.MESH_FORMAT_OFF, ".obj": pb.MESH_FORMAT_OBJ, ".ply": pb.MESH_FORMAT_PLY,
            ".stl": pb.MESH_FORMAT_STL}
_CHUNK_BYTES = 1 << 20  # upload chunks; the proto asks for 64 KiB - 1 MiB
_ROUTING_KEY = "x-fuzzygeo-mesh"  # the source mesh id, for consistent-hash routers
_RETRY_BACKOFF, _MAX_RETRY_BACKOFF = 0.1, 2.0  # seconds between attempts after UNAVAILABLE

_METHODS = {"dijkstra": pb.DISTANCE_METHOD_DIJKSTRA, "heat": pb.DISTANCE_METHOD_HEAT,
            "diffusion": pb.DISTANCE_METHOD_DIFFUSION, "biharmonic": pb.DISTANCE_METHOD_BIHARMONIC}
_WEIGHTINGS = {"area": pb.IC_WEIGHTING_AREA_NORMALIZED, "vertex": pb.IC_WEIGHTING_VERTEX_SUM}
_NORMALIZATIONS = {"none": pb.IC_NORMALIZATION_NONE, "cosine": pb.IC_NORMALIZATION_COSINE}
_SCORERS = {"icd": pb.SCORER_ICD, "gdd": pb.SCORER_GDD}
_SEARCHES = {"exhaustive": pb.SEARCH_METHOD_EXHAUSTIVE, "exact": pb.SEARCH_METHOD_EXACT}
_BOUNDARIES = {"averaged": pb.HEAT_BOUNDARY_AVERAGED, "neumann": pb.HEAT_BOUNDARY_NEUMANN}


@dataclasses.dataclass(frozen=True)
class MeshInfo:
    """A stored mesh: its id, name and statistics (lengths in mesh units, areas squared)."""
    mesh_id: str
    name: str
    num_vertices: int
    num_faces: int
    num_edges: int
    surface_area: float
    mean_edge_length: float
    bbox_min: np.ndarray  # (3,) float64
    bbox_max: np.ndarray  # (3,) float64
    num_components: int
    genus: int
    stored_bytes: int

    @classmethod
    def _from(cls, m: "pb.MeshInfo") -> "MeshInfo":
        s = m.stats
        return cls(m.mesh_id, m.name, s.num_vertices, s.num_faces, s.num_edges, s.surface_area,
                   s.mean_edge_length, np.array(s.bbox_min, dtype=np.float64),
                   np.array(s.bbox_max, dtype=np.float64), s.num_components, s.genus,
                   m.stored_bytes)


@dataclasses.dataclass(frozen=True)
class Features:
    """Feature points, most persistent first (m of them).

    vertices: (m,) int32 vertex ids; hks: (m,) float64 HKS values at ``time_scale``;
    persistence: (m,) float64 (finite; the global maximum's is its value minus the field's
    minimum); essential: (m,) bool, True for the global maximum; hks_field: (#V,) float64 or
    None (``hks_field=True``); time_scale: the HKS time on the unit-area mesh; num_maxima: local
    maxima before selection.
    """
    vertices: np.ndarray
    hks: np.ndarray
    persistence: np.ndarray
    essential: np.ndarray
    time_scale: float
    num_maxima: int
    hks_field: Optional[np.ndarray] = None


@dataclasses.dataclass(frozen=True)
class ScoredMap:
    """One correspondence: source point i -> target point ``map[i]`` (a position in the target
    point list, not a vertex id), and its score (ICD or GDD; lower is better). Unpacks as
    ``map, score``."""
    map: np.ndarray  # (m,) int32
    score: float

    def __iter__(self) -> Iterator:
        return iter((self.map, self.score))


class Ranking(list):
    """The best maps, best first (a list of :class:`ScoredMap`), with ``nodes`` (search-tree
    nodes) and, for ``rank(..., rank_of=...)``, ``ranks``: per given map a dict with rank
    (1-based), better, tied and score."""

    def __init__(self, maps: Iterable[ScoredMap], nodes: int, ranks: Sequence[dict] = ()):
        super().__init__(maps)
        self.nodes = nodes
        self.ranks = list(ranks)


@dataclasses.dataclass(frozen=True)
class Match:
    """An automatic correspondence (MatchShapes): source, target (n,) int32 vertex ids,
    confidence (n,) float64, score, alternatives (list of Match), dense (#V_source,) int32 or
    None."""
    source: np.ndarray
    target: np.ndarray
    confidence: np.ndarray
    score: float
    alternatives: list
    dense: Optional[np.ndarray] = None
    dense_confidence: Optional[np.ndarray] = None


def _enum(table: dict, value: Optional[str], field: str) -> int:
    if value is None:
        return 0
    try:
        return table[str(value).lower()]
    except KeyError:
        raise errors.InvalidArgument(
            f"{field}: '{value}' is not one of {', '.join(table)}") from None


def _ids(values, field: str) -> list:
    a = np.asarray(values)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1 or (a.size and not np.issubdtype(a.dtype, np.integer)):
        raise errors.InvalidArgument(f"{field}: expected a list of integer vertex ids, got "
                                     f"{a.dtype} of shape {a.shape}")
    return [int(v) for v in a]


def _canonical_mesh_id(positions: bytes, corners: bytes, num_vertices: int,
                       num_faces: int) -> str:
    """The mesh id of core/mesh/mesh_hash.h: SHA-256 of "fuzzygeo.mesh.v1\\n", the counts as
    two little-endian uint64, the positions as little-endian float64 with -0.0 written as
    +0.0, and the faces as little-endian int32."""
    p = np.frombuffer(positions, dtype="<f8")
    sha = hashlib.sha256(b"fuzzygeo.mesh.v1\n")
    sha.update(np.array([num_vertices, num_faces], dtype="<u8").tobytes())
    sha.update((p + 0.0).tobytes() if np.any((p == 0) & np.signbit(p)) else positions)
    sha.update(corners)
    return sha.hexdigest()


class _Arrays:
    """The arrays of a server stream, reassembled from their ArrayChunks (checked in order)."""

    def __init__(self):
        self.buffers: dict = {}
        self.filled: dict = {}

    def add(self, chunk) -> None:
        if not chunk.array:
            return
        buf = self.buffers.get(chunk.array)
        if buf is None:
            buf = self.buffers[chunk.array] = bytearray(chunk.total_bytes)
            self.filled[chunk.array] = 0
        end = chunk.offset + len(chunk.data)
        if chunk.offset != self.filled[chunk.array] or end > len(buf):
            raise errors.DataLoss(f"array '{chunk.array}': a chunk at offset {chunk.offset} "
                                  f"arrived after {self.filled[chunk.array]} of {len(buf)} bytes")
        buf[chunk.offset:end] = chunk.data
        self.filled[chunk.array] = end

    def get(self, name: str, dtype: str, shape: tuple) -> np.ndarray:
        """The array as a writable ndarray of `dtype` (little-endian) and `shape`."""
        buf = self.buffers.get(name, bytearray())
        want = int(np.prod(shape)) * np.dtype(dtype).itemsize
        if len(buf) != want or self.filled.get(name, 0) != len(buf):
            raise errors.DataLoss(f"array '{name}': {self.filled.get(name, 0)} bytes arrived, "
                                  f"expected {want} for shape {shape}")
        return np.frombuffer(buf, dtype=dtype).reshape(shape)


class Client:
    """A connection to a fuzzygeo server.

    ``address``: HOST:PORT (default ``$FUZZYGEO_SERVER`` or 127.0.0.1:50051); ``timeout``:
    seconds per call (None: no deadline, the server's --request-time-limit applies);
    ``tls_ca``: a PEM file of the certificate authority to trust (TLS; None: plaintext);
    ``token``: a bearer token sent with every call; ``retries``: how many times a call that
    failed with UNAVAILABLE (a replica restarting behind a router) is repeated, waiting 0.1 s,
    0.2 s, ... up to 2 s, within ``timeout`` (every fuzzygeo RPC may be repeated: uploads are
    content addressed), as the CLI's --retries. The client keeps gRPC's default 4 MiB receive
    limit: large arrays arrive in chunks. Use as a context manager or call ``close()``.
    """

    def __init__(self, address: Optional[str] = None, *, timeout: Optional[float] = None,
                 tls_ca: Optional[MeshArg] = None, token: Optional[str] = None,
                 retries: int = 2):
        self.address = address or os.environ.get("FUZZYGEO_SERVER") or "127.0.0.1:50051"
        self.timeout = timeout
        if int(retries) < 0:
            raise errors.InvalidArgument(f"retries = {retries}: must be >= 0")
        self.retries = int(retries)
        if tls_ca is not None:
            with open(tls_ca, "rb") as f:
                credentials = grpc.ssl_channel_credentials(root_certificates=f.read())
            self._channel = grpc.secure_channel(self.address, credentials)
        else:
            self._channel = grpc.insecure_channel(self.address)
        self._stub = pb_grpc.FuzzyGeoStub(self._channel)
        self._auth = (("authorization", f"Bearer {token}"),) if token else ()
        self._uploaded: dict = {}  # (path, size, mtime_ns) -> mesh id

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ calls

    def _metadata(self, mesh_id: Optional[str]) -> tuple:
        return self._auth + (((_ROUTING_KEY, mesh_id),) if mesh_id else ())

    def _call(self, attempt, mesh_id: Optional[str]):
        """Runs ``attempt(timeout, metadata)`` and repeats it while it fails with UNAVAILABLE,
        ``self.retries`` times at most, with backoff 0.1 s doubling to 2 s, all within
        ``self.timeout`` (seconds; None: no deadline)."""
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        metadata, backoff = self._metadata(mesh_id), _RETRY_BACKOFF
        for n in itertools.count():
            remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                return attempt(remaining, metadata)
            except grpc.RpcError as e:
                if (e.code() != grpc.StatusCode.UNAVAILABLE or n >= self.retries or
                        (deadline is not None and time.monotonic() + backoff >= deadline)):
                    raise errors.from_rpc_error(e) from None
            time.sleep(backoff)
            backoff = min(2 * backoff, _MAX_RETRY_BACKOFF)

    def _unary(self, method, request, mesh_id: Optional[str] = None):
        return self._call(lambda timeout, metadata: method(request, timeout=timeout,
                                                            metadata=metadata), mesh_id)

    def _stream(self, method, request, mesh_id: Optional[str] = None):
        """The first response message and the reassembled arrays of a server stream (a
        repeated attempt starts the stream again)."""
        def attempt(timeout, metadata):
            arrays, first = _Arrays(), None
            for message in method(request, timeout=timeout, metadata=metadata):
                if first is None:
                    first = message
                arrays.add(message.chunk)
            return first, arrays

        first, arrays = self._call(attempt, mesh_id)
        if first is None:
            raise errors.DataLoss("the server's stream ended without a message")
        return first, arrays

    def _upload(self, header: "pb.UploadHeader", parts: Sequence[bytes],
                mesh_id: Optional[str] = None) -> "pb.UploadMeshResponse":
        def requests():
            yield pb.UploadMeshRequest(header=header)
            for part in parts:
                for i in range(0, len(part), _CHUNK_BYTES):
                    yield pb.UploadMeshRequest(chunk=bytes(part[i:i + _CHUNK_BYTES]))
        # A fresh request stream per attempt.
        return self._call(lambda timeout, metadata: self._stub.UploadMesh(
            requests(), timeout=timeout, metadata=metadata), mesh_id)

    # ------------------------------------------------------------------ meshes

    def upload(self, path: Optional[MeshArg] = None, *, vertices=None, faces=None,
               name: Optional[str] = None) -> str:
        """Stores a mesh and returns its id (64 hex digits, the SHA-256 of its arrays).

        Either ``path``, a mesh file (.off, .obj, .ply, .stl), or ``vertices`` (#V, 3) float
        coordinates and ``faces`` (#F, 3) integer vertex ids (sent as float64 and int32). The
        same mesh as arrays or as a file has the same id; uploading it again stores nothing.
        """
        if (path is None) == (vertices is None and faces is None):
            raise errors.InvalidArgument("upload: give a file path, or vertices= and faces=")
        if path is not None:
            return self._upload_file(os.fspath(path), name)
        if vertices is None or faces is None:
            raise errors.InvalidArgument("upload: give both vertices= and faces=")
        v = np.asarray(vertices)
        f = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3 or not np.issubdtype(v.dtype, np.number):
            raise errors.InvalidArgument(
                f"vertices: expected shape (#V, 3) of numbers, got {v.dtype} {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
            raise errors.InvalidArgument(
                f"faces: expected shape (#F, 3) of integers, got {f.dtype} {f.shape}")
        if f.size and (f.min() < np.iinfo(np.int32).min or f.max() > np.iinfo(np.int32).max):
            raise errors.InvalidArgument("faces: vertex ids do not fit in int32")
        header = pb.UploadHeader(format=pb.MESH_FORMAT_RAW, name=name or "",
                                 num_vertices=v.shape[0], num_faces=f.shape[0])
        positions = np.ascontiguousarray(v, dtype="<f8").tobytes()
        corners = np.ascontiguousarray(f, dtype="<i4").tobytes()
        header.total_bytes = len(positions) + len(corners)
        # The id the server will give it, for the routing key: a router sends the upload to
        # the replica that will serve the mesh. (A wrong key would only route it elsewhere.)
        routing_id = _canonical_mesh_id(positions, corners, v.shape[0], f.shape[0])
        return self._upload(header, (positions, corners), routing_id).mesh.mesh_id

    def _upload_file(self, path: str, name: Optional[str]) -> str:
        fmt = _FORMATS.get(os.path.splitext(path)[1].lower())
        if fmt is None:
            raise errors.InvalidArgument(
                f"'{path}': unknown mesh file extension (expected .off, .obj, .ply or .stl)")
        try:
            st = os.stat(path)
            with open(path, "rb") as f:
                data = f.read()
        except OSError as e:
            raise errors.NotFound(f"'{path}': {e.strerror}") from None
        header = pb.UploadHeader(format=fmt, name=name or os.path.basename(path),
                                 total_bytes=len(data))
        mesh_id = self._upload(header, (data,)).mesh.mesh_id
        self._uploaded[(os.path.abspath(path), st.st_size, st.st_mtime_ns)] = mesh_id
        return mesh_id

    def _mesh_id(self, mesh: MeshArg) -> str:
        """A MESH argument as an id: ids as they are, files uploaded once per version."""
        if isinstance(mesh, str) and _MESH_ID.match(mesh):
            return mesh
        path = os.fspath(mesh)
        try:
            st = os.stat(path)
        except OSError:
            raise errors.InvalidArgument(
                f"'{path}' is neither a mesh id (64 hex digits) nor a mesh file") from None
        known = self._uploaded.get((os.path.abspath(path), st.st_size, st.st_mtime_ns))
        return known if known is not None else self._upload_file(path, None)

    def info(self, mesh: MeshArg) -> MeshInfo:
        """The mesh's id, name and statistics."""
        mesh_id = self._mesh_id(mesh)
        return MeshInfo._from(
            self._unary(self._stub.GetMesh, pb.GetMeshRequest(mesh_id=mesh_id), mesh_id).mesh)

    def geometry(self, mesh: MeshArg) -> tuple:
        """The stored arrays: vertices (#V, 3) float64 and faces (#F, 3) int32."""
        mesh_id = self._mesh_id(mesh)
        first, arrays = self._stream(self._stub.GetMeshGeometry,
                                     pb.GetMeshGeometryRequest(mesh_id=mesh_id), mesh_id)
        return (arrays.get("positions", "<f8", (first.num_vertices, 3)),
                arrays.get("faces", "<i4", (first.num_faces, 3)))

    def list(self) -> list:
        """Every stored mesh (a list of MeshInfo), sorted by id."""
        r = self._unary(self._stub.ListMeshes, pb.ListMeshesRequest())
        return [MeshInfo._from(m) for m in r.meshes]

    def delete(self, mesh: MeshArg) -> None:
        """Deletes a stored mesh and everything derived from it (NotFound if unknown)."""
        mesh_id = self._mesh_id(mesh)
        self._unary(self._stub.DeleteMesh, pb.DeleteMeshRequest(mesh_id=mesh_id), mesh_id)

    # ------------------------------------------------------------------ fields

    @staticmethod
    def _distance(method=None, heat_time_factor=None, heat_boundary=None,
                  spectral_eigenpairs=None, diffusion_time_factor=None) -> "pb.DistanceOptions":
        return pb.DistanceOptions(
            method=_enum(_METHODS, method, "method"),
            heat_boundary=_enum(_BOUNDARIES, heat_boundary, "heat_boundary"),
            heat_time_factor=heat_time_factor or 0.0,
            spectral_eigenpairs=spectral_eigenpairs or 0,
            diffusion_time_factor=diffusion_time_factor or 0.0)

    @staticmethod
    def _sigma(sigma=None, sigma_fraction=None) -> "pb.Sigma":
        if sigma is not None and sigma_fraction is not None:
            raise errors.InvalidArgument("give sigma or sigma_fraction, not both")
        if sigma is not None:
            return pb.Sigma(absolute=sigma)
        if sigma_fraction is not None:
            return pb.Sigma(fraction_of_diameter=sigma_fraction)
        return pb.Sigma()

    @classmethod
    def _ic(cls, sigma=None, sigma_fraction=None, p=None, weighting=None,
            normalization=None) -> "pb.IcOptions":
        ic = pb.IcOptions(sigma=cls._sigma(sigma, sigma_fraction),
                          weighting=_enum(_WEIGHTINGS, weighting, "weighting"),
                          normalization=_enum(_NORMALIZATIONS, normalization, "normalization"))
        if isinstance(p, str) and p.lower() == "inf" or p == float("inf"):
            ic.p_norm_infinity = True
        elif p is not None:
            ic.p_norm = float(p)
        return ic

    def distances(self, mesh: MeshArg, sources, *, method: Optional[str] = None,
                  **distance_options) -> np.ndarray:
        """Geodesic distances from each source vertex: ndarray (#V, k) float64, column j the
        distance of every vertex to ``sources[j]``, in mesh units (+inf on other components).

        ``method``: "dijkstra", "heat" (the default), "diffusion" or "biharmonic"; further
        options: heat_time_factor, heat_boundary ("averaged", "neumann"), spectral_eigenpairs,
        diffusion_time_factor.
        """
        mesh_id = self._mesh_id(mesh)
        request = pb.GetDistanceFieldsRequest(
            mesh_id=mesh_id, source_vertex_ids=_ids(sources, "sources"),
            distance=self._distance(method, **distance_options))
        first, arrays = self._stream(self._stub.GetDistanceFields, request, mesh_id)
        d = arrays.get("distances", "<f8", (first.num_sources, first.num_vertices))
        return d.T  # (#V, k): a view; column j is contiguous

    def fuzzy_geodesic(self, mesh: MeshArg, p: int, q: int, *, sigma: Optional[float] = None,
                       sigma_fraction: Optional[float] = None, method: Optional[str] = None,
                       **distance_options) -> np.ndarray:
        """Eq. 1, the fuzzy geodesic G_pq between vertices p and q: ndarray (#V,) float64 in
        [0, 1], 1 on the shortest paths from p to q. ``sigma`` in mesh units, or
        ``sigma_fraction`` of the pair's geodesic distance (default 0.1)."""
        return self._fuzzy(mesh, [p, q], False, sigma, sigma_fraction, method, distance_options)

    def fuzzy_geodesic_sum(self, mesh: MeshArg, points, *, sigma: Optional[float] = None,
                           sigma_fraction: Optional[float] = None, method: Optional[str] = None,
                           **distance_options) -> np.ndarray:
        """The sum of G over all pairs i < j of ``points`` (the paper's Figure 1): (#V,)
        float64."""
        return self._fuzzy(mesh, points, True, sigma, sigma_fraction, method, distance_options)

    def _fuzzy(self, mesh, points, sum_all_pairs, sigma, sigma_fraction, method, options):
        mesh_id = self._mesh_id(mesh)
        request = pb.GetFuzzyGeodesicRequest(
            mesh_id=mesh_id, vertex_ids=_ids(points, "points"), sum_all_pairs=sum_all_pairs,
            sigma=self._sigma(sigma, sigma_fraction), distance=self._distance(method, **options))
        first, arrays = self._stream(self._stub.GetFuzzyGeodesic, request, mesh_id)
        return arrays.get("values", "<f8", (first.num_vertices,))

    def intersection_configuration(self, mesh: MeshArg, points, *, sigma=None,
                                   sigma_fraction=None, p=None, weighting=None,
                                   normalization=None, method=None,
                                   **distance_options) -> np.ndarray:
        """Definition 4.2: the IC of the point set as an ndarray (P, P) float64 over unordered
        pairs, P = m (m + 1) / 2, pairs numbered (0,0), (0,1), .., (0,m-1), (1,1), ...
        ``p``: the norm (a number >= 1 or "inf"; default 1); ``weighting``: "area" or "vertex";
        ``normalization``: "none" or "cosine"."""
        mesh_id = self._mesh_id(mesh)
        request = pb.GetIntersectionConfigurationRequest(
            mesh_id=mesh_id, vertex_ids=_ids(points, "points"),
            ic=self._ic(sigma, sigma_fraction, p, weighting, normalization),
            distance=self._distance(method, **distance_options))
        first, arrays = self._stream(self._stub.GetIntersectionConfiguration, request, mesh_id)
        return arrays.get("matrix", "<f8", (first.num_pairs, first.num_pairs))

    ic = intersection_configuration

    def features(self, mesh: MeshArg, count: int = 8, *, time_scale: Optional[float] = None,
                 min_separation: Optional[float] = None, eigenpairs: Optional[int] = None,
                 hks_field: bool = False) -> Features:
        """The ``count`` most persistent maxima of the heat kernel signature (Section 5).

        ``time_scale``: the HKS time on the unit-area mesh (default 1 / lambda_2);
        ``min_separation``: the smallest geodesic distance between points, in units of
        sqrt(surface area); ``hks_field``: also return the (#V,) HKS field.
        """
        mesh_id = self._mesh_id(mesh)
        request = pb.DetectFeaturesRequest(
            mesh_id=mesh_id, count=count, time_scale=time_scale or 0.0,
            min_separation=min_separation or 0.0, num_eigenpairs=eigenpairs or 0,
            include_hks_field=hks_field)
        first, arrays = self._stream(self._stub.DetectFeatures, request, mesh_id)
        f = first.features
        return Features(
            vertices=np.array([p.vertex_id for p in f], dtype=np.int32),
            hks=np.array([p.hks for p in f], dtype=np.float64),
            persistence=np.array([p.persistence for p in f], dtype=np.float64),
            essential=np.array([p.essential for p in f], dtype=bool),
            time_scale=first.time_scale, num_maxima=first.num_maxima,
            hks_field=arrays.get("hks", "<f8", (first.num_vertices,)) if hks_field else None)

    # ------------------------------------------------------------------ search

    def _scoring(self, scorer=None, method=None, sigma=None, sigma_fraction=None, p=None,
                 weighting=None, normalization=None, gdd_normalize=False, hks_weight=None,
                 **distance_options) -> "pb.ScoringOptions":
        return pb.ScoringOptions(
            scorer=_enum(_SCORERS, scorer, "scorer"),
            distance=self._distance(method, **distance_options),
            ic=self._ic(sigma, sigma_fraction, p, weighting, normalization),
            gdd_normalize=gdd_normalize, hks_weight=hks_weight or 0.0)

    @staticmethod
    def _maps(results) -> list:
        return [ScoredMap(np.array(r.map.target_positions, dtype=np.int32), r.score)
                for r in results]

    def rank(self, source: MeshArg, target: MeshArg, source_points, target_points, *,
             top: Optional[int] = None, search: Optional[str] = None, rank_of=None,
             **scoring) -> Ranking:
        """Section 5.1: the best permutations between two point sets of the same size m.

        Returns a :class:`Ranking`: a list of (map, score), best first, map an (m,) int32 array
        (source point i -> target point map[i]); ``top``: how many (default 16); ``search``:
        "exact" (default) or "exhaustive"; ``rank_of``: maps whose rank among all m! to report
        (``.ranks``). Scoring options: scorer ("icd", "gdd"), method, sigma, sigma_fraction, p,
        weighting, normalization, gdd_normalize, hks_weight.
        """
        src, dst = self._mesh_id(source), self._mesh_id(target)
        request = pb.RankPermutationsRequest(
            source=pb.PointSet(mesh_id=src, vertex_ids=_ids(source_points, "source_points")),
            target=pb.PointSet(mesh_id=dst, vertex_ids=_ids(target_points, "target_points")),
            scoring=self._scoring(**scoring), top_k=top or 0,
            search=_enum(_SEARCHES, search, "search"),
            rank_of=[pb.PointMap(target_positions=_ids(m, "rank_of")) for m in rank_of or ()])
        r = self._unary(self._stub.RankPermutations, request, src)
        ranks = [{"rank": x.rank, "better": x.better, "tied": x.tied, "score": x.score}
                 for x in r.ranks]
        return Ranking(self._maps(r.results), r.nodes, ranks)

    def beam(self, source: MeshArg, target: MeshArg, source_points, target_points, *,
             top: Optional[int] = None, prune_from: Optional[int] = None,
             width: Optional[int] = None, **scoring) -> Ranking:
        """Section 5.2: m source points into m' >= m target points by beam search.

        Returns a :class:`Ranking` of (map, score), best first, map an (m,) int32 array of
        positions in ``target_points``. ``prune_from``: the first pruned level (default
        min(5, m)); ``width``: nodes kept per level (default: the paper's rule). Scoring
        options as for :meth:`rank`.
        """
        src, dst = self._mesh_id(source), self._mesh_id(target)
        request = pb.BeamSearchRequest(
            source=pb.PointSet(mesh_id=src, vertex_ids=_ids(source_points, "source_points")),
            target=pb.PointSet(mesh_id=dst, vertex_ids=_ids(target_points, "target_points")),
            scoring=self._scoring(**scoring), top_k=top or 0,
            prune_from_level=prune_from or 0, beam_width=width or 0)
        r = self._unary(self._stub.BeamSearch, request, src)
        return Ranking(self._maps(r.results), r.nodes)

    def match(self, source: MeshArg, target: MeshArg, *, dense: bool = False,
              alternative_margin: Optional[float] = None,
              max_alternatives: Optional[int] = None,
              sparse_proxy_above_vertices: Optional[int] = None,
              sparse_proxy_vertices: Optional[int] = None) -> Match:
        """Automatic correspondence of two meshes, no landmarks (the MatchShapes RPC).

        Returns a :class:`Match`: ``source``/``target`` (m,) int32 vertex ids of the matched
        feature points, ``confidence`` (m,) in [0, 1), ``score`` (lower is better),
        ``alternatives`` (the maps the scorer cannot tell from the best within
        ``alternative_margin``, e.g. the other side of a symmetric shape; at most
        ``max_alternatives``, default 16), and with ``dense`` the (#V_source,) int32 target
        vertex of every source vertex (``dense_confidence`` alongside). A mesh with more than
        ``sparse_proxy_above_vertices`` vertices (server default 60000; 0: never) is matched on
        a proxy of ``sparse_proxy_vertices`` (default 25000), its ids lifted back. Options
        left unset are the server's (core's cross-validated) defaults.
        """
        src, dst = self._mesh_id(source), self._mesh_id(target)
        request = pb.MatchShapesRequest(source_mesh_id=src, target_mesh_id=dst, dense=dense,
                                        alternative_margin=alternative_margin or 0.0)
        if max_alternatives is not None:
            request.max_alternatives = max_alternatives
        if sparse_proxy_above_vertices is not None:
            request.sparse_proxy_above_vertices = sparse_proxy_above_vertices
        if sparse_proxy_vertices is not None:
            request.sparse_proxy_vertices = sparse_proxy_vertices
        first, arrays = self._stream(self._stub.MatchShapes, request, src)

        def one(c, alternatives=()) -> Match:
            return Match(
                source=np.array([m.source_vertex_id for m in c.matches], dtype=np.int32),
                target=np.array([m.target_vertex_id for m in c.matches], dtype=np.int32),
                confidence=np.array([m.confidence for m in c.matches], dtype=np.float64),
                score=c.score, alternatives=list(alternatives))

        best = one(first.best, [one(a) for a in first.alternatives])
        if not dense:
            return best
        n = (first.source_num_vertices,)
        return dataclasses.replace(best, dense=arrays.get("dense_map", "<i4", n),
                                   dense_confidence=arrays.get("dense_confidence", "<f8", n))

    # ------------------------------------------------------------------ server

    def stats(self) -> dict:
        """The server's counters: version, uptime_seconds, requests, store and cache sizes,
        and per cache kind its entries, bytes, hits, misses, waits, evictions, reclaimed
        (hits on evicted values a request still held), evicted_in_use and
        evicted_in_use_bytes (evicted values requests hold now)."""
        r = self._unary(self._stub.GetServerStats, pb.GetServerStatsRequest())
        return {"version": r.version, "uptime_seconds": r.uptime_seconds, "requests": r.requests,
                "store_meshes": r.store_meshes, "store_bytes": r.store_bytes,
                "cache_bytes": r.cache_bytes, "cache_budget_bytes": r.cache_budget_bytes,
                "cache": {k.kind: {"entries": k.entries, "bytes": k.bytes, "hits": k.hits,
                                   "misses": k.misses, "waits": k.waits,
                                   "evictions": k.evictions, "reclaimed": k.reclaimed,
                                   "evicted_in_use": k.evicted_in_use,
                                   "evicted_in_use_bytes": k.evicted_in_use_bytes}
                          for k in r.cache}}

    def health(self) -> bool:
        """True if the server's standard health service (grpc.health.v1) says SERVING."""
        from .health.v1 import health_pb2, health_pb2_grpc
        stub = health_pb2_grpc.HealthStub(self._channel)
        r = self._unary(stub.Check, health_pb2.HealthCheckRequest())
        return r.status == health_pb2.HealthCheckResponse.SERVING
