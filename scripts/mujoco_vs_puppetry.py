#!/usr/bin/env python3
"""MuJoCo and Puppetry on the same character, in the same run.

Speed (default): exports the default character with `puppetry export-mjcf` (ground plane,
contact, the same dt, a position servo per joint DoF at the tracking gains k = k'·I, the servo
damping as MuJoCo joint damping, which its Euler integrator treats implicitly as Puppetry
does), then, ROUNDS times in turn, runs `puppetry bench --json --characters 1 --threads 1`
(full mode, balance, contact: the full controller stack) and steps the MuJoCo model for the same
simulated time with its servos holding the initial pose (ctrl = 0), one thread,
`mj_step(model, data, nstep)` so no Python runs between steps. Prints both steps/s per round,
the ratio per round and the medians.

Stable PD (--stable-pd-demo): exports with --stiffness K (default 2e6 s^-2, a 225 Hz servo,
omega*dt = 5.9) at dt = 1/240 s, steps MuJoCo's default Euler integrator until it reports a
bad acceleration, a non-finite state or a joint speed above 100 rad/s, and runs
`puppetry track --mode full --balance virtual --stable-pd` on the idle clip at the same dt and
stiffness (and, for contrast, the same without --stable-pd). Prints each outcome.

Usage:
  python3 scripts/mujoco_vs_puppetry.py [--puppetry PATH] [--seconds S] [--dt DT] [--rounds R]
  python3 scripts/mujoco_vs_puppetry.py --stable-pd-demo [--stiffness K] [--puppetry PATH]

PATH defaults to target/release/puppetry of this repository (build it first:
`cargo build --release -p puppetry`). Needs `pip install mujoco`.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
IDLE = os.path.join(ROOT, "assets", "idle.bvh")
# A joint speed above this is an explosion, rad/s (the idle character moves at well under 10).
EXPLODED_QVEL = 100.0


def puppetry(exe, *args):
    out = subprocess.run([exe, *args], capture_output=True, text=True)
    return out.returncode, out.stdout, out.stderr.strip()


def export(exe, path, dt, stiffness=None):
    args = ["export-mjcf", "-o", path, "--dt", repr(dt)]
    if stiffness is not None:
        args += ["--stiffness", repr(stiffness)]
    rc, _, err = puppetry(exe, *args)
    if rc != 0:
        sys.exit(f"puppetry export-mjcf failed: {err}")


def mujoco_rate(model, steps):
    """Steps/s of mj_step on a fresh state, and the contacts and pelvis height at the end."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    wall = time.perf_counter() - start
    return steps / wall, data.ncon, data.qpos[2]


def speed(args):
    with tempfile.TemporaryDirectory() as tmp:
        xml = os.path.join(tmp, "character.xml")
        export(args.puppetry, xml, args.dt)
        model = mujoco.MjModel.from_xml_path(xml)
        steps = int(round(args.seconds / args.dt))
        print(f"character: {model.nbody - 1} bodies, nv = {model.nv}, {model.nu} servos; "
              f"dt = {model.opt.timestep} s, {steps} steps a round, MuJoCo {mujoco.__version__}")
        rows = []
        for r in range(args.rounds):
            rc, out, err = puppetry(args.puppetry, "bench", "--json", "--characters", "1",
                                    "--threads", "1", "--seconds", repr(args.seconds),
                                    "--dt", repr(args.dt))
            if rc != 0:
                sys.exit(f"puppetry bench failed: {err}")
            p = json.loads(out)["steps_per_s"]
            m, ncon, z = mujoco_rate(model, steps)
            rows.append((p, m))
            print(f"round {r + 1}: Puppetry {p:9.0f} steps/s (full stack)   MuJoCo {m:9.0f} "
                  f"steps/s ({ncon} contacts, pelvis at {z:.2f} m at the end)   "
                  f"ratio {p / m:.2f}")
        pm = statistics.median(p for p, _ in rows)
        mm = statistics.median(m for _, m in rows)
        ratios = [p / m for p, m in rows]
        print(f"median: Puppetry {pm:.0f} steps/s, MuJoCo {mm:.0f} steps/s, "
              f"ratio {statistics.median(ratios):.2f} (per round: "
              f"{', '.join(f'{x:.2f}' for x in ratios)})")


def stable_pd_demo(args):
    dt = 1.0 / 240.0
    seconds = 3.0
    k = args.stiffness
    print(f"stiffness k' = {k:g} s^-2 (servo {math.sqrt(k) / (2 * math.pi):.0f} Hz, "
          f"omega*dt = {math.sqrt(k) * dt:.2f}), dt = 1/240 s, {seconds:g} s")
    with tempfile.TemporaryDirectory() as tmp:
        xml = os.path.join(tmp, "stiff.xml")
        export(args.puppetry, xml, dt, k)
        model = mujoco.MjModel.from_xml_path(xml)
        data = mujoco.MjData(model)
        outcome = None
        for i in range(int(round(seconds / dt))):
            mujoco.mj_step(model, data)
            bad = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
            top = float(np.max(np.abs(data.qvel))) if np.all(np.isfinite(data.qvel)) else math.inf
            if bad or top > EXPLODED_QVEL:
                outcome = (f"EXPLODES at t = {data.time:.3f} s (step {i + 1}): max |qvel| = "
                           f"{top:.3g} rad/s, bad-acceleration warnings: "
                           f"{data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number}")
                break
        if outcome is None:
            outcome = (f"holds: max |qvel| {np.max(np.abs(data.qvel)):.3g}, pelvis at "
                       f"{data.qpos[2]:.2f} m")
        print(f"MuJoCo {mujoco.__version__}, Euler (its default), servos holding the pose: "
              f"{outcome}")
    for stable in (True, False):
        extra = ["--stable-pd"] if stable else []
        rc, out, err = puppetry(args.puppetry, "track", IDLE, "--mode", "full", "--balance",
                                "virtual", "--dt", repr(dt), "--stiffness", repr(k),
                                "--seconds", repr(seconds), "--json", *extra)
        name = "stable PD" if stable else "explicit PD"
        if rc == 0 and out.strip():
            v = json.loads(out)
            verdict = "fell" if v["fell"] else "stands"
            print(f"Puppetry track, full mode + balance, {name}: {verdict}; joint RMS "
                  f"{v['joint_rms_deg']:.3f} deg, COM RMS {v['com_rms_m']:.3f} m")
        else:
            last = err.splitlines()[-1] if err else ""
            print(f"Puppetry track, full mode + balance, {name}: EXPLODES (exit {rc}: {last})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--puppetry", default=os.path.join(ROOT, "target", "release", "puppetry"))
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--dt", type=float, default=0.001)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--stable-pd-demo", action="store_true")
    parser.add_argument("--stiffness", type=float, default=2e6)
    args = parser.parse_args()
    if not os.path.exists(args.puppetry):
        sys.exit(f"{args.puppetry} not found: cargo build --release -p puppetry")
    if args.stable_pd_demo:
        stable_pd_demo(args)
    else:
        speed(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
