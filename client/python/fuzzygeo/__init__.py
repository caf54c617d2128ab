"""fuzzygeo: a Python client of the fuzzygeo service (fuzzy geodesics and consistent sparse
correspondences between deformable shapes, Sun, Chen, Funkhouser, SGP 2010).

    import fuzzygeo
    c = fuzzygeo.Client("127.0.0.1:50051")
    a = c.upload("121.off")                   # or c.upload(vertices=V, faces=F)
    D = c.distances(a, sources=[0, 5])        # ndarray (#V, 2) float64

NumPy arrays in and out; errors raise fuzzygeo.FuzzyGeoError subclasses (NotFound,
InvalidArgument, ...) carrying the gRPC code and the server's message. The generated stubs are
fuzzygeo.v1.service_pb2 and fuzzygeo.v1.service_pb2_grpc.
"""

from .errors import *  # noqa: F401,F403
from .errors import __all__ as _error_names
from .client import Client, Features, Match, MeshInfo, Ranking, ScoredMap

__all__ = ["Client", "Features", "Match", "MeshInfo", "Ranking", "ScoredMap"] + _error_names
