#!/usr/bin/env python3
"""Summarise rigdecode's JSON lines: frame counts by message, and min/mean/max of each numeric
field (vectors per component). Standard library only.

usage: summarize_frames.py [--title T] FRAMES.jsonl SUMMARY.json
"""
import argparse
import json
import math
import sys
from collections import defaultdict


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 epilog="Exit status: 0 ok (a degraded run too), 1 failure, 2 usage or bad input.")
    ap.add_argument("frames")
    ap.add_argument("summary")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    try:
        summary = json.load(open(a.summary))
    except (OSError, ValueError) as e:
        print(f"summarize_frames.py: {a.summary}: {e}", file=sys.stderr)
        return 2  # bad input (util/exit_codes.hpp)
    kinds = defaultdict(int)
    stats = defaultdict(lambda: [math.inf, -math.inf, 0.0, 0])
    with open(a.frames) as f:
        for line in f:
            obj = json.loads(line)
            kinds[obj.get("message") or obj.get("type") or "frame"] += 1
            for k, v in obj.items():
                vals = v if isinstance(v, list) else [v]
                for i, x in enumerate(vals):
                    if isinstance(x, bool) or not isinstance(x, (int, float)):
                        continue
                    key = f"{k}[{i}]" if isinstance(v, list) else k
                    s = stats[key]
                    s[0], s[1] = min(s[0], x), max(s[1], x)
                    s[2] += x
                    s[3] += 1
    print(f"== {a.title}")
    keys = ("frames", "checksum_errors", "length_errors", "resync_bytes")
    print("   " + ", ".join(f"{k} {summary[k]}" for k in keys if k in summary))
    print("   messages: " + ", ".join(f"{k} x{n}" for k, n in sorted(kinds.items())))
    for k, (lo, hi, tot, n) in sorted(stats.items()):
        if k in ("mid", "recv_ns"):
            continue
        print(f"   {k:28s} min {lo:<14.6g} mean {tot / n:<14.6g} max {hi:<14.6g} (n={n})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
