"""update() with its field mask, list() views and page tokens tied to their listing."""

from __future__ import annotations

import grpc
import pytest

from gallop import Client, GallopError
from gallop.v1 import gallop_pb2

from conftest import READER_TOKEN, WRITER_TOKEN


@pytest.fixture(scope="module")
def walks(server, synth):
    """The pony and greyhound walks, tagged "walk": [pony id, greyhound id]."""
    with Client(server.address, token=WRITER_TOKEN, timeout=600) as writer:
        return [writer.ingest(synth / f"{body}-walk-syn.obj", tags=["walk"]).animation_id
                for body in ("pony", "greyhound")]


def test_update_changes_only_the_fields_it_is_given(server, walks):
    pony = walks[0]
    with Client(server.address, token=WRITER_TOKEN) as writer:
        renamed = writer.update(pony, name="pony, walking", tags=["walk", "pony", "walk"])
        assert renamed.name == "pony, walking"
        assert list(renamed.tags) == ["pony", "walk"]
        assert renamed == writer.get(pony)
        retagged = writer.update(pony, tags=["walk"])
        assert retagged.name == "pony, walking"
        assert list(retagged.tags) == ["walk"]
        cleared = writer.update(pony, tags=[])
        assert list(cleared.tags) == []
        writer.update(pony, tags=["walk"])


def test_update_errors_name_the_field_and_need_the_writer_role(server, walks):
    with Client(server.address, token=WRITER_TOKEN) as writer:
        with pytest.raises(GallopError) as error:
            writer.update(walks[0], name="")
        assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
        assert error.value.fields == ["animation.name"]
        with pytest.raises(GallopError) as error:
            writer.update(10**9, name="x")
        assert error.value.code == grpc.StatusCode.NOT_FOUND
        with pytest.raises(GallopError) as error:
            writer.update(walks[0])
        assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
    with Client(server.address, token=READER_TOKEN) as reader:
        with pytest.raises(GallopError) as error:
            reader.update(walks[0], name="x")
    assert error.value.code == grpc.StatusCode.PERMISSION_DENIED
    assert error.value.metadata["needed_role"] == "writer"


def test_full_view_lists_what_get_gives_and_basic_leaves_the_analysis_counts_zero(server, walks):
    with Client(server.address, token=READER_TOKEN) as reader:
        full = list(reader.animations(view=gallop_pb2.ANIMATION_VIEW_FULL))
        basic = list(reader.animations())
        assert [a.id for a in full] == walks
        for listed in full:
            assert listed == reader.get(listed.id)
            assert listed.summary.deformed_voxels > 0
        for listed in basic:
            assert listed.summary.deformed_voxels == 0
            assert listed.summary.frames == 16


def test_a_page_token_only_continues_the_listing_it_came_from(server, walks):
    with Client(server.address, token=READER_TOKEN) as reader:
        first = reader.list(page_size=1, required_tags=["walk"])
        assert first.next_page_token
        second = reader.list(page_size=1, page_token=first.next_page_token, required_tags=["walk"])
        assert [a.id for a in second.animations] == walks[1:]
        with pytest.raises(GallopError) as error:
            reader.list(page_size=1, page_token=first.next_page_token)
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert error.value.fields == ["page_token"]
