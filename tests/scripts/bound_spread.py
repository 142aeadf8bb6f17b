#!/usr/bin/env python3
"""The spread of every bounded figure over several test runs, beside its bound.

Reads CTest logs (build/Testing/Temporary/LastTest.log, one per run) for the lines that
tests/support/bounds.hpp prints ("bound: NAME: VALUE UNIT (limit < LIMIT)") and prints one
row per bound: how many readings, their least and greatest, the limit, and the margin left
by the worst reading as a share of the limit's distance from zero. A bound whose worst
reading leaves little margin fails at random; the script exits 1 when a reading broke its
bound, so the table is also a check."""
import re
import sys
from collections import defaultdict

LINE = re.compile(r"^bound: (.+): (\S+) (\S*) ?\(limit ([<>]) (\S+)\)\s*$")


def main(paths):
    readings = defaultdict(list)
    limits = {}
    for path in paths:
        with open(path, errors="replace") as log:
            for line in log:
                m = LINE.match(line.strip())
                if not m:
                    continue
                name, value, unit, relation, limit = m.groups()
                readings[name].append(float(value))
                limits[name] = (relation, float(limit), unit)
    broken = 0
    print("| bound | readings | least | greatest | limit | margin of the worst |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in sorted(readings):
        values = readings[name]
        relation, limit, unit = limits[name]
        worst = max(values) if relation == "<" else min(values)
        held = worst < limit if relation == "<" else worst > limit
        broken += not held
        scale = abs(limit) if limit != 0 else 1.0
        margin = (limit - worst) / scale if relation == "<" else (worst - limit) / scale
        cell = name.replace("|", "\\|")  # a name like "|offset|" must not split the row
        print(f"| {cell} | {len(values)} | {min(values):.4g} {unit} | {max(values):.4g} {unit} | "
              f"{relation} {limit:.4g} {unit} | {margin * 100:.0f} %{'' if held else ' BROKEN'} |")
    print(f"{len(readings)} bounds, {len(paths)} logs, {broken} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: bound_spread.py LastTest.log...")
    sys.exit(main(sys.argv[1:]))
