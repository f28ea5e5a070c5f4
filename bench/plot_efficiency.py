#!/usr/bin/env python3
"""Plot `fracvol simulate --csv` output: efficiency and hop-bytes against the node count.

    fracvol simulate --csv > runs.csv
    python3 bench/plot_efficiency.py runs.csv -o bench/figures/efficiency.png
    fracvol simulate examples/boundary_zoom.json --csv | python3 bench/plot_efficiency.py -o zoom.png

One line per (topology, schedule): colour = topology, line style = schedule. The left panel is
efficiency (sum of the nodes' work / (nodes x makespan), 1 = every node busy all the time), the
right one the hop-bytes (bytes x links crossed, summed over all messages) on a log scale.
"""
import argparse
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NEEDED = ("nodes", "topology", "schedule", "efficiency", "hop_bytes")
STYLES = {"dynamic": "-", "static": "--", "interleaved": ":"}
MARKERS = {"dynamic": "o", "static": "s", "interleaved": "^"}


def read_runs(stream):
    reader = csv.DictReader(stream)
    missing = [c for c in NEEDED if c not in (reader.fieldnames or [])]
    if missing:
        sys.exit(f"plot_efficiency: the CSV lacks the column(s) {', '.join(missing)}; "
                 "expected `fracvol simulate --csv` output")
    series = defaultdict(list)
    for row in reader:
        # the tiles' own efficiency (the schedule's part; the start is a fixed split), when present
        tile = float(row["tile_efficiency"]) if row.get("tile_efficiency") else float("nan")
        series[(row["topology"], row["schedule"])].append(
            (int(row["nodes"]), float(row["efficiency"]), int(row["hop_bytes"]), tile))
    if not series:
        sys.exit("plot_efficiency: no rows to plot")
    return {k: sorted(v) for k, v in series.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="?", help="fracvol simulate --csv output (default: stdin)")
    ap.add_argument("-o", "--output", default="efficiency.png", help="PNG to write (default: %(default)s)")
    ap.add_argument("--title", help="figure title (default: the CSV file name)")
    args = ap.parse_args()
    if args.csv:
        with open(args.csv, newline="") as f:
            series = read_runs(f)
    else:
        series = read_runs(sys.stdin)

    topologies = sorted({t for t, _ in series})
    colours = {t: plt.get_cmap("tab10")(i % 10) for i, t in enumerate(topologies)}
    fig, (eff, tile_eff, hops) = plt.subplots(1, 3, figsize=(14, 4), dpi=90)
    for (topo, sched), points in sorted(series.items()):
        n = [p[0] for p in points]
        style = dict(color=colours[topo], linestyle=STYLES.get(sched, "-."), marker=MARKERS.get(sched, "x"),
                     markersize=4, label=f"{topo} {sched}")
        eff.plot(n, [p[1] for p in points], **style)
        tile_eff.plot(n, [p[3] for p in points], **style)
        hops.plot(n, [p[2] for p in points], **style)
    ticks = sorted({p[0] for pts in series.values() for p in pts})
    for ax in (eff, tile_eff, hops):
        ax.set_xlabel("nodes N")
        ax.set_xscale("log", base=2)
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.grid(True, alpha=0.3)
    eff.set_ylabel("efficiency, whole run (simulated)")
    eff.set_ylim(0, 1.05)
    tile_eff.set_ylabel("efficiency of the tiles (simulated)")
    tile_eff.set_ylim(0, 1.05)
    hops.set_ylabel("hop-bytes (all messages)")
    hops.set_yscale("log")
    eff.legend(fontsize=7, ncol=2)
    fig.suptitle(args.title or (args.csv or "fracvol simulate"), fontsize=10)
    fig.tight_layout()
    fig.savefig(args.output)
    print(f"plot_efficiency: wrote {args.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
