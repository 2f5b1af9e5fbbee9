"""Ingest through the Python client: from OBJ + PC2, from folders of OBJ frames and from numpy
frames, analysed as `gallop ingest` of the same files, and idempotent on re-ingest."""

from __future__ import annotations

import json
import subprocess
import time

import grpc
import numpy as np
import pytest

from gallop import GallopError, MeshFrames, read_animation
from gallop.draco import encode_frames


def _cli_ingest(gallop_cli, server, token, path) -> int:
    run = subprocess.run(
        [str(gallop_cli), "ingest", "--server", server.address, "--json", "-q", str(path)],
        env={"GALLOP_TOKEN": token, "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)["animations"][0]["id"]


def _retry(call):
    # Right after two ingests the server trains its first model on its own: until it has
    # labelled both, Compare answers UNAVAILABLE (retry) or FAILED_PRECONDITION.
    deadline = time.monotonic() + 300
    while True:
        try:
            return call()
        except GallopError as e:
            retryable = (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.FAILED_PRECONDITION)
            if e.code not in retryable or time.monotonic() > deadline:
                raise
        time.sleep(0.1)


def _graph_shape(key_frame):
    # Node order among rigid parts follows triangle order, which Draco's edgebreaker (used by
    # `gallop ingest`) changes; the graph is the same up to that order.
    nodes = sorted((n.kind, n.triangle_count) for n in key_frame.graph.nodes)
    return key_frame.frames.first, key_frame.frames.last, nodes, len(key_frame.graph.edges)


def _segments(analysis):
    return sorted(
        (s.frames.first, s.frames.last, s.triangle_count, s.deformed_voxels)
        for s in analysis.spatiotemporal_segments
    )


def _assert_same_analysis(client, first_id, second_id):
    first, second = client.analysis(first_id), client.analysis(second_id)
    assert first.summary == second.summary
    assert [s.frames for s in first.temporal_segments] == [s.frames for s in second.temporal_segments]
    # Segments found at the same frames are numbered in triangle order (see _graph_shape).
    assert _segments(first) == _segments(second)
    assert [_graph_shape(k) for k in first.key_frames] == [_graph_shape(k) for k in second.key_frames]


def test_obj_pc2_upload_is_analysed_like_gallop_ingest_of_the_same_file(
    admin, server, gallop_cli, synth
):
    path = synth / "pony-gallop-syn.obj"
    mine = admin.ingest(path, tags=["pony", "gallop"])
    assert not mine.already_existed
    theirs = _cli_ingest(gallop_cli, server, "admin-token-9d3e4b7a1c05f", path)
    assert theirs != mine.animation_id  # different Draco bytes, so a separate animation
    _assert_same_analysis(admin, mine.animation_id, theirs)
    # Same label sequence under the model both are labelled with: rho exactly 1.
    assert _retry(lambda: admin.compare(mine.animation_id, theirs)).rho == pytest.approx(1.0, abs=1e-12)
    stored = admin.get(mine.animation_id)
    assert stored.name == "pony-gallop-syn"
    assert sorted(stored.tags) == ["gallop", "pony"]
    assert stored.summary.vertices == 1086 and stored.summary.frames == 16


def test_real_animation_with_coincident_vertices_keeps_every_vertex(
    admin, server, gallop_cli, data_dir
):
    # chickenCrossing has vertices sharing a position in every frame; draco_encoder would weld
    # them without the per-vertex colour the client adds.
    path = data_dir / "chickenCrossing.obj"
    if not path.exists():
        pytest.skip(f"{path} is absent")
    frames = read_animation(path)
    mine = admin.ingest(path)
    assert mine.summary.vertices == frames.num_vertices
    assert mine.summary.triangles == frames.num_triangles
    theirs = _cli_ingest(gallop_cli, server, "admin-token-9d3e4b7a1c05f", path)
    _assert_same_analysis(admin, mine.animation_id, theirs)


def test_folder_of_obj_frames_uploads_like_the_same_animation_as_obj_pc2(admin, synth, synth_objdir):
    from_folder = admin.ingest(synth_objdir / "greyhound-jump-syn", tags=["greyhound"])
    assert admin.get(from_folder.animation_id).name == "greyhound-jump-syn"
    from_pair = admin.ingest(synth / "greyhound-jump-syn.obj")
    # `gallop synth` prints OBJ coordinates that read back to the same floats as the PC2, so
    # both encode to the same frames.
    assert from_pair.already_existed
    assert from_pair.animation_id == from_folder.animation_id


def test_numpy_frames_upload_and_equal_the_file_they_came_from(admin, synth):
    loaded = read_animation(synth / "greyhound-walk-syn.obj")
    frames = MeshFrames(
        triangles=np.array(loaded.triangles, dtype=np.int64),
        positions=np.array(loaded.positions, dtype=np.float64),
    )
    from_numpy = admin.ingest(frames, name="greyhound from numpy")
    assert not from_numpy.already_existed
    assert from_numpy.summary.vertices == 1955
    assert admin.ingest(synth / "greyhound-walk-syn.obj").animation_id == from_numpy.animation_id


def test_numpy_frames_made_from_scratch_are_stored_with_every_vertex(admin):
    # A strip of 2 x 20 vertices bending over 12 frames, vertices listed in a shuffled order and
    # two of them sharing a position: the server must see exactly these vertices and triangles.
    rng = np.random.default_rng(7)
    columns = 20
    base = np.array([[x, y, 0.0] for x in range(columns) for y in (0, 1)], dtype=np.float64)
    order = rng.permutation(len(base))
    triangles = []
    for x in range(columns - 1):
        a, b, c, d = 2 * x, 2 * x + 1, 2 * x + 2, 2 * x + 3
        triangles += [(a, c, b), (b, c, d)]
    inverse = np.argsort(order)
    triangles = inverse[np.array(triangles)]
    positions = []
    for p in range(12):
        angle = 0.08 * p
        bent = base.copy()
        bent[:, 2] = np.sin(angle * bent[:, 0]) * bent[:, 0] * 0.3
        positions.append(bent[order])
    positions = np.array(positions)
    positions[:, 1] = positions[:, 0]  # a coincident pair (not in a shared triangle)
    response = admin.ingest(MeshFrames(triangles, positions), name="strip", frame_rate=24)
    assert response.summary.vertices == len(base)
    assert response.summary.triangles == len(triangles)
    _, exported = admin.export(response.animation_id)
    assert exported == encode_frames(MeshFrames(triangles, positions))


def test_reingest_of_the_same_file_returns_the_stored_id(admin, synth):
    first = admin.ingest(synth / "pony-walk-syn.obj")
    again = admin.ingest(synth / "pony-walk-syn.obj", name="another name")
    assert again.already_existed
    assert again.animation_id == first.animation_id
    assert again.content_hash == first.content_hash
    assert admin.get(first.animation_id).name == "pony-walk-syn"


def test_exported_frames_reingest_to_the_same_animation(admin, synth):
    stored = admin.ingest(synth / "pony-jump-syn.obj")
    animation, frames = admin.export(stored.animation_id)
    assert animation.id == stored.animation_id and len(frames) == 16
    assert admin.ingest(frames, name="copy").animation_id == stored.animation_id


def test_frames_are_sequential_lossless_draco(synth):
    frames = encode_frames(read_animation(synth / "pony-walk-syn.obj"))
    assert len(frames) == 16
    for frame in frames:
        assert frame[:5] == b"DRACO"
        assert frame[5:7] == bytes([2, 2])  # bitstream version 2.2
        assert frame[7] == 1  # triangular mesh
        assert frame[8] == 0  # sequential connectivity: keeps vertex and face order


def test_frames_decode_to_the_same_vertices_in_the_same_order(tmp_path):
    # What the server's libdraco sees, through Debian's draco_decoder: every vertex, coincident
    # ones included, in the order of the positions given, and the triangles as given.
    rng = np.random.default_rng(3)
    num_vertices = 60
    positions = rng.normal(size=(2, num_vertices, 3)).astype(np.float32)
    positions[:, 9] = positions[:, 4]  # two vertices at one position
    triangles = np.array([rng.permutation(num_vertices)[:3] for _ in range(40)])
    triangles[:20] = np.arange(60).reshape(20, 3)  # every vertex used
    for p, frame in enumerate(encode_frames(MeshFrames(triangles, positions))):
        drc, ply = tmp_path / f"{p}.drc", tmp_path / f"{p}.ply"
        drc.write_bytes(frame)
        subprocess.run(["draco_decoder", "-i", str(drc), "-o", str(ply)], check=True,
                       capture_output=True)
        data = ply.read_bytes()
        body = data.index(b"end_header\n") + len(b"end_header\n")
        header = data[:body].decode()
        assert f"element vertex {num_vertices}\n" in header
        vertex = np.dtype([("xyz", "<f4", (3,)), ("rgb", "u1", (3,))])
        decoded = np.frombuffer(data, dtype=vertex, count=num_vertices, offset=body)
        assert np.array_equal(decoded["xyz"], positions[p])
        face = np.dtype([("n", "u1"), ("corners", "<i4", (3,))])
        faces = np.frombuffer(data, dtype=face, offset=body + num_vertices * vertex.itemsize)
        assert np.array_equal(faces["corners"], triangles)


def test_a_malformed_obj_is_refused_naming_the_file_and_line(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    (folder / "frame_1.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "frame_2.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    with pytest.raises(GallopError) as error:
        read_animation(folder)
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert error.value.message == (
        f"{folder / 'frame_2.obj'}:4: vertex index 4 outside the 3 vertices read"
    )
