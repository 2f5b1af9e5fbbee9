"""Client: a typed wrapper over gallopd's gallop.v1.Motion service (docs/api.md).

Every method returns the generated protobuf message of its rpc (gallop.v1.gallop_pb2, typed by
the generated .pyi) and raises GallopError for a failed call, carrying the status code and the
ErrorInfo reason the server attached."""

from __future__ import annotations

import os
from typing import Iterable, Iterator, List, Optional, Sequence, Tuple, Union

import grpc

from gallop import draco, meshio
from gallop.errors import GallopError, from_rpc_error, invalid_input
from gallop.meshio import MeshFrames, PathLike

try:
    from gallop.v1 import gallop_pb2 as pb
    from gallop.v1 import gallop_pb2_grpc as pb_grpc
except ImportError as e:  # the stubs are generated, not committed
    raise ImportError(
        "gallop.v1 stubs are missing: generate them with "
        "clients/python/generate_stubs.py OUT_DIR and put OUT_DIR on PYTHONPATH, or install "
        "the package with cmake --install (clients/python/README.md)"
    ) from e

# Defaults shared with the `gallop` command line (client/remote/connection.h).
DEFAULT_SERVER = "127.0.0.1:50051"
SERVER_ENV = "GALLOP_SERVER"
TOKEN_ENV = "GALLOP_TOKEN"

# What an upload may be: a path `gallop ingest` accepts, a MeshFrames (e.g. numpy arrays), or
# Draco bitstreams already encoded (one bytes per frame, sent as they are).
Upload = Union[str, "os.PathLike[str]", MeshFrames, Sequence[bytes]]


