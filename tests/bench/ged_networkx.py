#!/usr/bin/env python3
"""Compares Gallop's graph edit distance with networkx on pairs dumped by ged_bench.

    ged_bench --dump-pairs=pairs.txt [--matrix]     # key-frame graphs with --matrix
    ged_networkx.py pairs.txt [--sample 40] [--timeout 2] [--seed 1] [--verbose]

For each sampled pair it runs networkx.graph_edit_distance (exact A*, stopped after --timeout
seconds) and networkx.optimize_graph_edit_distance (successive upper bounds, interrupted after
--timeout seconds), with the same unit costs as Gallop's default (node and edge insertion and
deletion 1, substitution 0, kinds ignored). It prints the time per pair, the ratio to Gallop's
time per call (measured by ged_bench), and whether the distances agree: a networkx result that
finished within the timeout is optimal, so it must equal Gallop's exact distance, and never be
above Gallop's beam distance. Exits 1 on a disagreement.

networkx's edit distance needs numpy and scipy (Debian: python3-networkx python3-numpy
python3-scipy; unpacked copies on PYTHONPATH and LD_LIBRARY_PATH do as well).
"""

import argparse
import random
import signal
import statistics
import sys
import time

import networkx as nx

try:
    import numpy  # noqa: F401  (networkx.graph_edit_distance imports it lazily)
    import scipy.optimize  # noqa: F401
except ImportError as error:
    sys.exit(f"ged_networkx.py: networkx's graph edit distance needs numpy and scipy: {error}")


def read_pairs(path):
    """Returns [(index, distance, mode, exact, seconds, G1, G2)] from a ged_bench dump."""
    pairs = []
    with open(path) as f:
        lines = [line.split() for line in f if line.strip() and not line.startswith("#")]
    k = 0
    while k < len(lines):
        head = lines[k]
        if head[0] != "pair":
            raise ValueError(f"{path}: expected 'pair' at record {len(pairs)}, got {head[0]!r}")
        graphs = [parse_graph(lines[k + 1]), parse_graph(lines[k + 2])]
        pairs.append((int(head[1]), float(head[2]), head[3], head[4] == "1", float(head[5]),
                      graphs[0], graphs[1]))
        k += 3
    return pairs


def parse_graph(tokens):
    if tokens[0] != "graph":
        raise ValueError(f"expected 'graph', got {tokens[0]!r}")
    n, kinds, m = int(tokens[1]), tokens[2], int(tokens[3])
    g = nx.Graph()
    for v in range(n):
        g.add_node(v, kind=kinds[v] if kinds != "-" else "r")
    ends = list(map(int, tokens[4:4 + 2 * m]))
    g.add_edges_from(zip(ends[0::2], ends[1::2]))
    return g


class Interrupted(Exception):
    pass


def _alarm(signum, frame):
    raise Interrupted()


def optimize_with_timeout(g1, g2, timeout):
    """Best value of optimize_graph_edit_distance within `timeout` s, its time, and whether the
    generator ran to its end (then the value is proven optimal)."""
    best, finished = None, False
    start = time.perf_counter()
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        for value in nx.optimize_graph_edit_distance(g1, g2):
            best = value
        finished = True
    except Interrupted:
        pass
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return best, time.perf_counter() - start, finished


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pairs", help="file written by ged_bench --dump-pairs")
    parser.add_argument("--sample", type=int, default=40, help="pairs to run (default 40)")
    parser.add_argument("--timeout", type=float, default=2.0,
                        help="seconds per networkx call (default 2)")
    parser.add_argument("--seed", type=int, default=1, help="sampling seed (default 1)")
    parser.add_argument("--verbose", action="store_true", help="one line per pair")
    args = parser.parse_args()

    pairs = read_pairs(args.pairs)
    rng = random.Random(args.seed)
    sample = sorted(rng.sample(pairs, min(args.sample, len(pairs))), key=lambda p: p[0])
    print(f"{len(sample)} of {len(pairs)} pairs from {args.pairs}, timeout {args.timeout} s, "
          f"networkx {nx.__version__}")

    rows = []
    for index, ours, mode, ours_exact, our_seconds, g1, g2 in sample:
        start = time.perf_counter()
        ged = nx.graph_edit_distance(g1, g2, timeout=args.timeout)
        ged_seconds = time.perf_counter() - start
        ged_done = ged_seconds < args.timeout * 0.98 and ged is not None
        opt, opt_seconds, opt_done = optimize_with_timeout(g1, g2, args.timeout)
        if ged_done:
            agree = bool(ged == ours) if ours_exact else bool(ged <= ours)
        else:
            agree = None  # networkx did not prove anything
        rows.append(dict(index=index, n1=g1.number_of_nodes(), n2=g2.number_of_nodes(),
                         ours=ours, mode=mode, ours_exact=ours_exact, our_s=our_seconds,
                         ged=ged, ged_s=ged_seconds, ged_done=ged_done, opt=opt,
                         opt_s=opt_seconds, opt_done=opt_done, agree=agree))
        if args.verbose:
            r = rows[-1]
            print(f"  pair {index:4d} ({r['n1']:2d},{r['n2']:2d} nodes): ours {ours:g} ({mode}, "
                  f"{our_seconds * 1e6:.1f} us)  nx ged {ged} in {ged_seconds:.4f} s"
                  f"{'' if ged_done else ' (timeout)'}  nx optimize {opt} in {opt_seconds:.4f} s"
                  f"{'' if opt_done else ' (timeout)'}  agree {agree}")
            sys.stdout.flush()

    done = [r for r in rows if r["ged_done"]]
    print(f"networkx graph_edit_distance finished within the timeout: {len(done)} / {len(rows)}")
    if done:
        ratios = [r["ged_s"] / r["our_s"] for r in done]
        print(f"  time per pair: networkx mean {statistics.mean(r['ged_s'] for r in done):.4g} s, "
              f"median {statistics.median(r['ged_s'] for r in done):.4g} s; ours mean "
              f"{statistics.mean(r['our_s'] for r in done) * 1e6:.3g} us, median "
              f"{statistics.median(r['our_s'] for r in done) * 1e6:.3g} us")
        print(f"  networkx / ours: median {statistics.median(ratios):.3g}x, "
              f"min {min(ratios):.3g}x, max {max(ratios):.3g}x")
    optimal = [r for r in rows if r["opt_done"]]
    print(f"networkx optimize_graph_edit_distance ran to completion: {len(optimal)} / {len(rows)}"
          + (f", mean {statistics.mean(r['opt_s'] for r in optimal):.4g} s" if optimal else ""))
    bounded = [r for r in rows if r["opt"] is not None]
    below = [r for r in bounded if r["opt"] < r["ours"]]
    print(f"  its best value within the timeout below ours: {len(below)} / {len(bounded)}")
    agreed = [r for r in rows if r["agree"] is True]
    disagreed = [r for r in rows if r["agree"] is False]
    print(f"agreement with proven networkx distances: {len(agreed)} agree, "
          f"{len(disagreed)} disagree, {len(rows) - len(agreed) - len(disagreed)} unproven")
    for r in disagreed:
        print(f"  DISAGREE pair {r['index']}: ours {r['ours']} ({r['mode']}), networkx {r['ged']}")
    for r in below:
        if r["ours_exact"]:
            print(f"  BELOW EXACT pair {r['index']}: ours {r['ours']}, networkx optimize {r['opt']}")
    return 1 if disagreed or any(r["ours_exact"] for r in below) else 0


if __name__ == "__main__":
    sys.exit(main())
