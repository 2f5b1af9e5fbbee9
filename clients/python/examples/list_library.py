#!/usr/bin/python3
"""Pages through the stored library, one ListAnimations page at a time.

    list_library.py --page-size 50 --tag horse
"""

import argparse
import sys

from gallop import Client, GallopError


def main() -> int:
    parser = argparse.ArgumentParser(description="List the animations gallopd stores")
    parser.add_argument("--server")
    parser.add_argument("--page-size", type=int, default=100)
    parser.add_argument("--tag", action="append", default=[], help="animations must carry it")
    args = parser.parse_args()
    try:
        with Client(args.server) as client:
            token, page_number = "", 0
            while True:
                page = client.list(args.page_size, token, args.tag)
                page_number += 1
                for animation in page.animations:
                    print(f"{animation.id:6d}  {animation.name:30s}  "
                          f"{animation.summary.frames:5d} frames  {','.join(animation.tags)}")
                token = page.next_page_token
                if not token:
                    break
            print(f"{page.total_count} stored in total, {page_number} page(s)")
    except GallopError as e:
        print(f"list: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
