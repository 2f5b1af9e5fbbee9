"""The example scripts run against a real server and print what their docstrings promise."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from conftest import ADMIN_TOKEN

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(server, script, *args):
    env = dict(os.environ, GALLOP_SERVER=server.address, GALLOP_TOKEN=ADMIN_TOKEN)
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_examples_ingest_a_folder_query_by_file_and_page_through_the_library(server, synth):
    first = _run(server, "ingest_folder.py", synth, "--tag", "synthetic")
    assert first.returncode == 0, first.stderr
    assert first.stdout.count(" stored ") == 6
    again = _run(server, "ingest_folder.py", synth)
    assert again.returncode == 0, again.stderr
    assert again.stdout.count("already stored") == 6

    query = _run(server, "query_file.py", synth / "pony-jump-syn.obj", "--top", "2")
    assert query.returncode == 0, query.stderr
    lines = query.stdout.splitlines()
    assert len(lines) == 3 and "pony-jump-syn" in lines[1]

    listing = _run(server, "list_library.py", "--page-size", "4", "--tag", "synthetic")
    assert listing.returncode == 0, listing.stderr
    assert listing.stdout.splitlines()[-1].endswith("2 page(s)")
