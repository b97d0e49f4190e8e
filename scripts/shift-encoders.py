#!/usr/bin/env python3
"""A log as a miscalibrated arm would have recorded it: each named joint's readings (q.<joint>)
and goals (q_cmd.<joint>) moved by a whole number of encoder ticks, which is exactly what the
encoders of an arm whose zero is that many ticks off read (the firmware works in the same
ticks). docs/identify.md, "Calibration offsets", fits such logs with and without --fit-offsets.

    scripts/shift-encoders.py IN.csv OUT.csv JOINT:TICKS [JOINT:TICKS ...] [--ticks-per-turn N]

The tick is 2π/4096 rad (X-series servos) unless --ticks-per-turn says otherwise. The output
is written atomically (a temporary file renamed).
"""
import math
import os
import sys
import tempfile


def main(argv):
    args = list(argv[1:])
    ticks_per_turn = 4096
    if '--ticks-per-turn' in args:
        i = args.index('--ticks-per-turn')
        try:
            ticks_per_turn = int(args[i + 1])
        except (IndexError, ValueError):
            sys.exit('shift-encoders.py: --ticks-per-turn N with N a whole number')
        del args[i:i + 2]
    if len(args) < 3:
        sys.exit('usage: shift-encoders.py IN.csv OUT.csv JOINT:TICKS [JOINT:TICKS ...] '
                 '[--ticks-per-turn N]')
    src, dst = args[0], args[1]
    tick = 2.0 * math.pi / ticks_per_turn
    shift = {}
    for item in args[2:]:
        name, _, count = item.partition(':')
        try:
            shift[name] = int(count) * tick
        except ValueError:
            sys.exit(f"shift-encoders.py: '{item}': expected JOINT:TICKS, TICKS a whole number")
    lines = open(src, encoding='utf-8').read().splitlines()
    out, header = [], None
    for number, line in enumerate(lines, 1):
        if line.startswith('#') or not line.strip():
            out.append(line)
            continue
        fields = line.split(',')
        if header is None:
            header = fields
            for name in shift:
                for column in ('q_cmd.' + name, 'q.' + name):
                    if column not in header:
                        sys.exit(f'{src}: no column {column} (joints: '
                                 + ', '.join(h[2:] for h in header if h.startswith('q.')) + ')')
            out.append(line)
            continue
        for i, column in enumerate(header):
            for name, delta in shift.items():
                if column in ('q_cmd.' + name, 'q.' + name):
                    try:
                        fields[i] = repr(float(fields[i]) + delta)
                    except (ValueError, IndexError):
                        sys.exit(f'{src}:{number}: {column}: not a number')
        out.append(','.join(fields))
    folder = os.path.dirname(os.path.abspath(dst))
    with tempfile.NamedTemporaryFile('w', dir=folder, delete=False, encoding='utf-8') as f:
        f.write('\n'.join(out) + '\n')
    os.replace(f.name, dst)


if __name__ == '__main__':
    main(sys.argv)
