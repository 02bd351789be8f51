#!/usr/bin/env python3
"""Cross-checks Puppetry's forward dynamics against MuJoCo.

Reads DIR/humanoid.xml and DIR/samples.json written by
`cargo run --release -p sim-core --example export_crosscheck -- DIR`, sets each random state
(qpos, qvel, qfrc_applied) in MuJoCo, runs mj_forward (contact disabled in the model), and
compares MuJoCo's qacc with Puppetry's. Prints the largest relative error
(max |a_mj - a_pup| / max |a_pup| per sample) and exits 1 above the tolerance.

Usage: python3 scripts/mujoco_crosscheck.py DIR   (needs `pip install mujoco`)
"""
import json
import sys

import mujoco
import numpy as np

TOLERANCE = 1e-6  # relative, per sample


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    model = mujoco.MjModel.from_xml_path(f"{d}/humanoid.xml")
    data = mujoco.MjData(model)
    with open(f"{d}/samples.json") as f:
        samples = json.load(f)["samples"]
    if model.nq != len(samples[0]["qpos"]) or model.nv != len(samples[0]["qvel"]):
        print(f"size mismatch: MuJoCo nq={model.nq} nv={model.nv}", file=sys.stderr)
        return 1
    worst = 0.0
    worst_index = -1
    for i, s in enumerate(samples):
        data.qpos[:] = s["qpos"]
        data.qvel[:] = s["qvel"]
        data.qfrc_applied[:] = s["qfrc"]
        data.ctrl[:] = 0
        mujoco.mj_forward(model, data)
        ours = np.array(s["qacc"])
        err = np.max(np.abs(data.qacc - ours)) / max(np.max(np.abs(ours)), 1e-12)
        if err > worst:
            worst, worst_index = err, i
    print(f"MuJoCo {mujoco.__version__}: {len(samples)} random states of the {model.nv}-DoF humanoid, "
          f"max relative qacc error {worst:.3e} (sample {worst_index}), tolerance {TOLERANCE:.0e}")
    return 0 if worst <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
