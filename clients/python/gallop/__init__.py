"""Python client of gallopd, the Gallop motion-search gRPC service.

    from gallop import Client
    with Client("127.0.0.1:50051", token="...") as client:
        stored = client.ingest("syn/horse-gallop-syn.obj", tags=["horse"])
        for result in client.query(stored.animation_id).results:
            print(result.animation_id, result.name, result.score)

The generated stubs (gallop.v1.gallop_pb2, gallop._rpc) may live in another folder on
sys.path than this file: the package's path is extended over every `gallop` folder on it.
"""

from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)

from gallop.errors import GallopError  # noqa: E402
from gallop.meshio import MeshFrames, read_animation  # noqa: E402
from gallop.client import Client  # noqa: E402

__all__ = ["Client", "GallopError", "MeshFrames", "read_animation"]
