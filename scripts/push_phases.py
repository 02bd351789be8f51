#!/usr/bin/env python3
"""Pushes the idle character at several instants of its loop and counts what it survives.

The idle clip sways, so one push lands on a different stance a quarter second later, and the
simulations are chaotic: a push the character survives at t = 2 s may throw it at 2.25 s. A
change to the controller is better judged on the same pushes at several instants than on the
one `puppetry scenario sweep` makes at 2 s. This runs that sweep once per instant (`--at`),
each run lasting the same time after its push, and prints per direction and force one mark
per instant (F fell, X health reset, a number: the seconds until the joints were back, `-`
stood without them back), then the totals: pushes, stood, and the joints back within 1 s
(issue 6's bar), within 2 s and at all. Run from the repository root after a release build:

    cargo build --release -p puppetry
    python3 scripts/push_phases.py [--forces 100:300:25] [--instants 8] [--after 4] [--threads 2]
"""

import argparse
import json
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="target/release/puppetry", help="the puppetry binary")
    ap.add_argument("--forces", default="100:300:25", help="as `scenario sweep --forces`")
    ap.add_argument("--duration", default="0.2", help="each push, s")
    ap.add_argument("--instants", type=int, default=8, help="pushes at 2 s and every --every s after")
    ap.add_argument("--every", type=float, default=0.25, help="between instants, s")
    ap.add_argument("--after", type=float, default=4.0, help="each run lasts this long after its push, s")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--json", action="store_true", help="print the totals as one JSON object")
    args = ap.parse_args()
    if args.instants < 1 or args.after < 1.0:
        sys.exit("--instants must be at least 1 and --after at least 1 s")

    instants = [2.0 + k * args.every for k in range(args.instants)]
    rows = {}  # (direction, force) -> marks, one per instant
    totals = {"pushes": 0, "stood": 0, "back_within_1s": 0, "back_within_2s": 0, "back": 0}
    for at in instants:
        cmd = [args.bin, "scenario", "sweep", "--forces", args.forces, "--duration", args.duration,
               "--threads", args.threads, "--at", f"{at:g}", "--seconds", f"{at + args.after:g}",
               "--json"]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"{' '.join(cmd)}: {out.stderr.strip()}")
        for c in json.loads(out.stdout)["cells"]:
            stood = not c["fell"] and c["health_resets"] == 0
            r = c["recovery_s"]
            if c["fell"]:
                mark = "F"
            elif c["health_resets"]:
                mark = "X"
            else:
                mark = "-" if r is None else f"{r:.2f}"
            rows.setdefault((c["direction"], c["force_n"]), []).append(mark)
            totals["pushes"] += 1
            totals["stood"] += stood
            if stood and r is not None:
                totals["back_within_1s"] += r <= 1.0
                totals["back_within_2s"] += r <= 2.0
                totals["back"] += 1
    if args.json:
        print(json.dumps(totals))
        return
    print(f"{'':6} {'N':>5}  " + " ".join(f"{at:>5g}" for at in instants))
    for (d, f), marks in rows.items():
        print(f"{d:6} {f:5g}  " + " ".join(f"{m:>5}" for m in marks))
    print(", ".join(f"{k.replace('_', ' ')} {v}" for k, v in totals.items()))


if __name__ == "__main__":
    main()
