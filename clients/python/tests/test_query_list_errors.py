"""Queries by file and by id, paging through the library, and failed calls as GallopError
with the status code and the reason the server attaches."""

from __future__ import annotations

import grpc
import pytest

from gallop import Client, GallopError, read_animation
from gallop.v1 import gallop_pb2

from conftest import ADMIN_TOKEN, READER_TOKEN, WRITER_TOKEN

NAMES = [
    "pony-walk-syn",
    "pony-gallop-syn",
    "pony-jump-syn",
    "greyhound-walk-syn",
    "greyhound-gallop-syn",
    "greyhound-jump-syn",
]


@pytest.fixture(scope="module")
def library(server, synth):
    """The six synthetic animations, ingested in NAMES order: name -> id."""
    with Client(server.address, token=WRITER_TOKEN, timeout=600) as writer:
        return {name: writer.ingest(synth / f"{name}.obj", tags=[name.split("-")[1]]).animation_id
                for name in NAMES}


def test_query_by_file_ranks_the_same_stored_animation_first(server, library, synth):
    with Client(server.address, token=READER_TOKEN, timeout=600) as reader:
        response = reader.query(synth / "greyhound-gallop-syn.obj", top_k=3)
    assert response.target_summary.frames == 16
    assert response.results[0].animation_id == library["greyhound-gallop-syn"]
    assert response.results[0].rho == pytest.approx(1.0)
    assert len(response.results) == 3


def test_query_by_id_excluding_the_target_and_filtered_by_tag(server, library):
    with Client(server.address, token=READER_TOKEN, timeout=600) as reader:
        response = reader.query(
            library["pony-gallop-syn"], top_k=10, exclude_target=True, required_tags=["gallop"]
        )
    ids = [r.animation_id for r in response.results]
    assert ids == [library["greyhound-gallop-syn"]]
    assert response.candidates == 1  # the gallops, less the target


def test_list_pages_through_the_library_with_page_tokens(server, library):
    with Client(server.address, token=READER_TOKEN) as reader:
        seen, token, pages = [], "", 0
        while True:
            page = reader.list(page_size=4, page_token=token)
            assert len(page.animations) <= 4
            assert page.total_count == len(library)
            seen += [a.id for a in page.animations]
            pages += 1
            token = page.next_page_token
            if not token:
                break
        assert pages == 2
        assert seen == sorted(library.values())
        assert [a.id for a in reader.animations(page_size=1)] == seen
        walks = [a.name for a in reader.animations(page_size=1, required_tags=["walk"])]
    assert walks == ["pony-walk-syn", "greyhound-walk-syn"]


def test_a_page_token_the_server_did_not_issue_is_invalid_argument(server, library):
    with Client(server.address, token=READER_TOKEN) as reader:
        with pytest.raises(GallopError) as error:
            reader.list(page_token="not-a-token")
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT


def test_an_unknown_token_is_unauthenticated_with_reason_invalid_credentials(server):
    with Client(server.address, token="not-a-known-token-0000") as stranger:
        with pytest.raises(GallopError) as error:
            stranger.list()
    assert error.value.code == grpc.StatusCode.UNAUTHENTICATED
    assert error.value.reason == "INVALID_CREDENTIALS"


def test_a_reader_may_not_ingest_permission_denied_naming_the_role(server, synth):
    with Client(server.address, token=READER_TOKEN) as reader:
        with pytest.raises(GallopError) as error:
            reader.ingest(synth / "pony-walk-syn.obj")
    assert error.value.code == grpc.StatusCode.PERMISSION_DENIED
    assert error.value.reason == "ROLE_TOO_LOW"
    assert error.value.metadata["needed_role"] == "writer"


def test_an_unknown_id_is_not_found(server, library):
    with Client(server.address, token=READER_TOKEN) as reader:
        with pytest.raises(GallopError) as error:
            reader.get(10**9)
    assert error.value.code == grpc.StatusCode.NOT_FOUND
    assert error.value.reason is None  # NOT_FOUND carries no details
    assert error.value.request_id  # the id of the server's log line
    with Client(server.address, token=READER_TOKEN) as reader:
        with pytest.raises(GallopError) as error:
            reader.query(10**9)
    assert error.value.code == grpc.StatusCode.NOT_FOUND


def test_undecodable_frames_are_invalid_argument_naming_the_frame(server):
    with Client(server.address, token=WRITER_TOKEN) as writer:
        with pytest.raises(GallopError) as error:
            writer.ingest([b"not draco", b"not draco either"], name="junk")
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "frame 0" in error.value.message


def test_a_zero_frame_rate_is_invalid_field_header_frame_rate(server, synth):
    with Client(server.address, token=WRITER_TOKEN) as writer:
        with pytest.raises(GallopError) as error:
            writer.ingest(synth / "pony-walk-syn.obj", frame_rate=0)
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert error.value.reason == "INVALID_FIELD"
    assert error.value.fields == ["header.frame_rate"]


def test_a_missing_path_fails_before_anything_is_sent(server, tmp_path):
    with Client(server.address, token=WRITER_TOKEN) as writer:
        with pytest.raises(GallopError) as error:
            writer.ingest(tmp_path / "absent.obj")
    assert error.value.code == grpc.StatusCode.NOT_FOUND
    assert "absent.obj" in error.value.message


def test_delete_removes_the_animation(server, synth):
    with Client(server.address, token=ADMIN_TOKEN, timeout=600) as admin:
        walk = read_animation(synth / "pony-walk-syn.obj")
        walk.positions = walk.positions * 2  # other frames than the library's pony walk
        doomed = admin.ingest(walk, name="doomed", tags=["doomed"])
        assert not doomed.already_existed
        admin.delete(doomed.animation_id)
        with pytest.raises(GallopError) as error:
            admin.get(doomed.animation_id)
        assert error.value.code == grpc.StatusCode.NOT_FOUND
        model = admin.model()
    assert model.version >= 1
    assert gallop_pb2.Aligner.Name(gallop_pb2.ALIGNER_DTW) == "ALIGNER_DTW"
