#!/usr/bin/env python3
"""Two fracvol binaries side by side on one scene, runs interleaved A, B, A, B... (the machine
drifts between phases lasting minutes, so only runs seconds apart compare fairly).

    python3 bench/binary_ab.py BINARY_A BINARY_B SCENE.json [RUNS] [-- EXTRA RENDER ARGS]

Prints, per binary, the median (and minimum) of the figures each run's --stats-json gives, the
whole process's wall time and its peak resident memory (GNU time's %M), and B/A of each median.
Extra arguments after -- go to both renders; for arguments to one of them only, give a wrapper
script as its binary (`exec fracvol "$@" --tile 512`). A figure missing from one binary's
stats (the keys changed between versions) is shown as '-'."""
import json, os, statistics, subprocess, sys, tempfile, time

KEYS = ["frame_seconds", "kernel_seconds", "skip_setup_seconds", "produce_seconds", "lattice_seconds",
        "gradient_seconds", "brick_seconds", "setup_seconds", "seconds_total"]


def run(binary, scene, extra, work):
    stats, out = os.path.join(work, "s.json"), os.path.join(work, "a.png")
    t0 = time.monotonic()
    p = subprocess.run(["/usr/bin/time", "-f", "%M", binary, "render", scene, "-q", "-o", out,
                        "--stats-json", stats] + extra, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.exit(f"{binary} failed ({p.returncode}): {p.stderr}")
    figures = json.load(open(stats))
    row = {k: figures[k] for k in KEYS if k in figures}
    row["wall"] = wall
    row["peak_mib"] = int(p.stderr.strip().splitlines()[-1]) / 1024.0
    return row


def main():
    args = sys.argv[1:]
    extra = []
    if "--" in args:
        extra = args[args.index("--") + 1:]
        args = args[:args.index("--")]
    a, b, scene = args[:3]
    runs = int(args[3]) if len(args) > 3 else 5
    rows = {a: [], b: []}
    with tempfile.TemporaryDirectory() as work:
        for binary in (a, b):  # warm the kernel caches first, not counted
            run(binary, scene, extra, work)
        for _ in range(runs):
            for binary in (a, b):
                rows[binary].append(run(binary, scene, extra, work))
    keys = KEYS + ["wall", "peak_mib"]
    med = {x: {k: statistics.median([r[k] for r in rows[x]]) for k in keys if k in rows[x][0]} for x in rows}
    low = {x: {k: min(r[k] for r in rows[x]) for k in keys if k in rows[x][0]} for x in rows}
    print(f"scene {scene}, {runs} runs each, interleaved; extra args {extra}")
    print(f"{'figure':18} {'A median':>10} {'A min':>10} {'B median':>10} {'B min':>10} {'B/A':>7}")
    for k in keys:
        fa, fb = med[a].get(k), med[b].get(k)
        cell = lambda v: f"{v:10.3f}" if v is not None else f"{'-':>10}"
        ratio = f"{fb / fa:7.3f}" if fa and fb else f"{'-':>7}"
        print(f"{k:18} {cell(fa)} {cell(low[a].get(k))} {cell(fb)} {cell(low[b].get(k))} {ratio}")


if __name__ == "__main__":
    main()
