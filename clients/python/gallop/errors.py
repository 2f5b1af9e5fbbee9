"""Failed calls as exceptions: the gRPC status code, the server's message, and the
machine-readable details gallopd attaches (google.rpc.ErrorInfo reason and metadata,
google.rpc.BadRequest fields; docs/api.md#error-details)."""

from __future__ import annotations

from typing import Dict, List, Optional

import grpc

# The trailer that carries a serialized google.rpc.Status with the error details.
_DETAILS_TRAILER = "grpc-status-details-bin"
_REQUEST_ID_TRAILER = "x-request-id"


class GallopError(Exception):
    """A call gallopd refused or that failed on the way, or bad input found before sending.

    Attributes:
        code: the gRPC status code (grpc.StatusCode), e.g. NOT_FOUND.
        message: the server's message (names the field, frame or limit at fault).
        reason: the ErrorInfo reason (e.g. "INVALID_CREDENTIALS", "LIMIT_EXCEEDED"), or None
            when the error carries no details.
        metadata: the ErrorInfo metadata (e.g. {"flag": "--max-frames", "limit": "20000"}).
        fields: the request fields a google.rpc.BadRequest names (e.g. ["header.frame_rate"]).
        request_id: the server's x-request-id of the call (matches its log line), or None.
    """

    def __init__(
        self,
        code: grpc.StatusCode,
        message: str,
        reason: Optional[str] = None,
        metadata: Optional[Dict[str, str]] = None,
        fields: Optional[List[str]] = None,
        request_id: Optional[str] = None,
    ) -> None:
        super().__init__(f"{message} ({code.name}{', ' + reason if reason else ''})")
        self.code = code
        self.message = message
        self.reason = reason
        self.metadata = dict(metadata or {})
        self.fields = list(fields or [])
        self.request_id = request_id


def invalid_input(message: str) -> GallopError:
    """A GallopError for input the client refuses before sending anything (INVALID_ARGUMENT)."""
    return GallopError(grpc.StatusCode.INVALID_ARGUMENT, message)


def from_rpc_error(error: grpc.RpcError) -> GallopError:
    """The GallopError of a failed call; `error` is the grpc.RpcError the stub raised."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    message = error.details() if hasattr(error, "details") else str(error)
    trailers = error.trailing_metadata() if hasattr(error, "trailing_metadata") else None
    reason = None
    metadata: Dict[str, str] = {}
    fields: List[str] = []
    request_id = None
    for key, value in trailers or ():
        if key == _REQUEST_ID_TRAILER:
            request_id = value if isinstance(value, str) else value.decode("ascii", "replace")
        elif key == _DETAILS_TRAILER:
            reason, metadata, fields = _parse_details(value)
    return GallopError(code, message or "", reason, metadata, fields, request_id)


def _parse_details(blob: bytes):
    # Imported here so that a package without generated stubs still imports (the stubs are
    # checked when a Client is made).
    from gallop._rpc import error_details_pb2, status_pb2

    status = status_pb2.Status()
    try:
        status.ParseFromString(blob)
    except Exception:  # a malformed trailer leaves the error without details
        return None, {}, []
    reason = None
    metadata: Dict[str, str] = {}
    fields: List[str] = []
    for detail in status.details:
        if detail.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
            info = error_details_pb2.ErrorInfo()
            detail.Unpack(info)
            reason = info.reason or None
            metadata = dict(info.metadata)
        elif detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            detail.Unpack(bad)
            fields = [violation.field for violation in bad.field_violations]
    return reason, metadata, fields
