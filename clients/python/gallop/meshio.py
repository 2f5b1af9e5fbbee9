"""Animations from files, read as `gallop` reads them (docs/formats.md#inputs): a folder of
per-frame OBJ files, an OBJ + PC2 pair, or a folder of per-frame Draco files (sent as they are).

Every reader checks its input before sizing anything by it and raises GallopError
(INVALID_ARGUMENT naming the file and line or field; NOT_FOUND for a missing path)."""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import List, Tuple, Union

import grpc
import numpy as np

from gallop.errors import GallopError, invalid_input

PathLike = Union[str, "os.PathLike[str]"]

_PC2_MAGIC = b"POINTCACHE2\0"
_PC2_HEADER = 32


@dataclass
class MeshFrames:
    """A deforming triangle mesh: one triangle list, the vertex positions of every frame.

    triangles: (N, 3) integer array of 0-based vertex indices.
    positions: (M, V, 3) array of positions, frame-major; converted to float32 for encoding.
    """

    triangles: np.ndarray
    positions: np.ndarray

    @property
    def num_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def num_vertices(self) -> int:
        return int(self.positions.shape[1])

    @property
    def num_triangles(self) -> int:
        return int(self.triangles.shape[0])


def _not_found(path: Path, what: str = "no such file or folder") -> GallopError:
    return GallopError(grpc.StatusCode.NOT_FOUND, f"{path}: {what}")


def parse_obj(text: str, source: str) -> Tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) float64, triangles (N, 3) int64) of an OBJ file's `v` and `f` lines.

    Polygons become fans (0, i, i + 1); corners may be v, v/vt, v//vn or v/vt/vn, 1-based or
    negative (relative to the vertices read so far). Refuses malformed numbers, a `v` with
    fewer than 3 coordinates, a face with fewer than 3 corners, index 0, an index outside the
    vertices, and a face that repeats a vertex; messages name `source` and the line.
    """
    vertices: List[Tuple[float, float, float]] = []
    triangles: List[Tuple[int, int, int]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        where = f"{source}:{number}"
        if fields[0] == "v":
            if len(fields) < 4:
                raise invalid_input(f"{where}: v has {len(fields) - 1} coordinates, expected 3")
            try:
                vertices.append((float(fields[1]), float(fields[2]), float(fields[3])))
            except ValueError:
                raise invalid_input(f"{where}: malformed coordinate in '{line.strip()}'") from None
        elif fields[0] == "f":
            if len(fields) < 4:
                raise invalid_input(f"{where}: face has {len(fields) - 1} corners, expected >= 3")
            corners = []
            for corner in fields[1:]:
                token = corner.split("/", 1)[0]
                try:
                    index = int(token)
                except ValueError:
                    raise invalid_input(f"{where}: malformed vertex index '{corner}'") from None
                if index == 0:
                    raise invalid_input(f"{where}: vertex index 0 (OBJ indices start at 1)")
                resolved = index - 1 if index > 0 else len(vertices) + index
                if resolved < 0 or resolved >= len(vertices):
                    raise invalid_input(
                        f"{where}: vertex index {index} outside the {len(vertices)} vertices read"
                    )
                corners.append(resolved)
            if len(set(corners)) != len(corners):
                raise invalid_input(f"{where}: face repeats a vertex")
            for i in range(1, len(corners) - 1):
                triangles.append((corners[0], corners[i], corners[i + 1]))
    if not vertices:
        raise invalid_input(f"{source}: no vertices")
    if not triangles:
        raise invalid_input(f"{source}: no faces")
    return (
        np.asarray(vertices, dtype=np.float64),
        np.asarray(triangles, dtype=np.int64).reshape(-1, 3),
    )


def read_obj(path: PathLike) -> Tuple[np.ndarray, np.ndarray]:
    """parse_obj() of the file at `path`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise _not_found(path) from None
    except OSError as e:
        raise GallopError(grpc.StatusCode.NOT_FOUND, f"{path}: cannot read ({e.strerror})") from None
    return parse_obj(text, str(path))


