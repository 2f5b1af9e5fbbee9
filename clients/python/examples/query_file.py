#!/usr/bin/python3
"""Ranks the stored animations by how much they move like an animation file (uploaded for the
query, not stored), and prints the matched frames of each result.

    query_file.py syn/horse-gallop-syn.obj --top 5 --tag gallop
"""

import argparse
import sys

from gallop import Client, GallopError


def main() -> int:
    parser = argparse.ArgumentParser(description="Query gallopd with an animation file")
    parser.add_argument("path", help="folder of .obj or .drc frames, or an .obj/.pc2 pair")
    parser.add_argument("--server")
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--tag", action="append", default=[], help="results must carry it")
    args = parser.parse_args()
    try:
        with Client(args.server) as client:
            response = client.query(args.path, top_k=args.top, required_tags=args.tag)
    except GallopError as e:
        print(f"{args.path}: {e}", file=sys.stderr)
        return 1
    print(f"{response.candidates} candidates, model {response.model_version}")
    for rank, result in enumerate(response.results, start=1):
        span = ""
        if result.HasField("query_span"):
            q, t = result.query_span, result.target_span
            span = f"query frames {q.first}-{q.last} ~ frames {t.first}-{t.last}"
        print(f"{rank:3d}  {result.score:.3f}  rho {result.rho:.3f}  {result.animation_id:6d}  "
              f"{result.name:30s}  {span}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
