#!/usr/bin/env python3
"""How much a real servo's position reading moves when the servo is nearly still: a referee for
the sensor noise the whole-arm validation assumes (docs/identify.md, "The readings' noise on a
real servo"). Over windows of 50 samples (stepped by 25) of every log in which the reading spans
at most 2 ticks, counts those that hold one tick throughout, change by one tick and by two.
A reading with Gaussian noise of a third of a tick before its rounding leaves a still tick in
13% of the samples or more, so 50 samples would almost never hold one.
  scripts/reading-flicker.py [RAW_DIR]   (default datasets/xl330-pendulum/raw: JSON logs with
                                          entries[].position in rad, 4096 ticks per turn)"""
import glob
import json
import math
import os
import sys

WINDOW, STEP, TICKS_PER_TURN = 50, 25, 4096


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    raw = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "datasets/xl330-pendulum/raw")
    paths = sorted(glob.glob(os.path.join(raw, "*.json")))
    if not paths:
        sys.exit(f"reading-flicker.py: {raw}: no JSON log")
    tick = 2.0 * math.pi / TICKS_PER_TURN
    counts = [0, 0, 0]
    for path in paths:
        with open(path) as f:
            entries = json.load(f)["entries"]
        ticks = [round(e["position"] / tick) for e in entries]
        for i in range(0, len(ticks) - WINDOW, STEP):
            w = ticks[i:i + WINDOW]
            span = max(w) - min(w)
            if span <= 2:
                counts[span] += 1
    total = sum(counts)
    print(f"{len(paths)} logs, {total} windows of {WINDOW} samples spanning at most 2 ticks: "
          f"{counts[0]} hold one tick, {counts[1]} change by one, {counts[2]} by two")


if __name__ == "__main__":
    main()