def read_pc2(path: PathLike, num_points: int) -> np.ndarray:
    """The (samples, points, 3) float32 positions of a PC2 file whose point count must be
    `num_points`; the size must be exactly 32 + samples x points x 12 bytes."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _not_found(path) from None
    if len(data) < _PC2_HEADER or data[:12] != _PC2_MAGIC:
        raise invalid_input(f"{path}: not a PC2 file (no POINTCACHE2 magic)")
    version, points = struct.unpack_from("<ii", data, 12)
    (samples,) = struct.unpack_from("<i", data, 28)
    if version != 1:
        raise invalid_input(f"{path}: version is {version}, expected 1")
    if points != num_points:
        raise invalid_input(f"{path}: points is {points}, expected the OBJ's {num_points}")
    if samples < 1:
        raise invalid_input(f"{path}: samples is {samples}, expected >= 1")
    expected = _PC2_HEADER + samples * points * 12
    if len(data) != expected:
        raise invalid_input(f"{path}: {len(data)} bytes, expected {expected} for {samples} samples")
    return np.frombuffer(data, dtype="<f4", offset=_PC2_HEADER).reshape(samples, points, 3)


def _last_number(stem: str):
    match = re.search(r"(\d+)\D*$", stem)
    return int(match.group(1)) if match else None


def list_frames_by_number(folder: PathLike, extension: str) -> List[Path]:
    """The files of `folder` ending in `extension` (any case), ordered by the last number in
    their names (frame_2 before frame_10). Refuses a name without a number and two files with
    the same number."""
    folder = Path(folder)
    if not folder.exists():
        raise _not_found(folder, "no such folder")
    if not folder.is_dir():
        raise invalid_input(f"{folder}: is not a folder")
    numbered = []
    for entry in folder.iterdir():
        if not entry.is_file() or entry.suffix.lower() != extension:
            continue
        number = _last_number(entry.stem)
        if number is None:
            raise invalid_input(f"{entry}: no frame number in the file name")
        numbered.append((number, entry))
    if not numbered:
        raise invalid_input(f"{folder}: holds no {extension} files")
    numbered.sort()
    for (a, first), (b, second) in zip(numbered, numbered[1:]):
        if a == b:
            raise invalid_input(f"{first} and {second.name} both carry frame number {a}")
    return [entry for _, entry in numbered]


def read_obj_folder(folder: PathLike) -> MeshFrames:
    """One OBJ per frame; every file must have the first file's vertex count and faces."""
    files = list_frames_by_number(folder, ".obj")
    first_vertices, triangles = read_obj(files[0])
    positions = np.empty((len(files),) + first_vertices.shape, dtype=np.float32)
    positions[0] = first_vertices
    for p, file in enumerate(files[1:], start=1):
        vertices, faces = read_obj(file)
        if vertices.shape != first_vertices.shape:
            raise invalid_input(
                f"{file}: frame {p} has {len(vertices)} vertices, expected {len(first_vertices)}"
            )
        if not np.array_equal(faces, triangles):
            raise invalid_input(f"{file}: frame {p}: faces differ from {files[0].name}")
        positions[p] = vertices
    return MeshFrames(triangles, positions)


def read_obj_pc2(path: PathLike) -> MeshFrames:
    """`NAME.obj` (triangles, vertex count) with `NAME.pc2` beside it (every frame's positions);
    `path` may name either."""
    path = Path(path)
    obj, pc2 = path.with_suffix(".obj"), path.with_suffix(".pc2")
    for candidate in (obj, pc2):
        if not candidate.exists():
            upper = candidate.with_suffix(candidate.suffix.upper())
            if upper.exists():
                candidate = upper
        if candidate.suffix.lower() == ".obj":
            obj = candidate
        else:
            pc2 = candidate
    vertices, triangles = read_obj(obj)
    return MeshFrames(triangles, read_pc2(pc2, len(vertices)))


def read_draco_folder(folder: PathLike) -> List[bytes]:
    """The bytes of every .drc file of `folder`, in frame-number order (sent as they are)."""
    return [file.read_bytes() for file in list_frames_by_number(folder, ".drc")]


def read_animation(path: PathLike) -> Union[MeshFrames, List[bytes]]:
    """What `gallop ingest PATH` reads: a folder of .obj frames or of .drc frames (bytes, not
    decoded), or an .obj/.pc2 pair."""
    path = Path(path)
    if path.is_dir():
        has_drc = any(e.suffix.lower() == ".drc" for e in path.iterdir())
        has_obj = any(e.suffix.lower() == ".obj" for e in path.iterdir())
        if has_drc and has_obj:
            raise invalid_input(f"{path}: holds both .drc and .obj files; keep one kind")
        return read_draco_folder(path) if has_drc else read_obj_folder(path)
    if path.suffix.lower() in (".obj", ".pc2"):
        return read_obj_pc2(path)
    if not path.exists():
        raise _not_found(path)
    raise invalid_input(f"{path}: expected a folder of .obj or .drc frames, or an .obj/.pc2 pair")
