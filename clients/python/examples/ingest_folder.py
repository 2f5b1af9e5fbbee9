#!/usr/bin/python3
"""Uploads every animation of a folder to gallopd: each NAME.obj with a NAME.pc2 beside it, and
each subfolder of per-frame .obj or .drc files. Re-running it stores nothing twice.

    ingest_folder.py syn --tag synthetic          # after: gallop synth --out syn

Server and token: --server/$GALLOP_SERVER (default 127.0.0.1:50051), $GALLOP_TOKEN.
"""

import argparse
import sys
from pathlib import Path

from gallop import Client, GallopError


def animations_in(folder: Path):
    for entry in sorted(folder.iterdir()):
        if entry.is_dir():
            yield entry
        elif entry.suffix.lower() == ".obj" and entry.with_suffix(".pc2").exists():
            yield entry


def main() -> int:
    parser = argparse.ArgumentParser(description="Upload every animation of a folder")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--server")
    parser.add_argument("--tag", action="append", default=[], help="tag of every upload")
    parser.add_argument("--frame-rate", type=float, default=30.0)
    args = parser.parse_args()
    failed = 0
    with Client(args.server) as client:
        for path in animations_in(args.folder):
            try:
                stored = client.ingest(path, tags=args.tag, frame_rate=args.frame_rate)
            except GallopError as e:
                print(f"{path}: {e}", file=sys.stderr)
                failed += 1
                continue
            state = "already stored" if stored.already_existed else "stored"
            print(f"{stored.animation_id:6d}  {state:14s}  {stored.summary.frames:4d} frames  "
                  f"{stored.summary.key_frames:3d} key frames  {path}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
