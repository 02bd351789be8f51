#!/usr/bin/env python3
"""Times MuJoCo's mj_step on the exported ragdoll scene, for comparison with Puppetry.

Reads DIR/humanoid_contact.xml written by
`cargo run --release -p sim-core --example export_crosscheck -- DIR` (the 40-DoF humanoid
dropped from 1 m onto a ground plane, contact and joint damping on, dt = 1 ms, Euler), lets it
settle for 3 s as Puppetry's benchmark does, then times mj_step single-threaded and prints
steps/s (best of 5 rounds).

Usage: python3 scripts/mujoco_bench.py DIR [steps]
"""
import sys
import time

import mujoco


def main() -> int:
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    steps = int(sys.argv[2]) if len(sys.argv) == 3 else 200_000
    model = mujoco.MjModel.from_xml_path(f"{sys.argv[1]}/humanoid_contact.xml")
    data = mujoco.MjData(model)
    for _ in range(3000):
        mujoco.mj_step(model, data)
    best = float("inf")
    rounds = 5
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(steps // rounds):
            mujoco.mj_step(model, data)
        best = min(best, (time.perf_counter() - start) / (steps // rounds))
    print(f"MuJoCo {mujoco.__version__} mj_step, humanoid40 with {data.ncon} contacts, "
          f"dt = {model.opt.timestep * 1e3:g} ms: {1.0 / best:.0f} steps/s (best of {rounds} rounds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