def _read_file(path: PathLike, what: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise GallopError(grpc.StatusCode.NOT_FOUND, f"{what} {path}: cannot open ({e.strerror})") from None


def _check_token(token: str, source: str) -> str:
    token = token.strip()
    if not token:
        raise invalid_input(f"{source} is empty")
    if any(c <= " " or c >= "\x7f" for c in token):
        raise invalid_input(
            f"{source} holds a space or a character outside printable ASCII; a token has none"
        )
    return token


class Client:
    """A connection to gallopd.

    addr: host:port; None means $GALLOP_SERVER, else 127.0.0.1:50051.
    token: bearer token sent as "authorization: Bearer TOKEN" with every call; None means
        $GALLOP_TOKEN when set, else no token. token_file: read the token from this file
        instead (surrounding whitespace dropped), like `gallop --token-file`.
    tls: connect with TLS trusting gRPC's default root certificates (`gallop --tls`).
    root_certificates: PEM bytes, or a path to a PEM file, of the roots to trust; implies TLS
        (`--tls-ca`).
    client_certificate, client_key: PEM bytes or paths of a client certificate chain and its
        key for mutual TLS; both or neither; imply TLS (`--tls-client-cert/--tls-client-key`).
    timeout: deadline of each call in seconds; None means no deadline.
    draco_encoder: the draco_encoder binary used for MeshFrames uploads (default: on PATH).

    The channel connects lazily, at the first call. Use as a context manager or call close().
    """

    def __init__(
        self,
        addr: Optional[str] = None,
        token: Optional[str] = None,
        *,
        token_file: Optional[PathLike] = None,
        tls: bool = False,
        root_certificates: Union[bytes, PathLike, None] = None,
        client_certificate: Union[bytes, PathLike, None] = None,
        client_key: Union[bytes, PathLike, None] = None,
        timeout: Optional[float] = None,
        draco_encoder: Optional[str] = None,
    ) -> None:
        self.address = addr or os.environ.get(SERVER_ENV) or DEFAULT_SERVER
        self.timeout = timeout
        self._draco_encoder = draco_encoder
        if token is not None and token_file is not None:
            raise invalid_input("give token or token_file, not both")
        if token_file is not None:
            token = _check_token(_read_file(token_file, "token_file").decode("ascii", "replace"),
                                 f"token_file {token_file}")
        elif token is not None:
            token = _check_token(token, "token")
        elif os.environ.get(TOKEN_ENV):
            token = _check_token(os.environ[TOKEN_ENV], f"${TOKEN_ENV}")
        self._metadata: Tuple[Tuple[str, str], ...] = (
            (("authorization", f"Bearer {token}"),) if token else ()
        )
        if (client_certificate is None) != (client_key is None):
            raise invalid_input("client_certificate and client_key must be given together")
        options = [("grpc.max_receive_message_length", -1)]
        if tls or root_certificates is not None or client_certificate is not None:
            credentials = grpc.ssl_channel_credentials(
                root_certificates=self._pem(root_certificates, "root_certificates"),
                private_key=self._pem(client_key, "client_key"),
                certificate_chain=self._pem(client_certificate, "client_certificate"),
            )
            self._channel = grpc.secure_channel(self.address, credentials, options=options)
        else:
            self._channel = grpc.insecure_channel(self.address, options=options)
        self._stub = pb_grpc.MotionStub(self._channel)

    @staticmethod
    def _pem(value: Union[bytes, PathLike, None], what: str) -> Optional[bytes]:
        if value is None or isinstance(value, bytes):
            return value
        return _read_file(value, what)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- plumbing --------------------------------------------------------------------------

    def _call(self, method, request):
        try:
            return method(request, timeout=self.timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None

    def _frames_of(self, upload: Upload) -> List[bytes]:
        if isinstance(upload, MeshFrames):
            return draco.encode_frames(upload, self._draco_encoder)
        if isinstance(upload, (str, os.PathLike)):
            loaded = meshio.read_animation(upload)
            if isinstance(loaded, MeshFrames):
                return draco.encode_frames(loaded, self._draco_encoder)
            return loaded
        frames = list(upload)
        if not all(isinstance(f, (bytes, bytearray, memoryview)) for f in frames):
            raise invalid_input("an upload is a path, a MeshFrames or a sequence of Draco bytes")
        return [bytes(f) for f in frames]

    @staticmethod
    def _header(name: str, tags: Iterable[str], frame_rate: float, options) -> "pb.AnimationHeader":
        header = pb.AnimationHeader(name=name, tags=list(tags), frame_rate=frame_rate)
        if options is not None:
            header.options.CopyFrom(
                options if isinstance(options, pb.AnalysisOptions) else pb.AnalysisOptions(**options)
            )
        return header

    # -- rpcs --------------------------------------------------------------------------------

    def ingest(
        self,
        upload: Upload,
        *,
        name: Optional[str] = None,
        tags: Iterable[str] = (),
        frame_rate: float = 30.0,
        options=None,
    ) -> "pb.IngestResponse":
        """Uploads, analyses and stores one animation (rpc Ingest).

        upload: a path (folder of .obj or .drc frames, .obj/.pc2 pair), a MeshFrames, or one
            Draco bitstream per frame.
        name: display name; default the file's stem or folder's name, "animation" otherwise.
        tags, frame_rate (frames per second, > 0), options (AnalysisOptions or a dict of its
            fields; unset means the server's defaults).
        Idempotent by content: the same frames again return the stored id with
        already_existed = True.
        """
        if name is None:
            name = _default_name(upload)
        frames = self._frames_of(upload)
        header = self._header(name, tags, frame_rate, options)

        return self._call(self._stub.Ingest, _stream(pb.IngestRequest, header, frames))

    def query(
        self,
        target: Union[int, Upload],
        *,
        top_k: int = 10,
        min_rho: Optional[float] = None,
        required_tags: Iterable[str] = (),
        aligner: int = 0,
        exclude_target: bool = False,
        frame_rate: float = 30.0,
        options=None,
    ) -> "pb.QueryResponse":
        """Ranks stored animations by motion similarity to `target` (rpc Query): a stored
        animation's id (int), or an upload as for ingest() (analysed, never stored).
        aligner: a gallop_pb2.Aligner value (default Smith-Waterman)."""
        header = pb.QueryHeader(
            top_k=top_k,
            required_tags=list(required_tags),
            aligner=aligner,
            exclude_target=exclude_target,
        )
        if min_rho is not None:
            header.min_rho = min_rho
        frames: List[bytes] = []
        if isinstance(target, int) and not isinstance(target, bool):
            header.animation_id = target
        else:
            frames = self._frames_of(target)
            header.upload.CopyFrom(self._header("", (), frame_rate, options))

        return self._call(self._stub.Query, _stream(pb.QueryRequest, header, frames))

    def list(
        self,
        page_size: int = 0,
        page_token: str = "",
        required_tags: Iterable[str] = (),
        view: int = 0,
    ) -> "pb.ListAnimationsResponse":
        """One page of stored animations in ascending id order (rpc ListAnimations).
        page_size 0 means the server's 100; pass the previous page's next_page_token (with the
        same required_tags) to get the next page (empty on the last page).
        view: a gallop_pb2.AnimationView value; the default (BASIC) leaves four analysis counts
        of each summary 0, ANIMATION_VIEW_FULL fills every field as get() does."""
        request = pb.ListAnimationsRequest(
            page_size=page_size,
            page_token=page_token,
            required_tags=list(required_tags),
            view=view,
        )
        return self._call(self._stub.ListAnimations, request)

    def animations(
        self, page_size: int = 0, required_tags: Iterable[str] = (), view: int = 0
    ) -> Iterator["pb.Animation"]:
        """Every stored animation (carrying all `required_tags`), page after page; view as for
        list()."""
        tags = list(required_tags)
        token = ""
        while True:
            page = self.list(page_size, token, tags, view)
            yield from page.animations
            token = page.next_page_token
            if not token:
                return

    def update(
        self,
        animation_id: int,
        name: Optional[str] = None,
        tags: Optional[Iterable[str]] = None,
    ) -> "pb.Animation":
        """Replaces the name and/or the tags of a stored animation (rpc UpdateAnimation; needs
        the writer role) and returns it as get() would. A field left None keeps its stored
        value; tags=[] removes every tag. Raises GallopError (INVALID_ARGUMENT) before any call
        when both are None."""
        animation = pb.Animation(id=animation_id)
        paths = []
        if name is not None:
            animation.name = name
            paths.append("name")
        if tags is not None:
            if isinstance(tags, str):
                raise invalid_input("tags is one string; pass a list of tags")
            animation.tags.extend(tags)
            paths.append("tags")
        if not paths:
            raise invalid_input("update: nothing to change; pass name or tags")
        request = pb.UpdateAnimationRequest(animation=animation)
        request.update_mask.paths.extend(paths)
        return self._call(self._stub.UpdateAnimation, request)

    def get(self, animation_id: int) -> "pb.Animation":
        """Metadata and analysis summary of one stored animation (rpc GetAnimation)."""
        return self._call(self._stub.GetAnimation, pb.GetAnimationRequest(id=animation_id))

    def delete(self, animation_id: int) -> None:
        """Removes a stored animation (rpc DeleteAnimation; needs the admin role)."""
        self._call(self._stub.DeleteAnimation, pb.DeleteAnimationRequest(id=animation_id))

    def analysis(
        self,
        animation_id: int,
        include_footprints: bool = False,
        include_node_of_triangle: bool = False,
    ) -> "pb.Analysis":
        """The full analysis of a stored animation (rpc GetAnalysis)."""
        request = pb.GetAnalysisRequest(
            id=animation_id,
            include_footprints=include_footprints,
            include_node_of_triangle=include_node_of_triangle,
        )
        return self._call(self._stub.GetAnalysis, request)

    def compare(self, first_id: int, second_id: int, aligner: int = 0) -> "pb.CompareResponse":
        """Similarity of two stored animations (rpc Compare)."""
        request = pb.CompareRequest(first_id=first_id, second_id=second_id, aligner=aligner)
        return self._call(self._stub.Compare, request)

    def export(self, animation_id: int) -> Tuple["pb.Animation", List[bytes]]:
        """A stored animation and its Draco frames byte for byte as uploaded (rpc
        ExportAnimation); the frames re-ingest to the same content hash."""
        try:
            animation = None
            frames: List[bytes] = []
            stream = self._stub.ExportAnimation(
                pb.ExportAnimationRequest(id=animation_id),
                timeout=self.timeout,
                metadata=self._metadata,
            )
            for message in stream:
                if message.HasField("animation"):
                    animation = message.animation
                else:
                    frames.append(message.frame)
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None
        return animation, frames

    def train(self, **parameters) -> "pb.Model":
        """Trains a new model on the stored corpus and makes it active (rpc TrainModel; needs
        the admin role). parameters: TrainModelRequest fields (num_clusters, pca_variance,
        max_prototypes, seed). Returns the new model."""
        try:
            model = None
            for progress in self._stub.TrainModel(
                pb.TrainModelRequest(**parameters), timeout=self.timeout, metadata=self._metadata
            ):
                if progress.stage == pb.TrainModelProgress.STAGE_DONE:
                    model = progress.model
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None
        return model

    def model(self) -> "pb.Model":
        """The active model (rpc GetModel); NOT_FOUND before the first training."""
        return self._call(self._stub.GetModel, pb.GetModelRequest())


def _stream(request_type, header, frames: List[bytes]):
    """The upload framing of Ingest and Query: the header, then one message per frame."""
    yield request_type(header=header)
    for frame in frames:
        yield request_type(frame=frame)


def _default_name(upload: Upload) -> str:
    if isinstance(upload, (str, os.PathLike)):
        path = os.fspath(upload).rstrip("/")
        base = os.path.basename(path)
        stem, ext = os.path.splitext(base)
        return stem if ext.lower() in (".obj", ".pc2") else base
    return "animation"
