"""Draco frames of a MeshFrames, encoded by Debian's `draco_encoder` (package `draco`).

What gallopd needs from each frame (docs/formats.md#draco): one triangular-mesh bitstream per
frame, every frame decoding to the same face list, and vertex i of every frame being the same
vertex. `gallop ingest` gets there with an int32 per-point attribute holding the source vertex
index (EncodeDracoFrames), which draco_encoder cannot write. Instead each frame goes through
draco_encoder as a binary PLY with

- sequential connectivity (`-cl 0`): it keeps the points in the PLY's vertex order and the
  faces in the PLY's face order, so the server, finding no vertex-index attribute, numbers
  vertices in that same order;
- lossless float32 positions (`-qp 0`): quantisation error varies with each frame's bounding box
  and reads as deformation;
- each vertex's index as its 24-bit RGB colour: draco_encoder's PLY reader merges vertices whose
  attributes are all equal, so two vertices at one position (seams, collapsed parts) would
  otherwise become one point and the frames would disagree in their point counts.

The bytes are deterministic: the same MeshFrames always encodes to the same frames, so a
re-ingest is recognised by its content hash.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import List, Optional

import grpc
import numpy as np

from gallop.errors import GallopError, invalid_input
from gallop.meshio import MeshFrames

# The RGB colour that numbers the vertices holds 24 bits.
MAX_VERTICES = 1 << 24

_VERTEX = np.dtype([("xyz", "<f4", (3,)), ("rgb", "u1", (3,))])
_FACE = np.dtype([("n", "u1"), ("corners", "<i4", (3,))])


def find_encoder(encoder: Optional[str] = None) -> str:
    """The draco_encoder to run: `encoder`, else $GALLOP_DRACO_ENCODER, else the one on PATH.
    Raises GallopError (FAILED_PRECONDITION) when there is none."""
    candidate = encoder or os.environ.get("GALLOP_DRACO_ENCODER") or shutil.which("draco_encoder")
    if not candidate or not os.access(candidate, os.X_OK):
        raise GallopError(
            grpc.StatusCode.FAILED_PRECONDITION,
            "draco_encoder not found (install Debian's package draco, or set "
            "$GALLOP_DRACO_ENCODER)",
        )
    return candidate


def check_frames(frames: MeshFrames) -> MeshFrames:
    """`frames` with positions as float32 and triangles as int32, after the checks the server
    would make, so a bad mesh fails here naming what is wrong: at least 2 frames, positions of
    shape (M, V, 3), finite coordinates, triangle corners in [0, V), no repeated corner, and at
    most 3 vertices per triangle (Draco's decoder refuses more points than corners)."""
    positions = np.asarray(frames.positions)
    triangles = np.asarray(frames.triangles)
    if positions.ndim != 3 or positions.shape[2] != 3:
        raise invalid_input(f"positions have shape {positions.shape}, expected (frames, vertices, 3)")
    if triangles.ndim != 2 or triangles.shape[1] != 3 or triangles.shape[0] == 0:
        raise invalid_input(f"triangles have shape {triangles.shape}, expected (N >= 1, 3)")
    num_frames, num_vertices = positions.shape[0], positions.shape[1]
    if num_frames < 2:
        raise invalid_input(f"{num_frames} frame(s); an animation has at least 2")
    if num_vertices > MAX_VERTICES:
        raise invalid_input(f"{num_vertices} vertices, over the {MAX_VERTICES} this encoder numbers")
    if num_vertices > 3 * triangles.shape[0]:
        raise invalid_input(
            f"{num_vertices} vertices for {triangles.shape[0]} triangles; Draco cannot decode more "
            "vertices than triangle corners"
        )
    if not np.issubdtype(triangles.dtype, np.integer):
        raise invalid_input(f"triangles have dtype {triangles.dtype}, expected integers")
    bad = np.argwhere((triangles < 0) | (triangles >= num_vertices))
    if len(bad):
        t, k = bad[0]
        raise invalid_input(
            f"triangle {t} corner {k} is {triangles[t, k]}, outside [0, {num_vertices})"
        )
    repeated = np.flatnonzero(
        (triangles[:, 0] == triangles[:, 1])
        | (triangles[:, 1] == triangles[:, 2])
        | (triangles[:, 0] == triangles[:, 2])
    )
    if len(repeated):
        raise invalid_input(f"triangle {repeated[0]} repeats a vertex")
    positions = positions.astype(np.float32, copy=False)
    finite = np.isfinite(positions).all(axis=(1, 2))
    if not finite.all():
        raise invalid_input(f"frame {int(np.flatnonzero(~finite)[0])} has a non-finite coordinate")
    return MeshFrames(triangles.astype(np.int32, copy=False), positions)


def frame_ply(triangles: np.ndarray, vertices: np.ndarray) -> bytes:
    """The binary PLY draco_encoder reads for one frame: float x y z and the vertex index as
    uchar red green blue (low byte first), then the triangles."""
    num_vertices = len(vertices)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {num_vertices}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        f"element face {len(triangles)}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    body = np.empty(num_vertices, dtype=_VERTEX)
    body["xyz"] = vertices
    index = np.arange(num_vertices, dtype=np.uint32)
    body["rgb"][:, 0] = index & 0xFF
    body["rgb"][:, 1] = (index >> 8) & 0xFF
    body["rgb"][:, 2] = (index >> 16) & 0xFF
    faces = np.empty(len(triangles), dtype=_FACE)
    faces["n"] = 3
    faces["corners"] = triangles
    return header.encode("ascii") + body.tobytes() + faces.tobytes()


def encode_frames(
    frames: MeshFrames, encoder: Optional[str] = None, jobs: Optional[int] = None
) -> List[bytes]:
    """One Draco bitstream per frame of `frames`, in frame order (see the module docstring).

    encoder: the draco_encoder binary (default: find_encoder()).
    jobs: frames encoded at once (default: the machine's cores).
    Raises GallopError: INVALID_ARGUMENT from check_frames(), FAILED_PRECONDITION without an
    encoder, INTERNAL naming the frame when draco_encoder fails.
    """
    frames = check_frames(frames)
    binary = find_encoder(encoder)
    with tempfile.TemporaryDirectory(prefix="gallop-draco-") as scratch:

        def encode(p: int) -> bytes:
            ply = Path(scratch) / f"frame_{p:05d}.ply"
            drc = ply.with_suffix(".drc")
            ply.write_bytes(frame_ply(frames.triangles, frames.positions[p]))
            run = subprocess.run(
                [binary, "-i", str(ply), "-o", str(drc), "-cl", "0", "-qp", "0"],
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                check=False,
            )
            if run.returncode != 0 or not drc.exists():
                raise GallopError(
                    grpc.StatusCode.INTERNAL,
                    f"frame {p}: draco_encoder failed (exit {run.returncode}): "
                    + run.stdout.decode("utf-8", "replace").strip(),
                )
            data = drc.read_bytes()
            ply.unlink()
            drc.unlink()
            return data

        with ThreadPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
            return list(pool.map(encode, range(frames.num_frames)))
