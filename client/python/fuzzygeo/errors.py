"""Errors of the fuzzygeo client: one exception class per gRPC status code.

Every failed call raises a subclass of :class:`FuzzyGeoError` carrying the gRPC status code
(``err.code``, a :class:`grpc.StatusCode`) and the server's message (``err.message``), which
names the field, the value and why (for example ``sources[1] = 99999 is out of range``).
"""

from __future__ import annotations

import grpc

__all__ = [
    "FuzzyGeoError", "Cancelled", "Unknown", "InvalidArgument", "DeadlineExceeded", "NotFound",
    "AlreadyExists", "PermissionDenied", "ResourceExhausted", "FailedPrecondition", "Aborted",
    "OutOfRange", "Unimplemented", "Internal", "Unavailable", "DataLoss", "Unauthenticated",
    "from_rpc_error",
]


class FuzzyGeoError(Exception):
    """A call failed. ``code``: the gRPC status code; ``message``: the server's explanation."""

    code: grpc.StatusCode = grpc.StatusCode.UNKNOWN

    def __init__(self, message: str, code: grpc.StatusCode | None = None):
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code

    def __str__(self) -> str:
        return f"{self.code.name}: {self.message}"


def _error(name: str, status: grpc.StatusCode, doc: str) -> type:
    return type(name, (FuzzyGeoError,), {"code": status, "__doc__": doc})


Cancelled = _error("Cancelled", grpc.StatusCode.CANCELLED, "The call was cancelled.")
Unknown = _error("Unknown", grpc.StatusCode.UNKNOWN, "An error without a status code.")
InvalidArgument = _error(
    "InvalidArgument", grpc.StatusCode.INVALID_ARGUMENT,
    "A value is wrong whatever the server's limits; the message names the field and value.")
DeadlineExceeded = _error(
    "DeadlineExceeded", grpc.StatusCode.DEADLINE_EXCEEDED,
    "The client's deadline (``timeout``) or the server's --request-time-limit expired.")
NotFound = _error("NotFound", grpc.StatusCode.NOT_FOUND, "No mesh with that id is stored.")
AlreadyExists = _error("AlreadyExists", grpc.StatusCode.ALREADY_EXISTS, "Already exists.")
PermissionDenied = _error("PermissionDenied", grpc.StatusCode.PERMISSION_DENIED,
                          "The credentials do not allow this call.")
ResourceExhausted = _error(
    "ResourceExhausted", grpc.StatusCode.RESOURCE_EXHAUSTED,
    "Over one of the server's limits; the message names the value, the limit and its flag.")
FailedPrecondition = _error(
    "FailedPrecondition", grpc.StatusCode.FAILED_PRECONDITION,
    "The input is valid but cannot be used, e.g. points on different connected components.")
Aborted = _error("Aborted", grpc.StatusCode.ABORTED, "The call was aborted.")
OutOfRange = _error("OutOfRange", grpc.StatusCode.OUT_OF_RANGE, "A value is out of range.")
Unimplemented = _error("Unimplemented", grpc.StatusCode.UNIMPLEMENTED,
                       "The server (or this client) does not implement the call.")
Internal = _error("Internal", grpc.StatusCode.INTERNAL, "A bug or a broken invariant.")
Unavailable = _error("Unavailable", grpc.StatusCode.UNAVAILABLE,
                     "The server cannot be reached (not running, wrong address).")
DataLoss = _error("DataLoss", grpc.StatusCode.DATA_LOSS, "Stored data is damaged.")
Unauthenticated = _error("Unauthenticated", grpc.StatusCode.UNAUTHENTICATED,
                         "No valid credentials (token) were sent.")

_BY_CODE = {cls.code: cls for cls in (
    Cancelled, Unknown, InvalidArgument, DeadlineExceeded, NotFound, AlreadyExists,
    PermissionDenied, ResourceExhausted, FailedPrecondition, Aborted, OutOfRange, Unimplemented,
    Internal, Unavailable, DataLoss, Unauthenticated)}


def from_rpc_error(error: grpc.RpcError) -> FuzzyGeoError:
    """The exception for a failed call: its class by status code, the server's message."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    cls = _BY_CODE.get(code, FuzzyGeoError)
    return cls(details or code.name, code)
