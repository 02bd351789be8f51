#!/usr/bin/env python3
"""Plots a `puppetry track --trace` CSV as the seed's slide-23 figure: the horizontal centre of
mass normalised from one foot to the other (s: 0 over the left foot, 1 over the right), the
estimate from the mocap against the simulation, over time; below it the support margin and
the assist force.

Usage:
    puppetry track CLIP --mode full --balance virtual [--assist both] --trace trace.csv
    python3 scripts/plot_com_trace.py trace.csv com.png

Needs matplotlib (`pip install matplotlib`). The PNG is an output: keep it out of git.
"""
import csv
import sys


def column(rows, name):
    out = []
    for r in rows:
        v = r[name]
        out.append(float(v) if v != "" else float("nan"))
    return out


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = sys.argv[1], sys.argv[2]
    if src == dst:
        print("error: the PNG would overwrite the trace", file=sys.stderr)
        return 2
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("error: matplotlib is needed (pip install matplotlib)", file=sys.stderr)
        return 2
    try:
        with open(src, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"error: {src}: {e}", file=sys.stderr)
        return 2
    needed = {"t_s", "com_s_mocap", "com_s_sim", "support_margin_m", "assist_n"}
    if not rows or not needed <= set(rows[0]):
        print(f"error: {src}: not a puppetry trace (expected columns {sorted(needed)})",
              file=sys.stderr)
        return 2
    t = column(rows, "t_s")
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    ax.plot(t, column(rows, "com_s_mocap"), label="estimate (mocap)", color="tab:blue")
    ax.plot(t, column(rows, "com_s_sim"), label="simulation", color="tab:orange")
    ax.set_ylabel("COM from left foot (0) to right foot (1)")
    ax.set_ylim(-0.5, 1.5)
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.axhline(1.0, color="grey", lw=0.5)
    ax.legend(loc="upper right")
    ax.set_title(f"Normalised horizontal COM, {src}")
    ax2.plot(t, [100.0 * m for m in column(rows, "support_margin_m")],
             label="support margin (cm)", color="tab:green")
    ax2.plot(t, column(rows, "assist_n"), label="assist force (N)", color="tab:red", lw=0.8)
    ax2.set_xlabel("time (s)")
    ax2.set_ylim(-50, 200)
    ax2.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(dst, dpi=100)
    print(f"wrote {dst} ({len(rows)} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
