#!/usr/bin/env python3
"""Authors the project's own clips in assets/ from keyframes.

Each clip is a list of keyframes per joint (time in seconds, Euler angles in degrees in the
joint's channel order Z X Y, and for the root a position in centimetres). Between keys the
script interpolates with a periodic Catmull-Rom spline, so every clip loops without a seam,
and writes a BVH at 60 frames per second. The skeleton is a generic 1.75 m humanoid with
Mixamo-style names. Run from the repository root:

    python3 scripts/author_clips.py

The clips are licensed with the project (MIT OR Apache-2.0).
"""

import math
import os

FPS = 60

# name, parent, offset (cm), is_end (End Site offset) -- T-pose, facing +Z, Y up.
SKELETON = [
    ("Hips", None, (0.0, 95.0, 0.0)),
    ("Spine", "Hips", (0.0, 10.0, 0.0)),
    ("Spine1", "Spine", (0.0, 15.0, 0.0)),
    ("Spine2", "Spine1", (0.0, 15.0, 0.0)),
    ("Neck", "Spine2", (0.0, 13.0, 0.0)),
    ("Head", "Neck", (0.0, 9.0, 0.0)),
    ("LeftShoulder", "Spine2", (4.0, 10.0, 0.0)),
    ("LeftArm", "LeftShoulder", (14.0, 0.0, 0.0)),
    ("LeftForeArm", "LeftArm", (28.0, 0.0, 0.0)),
    ("LeftHand", "LeftForeArm", (25.0, 0.0, 0.0)),
    ("RightShoulder", "Spine2", (-4.0, 10.0, 0.0)),
    ("RightArm", "RightShoulder", (-14.0, 0.0, 0.0)),
    ("RightForeArm", "RightArm", (-28.0, 0.0, 0.0)),
    ("RightHand", "RightForeArm", (-25.0, 0.0, 0.0)),
    ("LeftUpLeg", "Hips", (9.0, -5.0, 0.0)),
    ("LeftLeg", "LeftUpLeg", (0.0, -42.0, 0.0)),
    ("LeftFoot", "LeftLeg", (0.0, -41.0, 0.0)),
    ("LeftToeBase", "LeftFoot", (0.0, -5.0, 13.0)),
    ("RightUpLeg", "Hips", (-9.0, -5.0, 0.0)),
    ("RightLeg", "RightUpLeg", (0.0, -42.0, 0.0)),
    ("RightFoot", "RightLeg", (0.0, -41.0, 0.0)),
    ("RightToeBase", "RightFoot", (0.0, -5.0, 13.0)),
]
END_SITES = {
    "Head": (0.0, 18.0, 0.0),
    "LeftHand": (18.0, 0.0, 0.0),
    "RightHand": (-18.0, 0.0, 0.0),
    "LeftToeBase": (0.0, 0.0, 6.0),
    "RightToeBase": (0.0, 0.0, 6.0),
}


def catmull_rom_periodic(keys, t, period):
    """Periodic Catmull-Rom through (time, value-tuple) keys."""
    t = t % period
    n = len(keys)
    if n == 1:
        return keys[0][1]
    i = max(k for k in range(n) if keys[k][0] <= t) if t >= keys[0][0] else n - 1
    t0, v0 = keys[i]
    t1, v1 = keys[(i + 1) % n]
    tm, vm = keys[(i - 1) % n]
    t2, v2 = keys[(i + 2) % n]
    # Unwrap times across the period boundary.
    if t1 <= t0:
        t1 += period
    if tm >= t0:
        tm -= period
    while t2 <= t1:
        t2 += period
    if t < t0:
        t += period
    s = (t - t0) / (t1 - t0)
    out = []
    for a, b, c, d in zip(vm, v0, v1, v2):
        # Non-uniform Catmull-Rom tangents scaled to the segment.
        m0 = (c - a) / (t1 - tm) * (t1 - t0)
        m1 = (d - b) / (t2 - t0) * (t1 - t0)
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        out.append(h00 * b + h10 * m0 + h01 * c + h11 * m1)
    return tuple(out)


def write_bvh(path, duration, keys):
    """keys: joint -> list of (time, (z, x, y)) or for Hips (time, (px, py, pz, z, x, y))."""
    lines = ["HIERARCHY"]
    children = {}
    for name, parent, _ in SKELETON:
        children.setdefault(parent, []).append(name)
    offsets = {name: off for name, _, off in SKELETON}

    def emit(name, depth):
        pad = "  " * depth
        kind = "ROOT" if depth == 0 else "JOINT"
        lines.append(f"{pad}{kind} {name}")
        lines.append(f"{pad}{{")
        ox, oy, oz = offsets[name]
        lines.append(f"{pad}  OFFSET {ox:.4f} {oy:.4f} {oz:.4f}")
        if depth == 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{pad}  CHANNELS 3 Zrotation Xrotation Yrotation")
        for c in children.get(name, []):
            emit(c, depth + 1)
        if name in END_SITES:
            ex, ey, ez = END_SITES[name]
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET {ex:.4f} {ey:.4f} {ez:.4f}")
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    emit("Hips", 0)
    frames = int(round(duration * FPS))
    lines.append("MOTION")
    lines.append(f"Frames: {frames}")
    lines.append(f"Frame Time: {1.0 / FPS:.7f}")
    order = []

    def collect(name):
        order.append(name)
        for c in children.get(name, []):
            collect(c)

    collect("Hips")
    for f in range(frames):
        t = f / FPS
        row = []
        for name in order:
            if name == "Hips":
                v = catmull_rom_periodic(keys.get(name, [(0.0, (0, 95, 0, 0, 0, 0))]), t, duration)
            else:
                v = catmull_rom_periodic(keys.get(name, [(0.0, (0, 0, 0))]), t, duration)
            row.extend(f"{x:.4f}" for x in v)
        lines.append(" ".join(row))
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")


def idle():
    """Standing idle: slow weight shift, breathing, relaxed arms, a glance around. 8 s loop."""
    d = 8.0
    keys = {
        # Hips: position (cm) then Z X Y rotation (deg). Weight shifts left and right.
        "Hips": [
            (0.0, (0.0, 93.0, 0.0, 0.0, 0.0, 0.0)),
            (2.0, (1.5, 92.8, 0.3, -1.0, 0.5, 2.0)),
            (4.0, (0.0, 93.0, 0.0, 0.0, 0.0, 0.0)),
            (6.0, (-1.5, 92.8, -0.3, 1.0, 0.5, -2.0)),
        ],
        # Breathing: the chest flexes a little every 4 s.
        "Spine1": [(0.0, (0.0, 1.0, 0.0)), (2.0, (0.0, -1.0, 0.0)), (4.0, (0.0, 1.0, 0.0)), (6.0, (0.0, -1.0, 0.0))],
        "Spine2": [(0.0, (0.0, 0.5, 0.0)), (2.0, (0.0, -1.0, 0.0)), (4.0, (0.0, 0.5, 0.0)), (6.0, (0.0, -1.0, 0.0))],
        "Neck": [(0.0, (0.0, 2.0, 0.0)), (3.0, (0.0, 3.0, 12.0)), (5.0, (0.0, 1.0, -8.0))],
        "Head": [(0.0, (0.0, 2.0, 0.0)), (3.0, (2.0, 4.0, 10.0)), (5.0, (-2.0, 0.0, -6.0))],
        # Arms hang down (about 75 degrees below the T-pose) with a little swing.
        "LeftArm": [(0.0, (-75.0, 0.0, 0.0)), (2.0, (-73.0, -4.0, 0.0)), (4.0, (-75.0, 0.0, 0.0)), (6.0, (-76.0, 3.0, 0.0))],
        "RightArm": [(0.0, (75.0, 0.0, 0.0)), (2.0, (76.0, 3.0, 0.0)), (4.0, (75.0, 0.0, 0.0)), (6.0, (73.0, -4.0, 0.0))],
        "LeftForeArm": [(0.0, (0.0, 0.0, -15.0)), (4.0, (0.0, 0.0, -20.0))],
        "RightForeArm": [(0.0, (0.0, 0.0, 15.0)), (4.0, (0.0, 0.0, 20.0))],
        # Legs: knees slightly bent, following the weight shift.
        "LeftUpLeg": [(0.0, (0.0, -4.0, 0.0)), (2.0, (1.0, -5.0, -2.0)), (4.0, (0.0, -4.0, 0.0)), (6.0, (-1.0, -3.0, 2.0))],
        "RightUpLeg": [(0.0, (0.0, -4.0, 0.0)), (2.0, (1.0, -3.0, -2.0)), (4.0, (0.0, -4.0, 0.0)), (6.0, (-1.0, -5.0, 2.0))],
        "LeftLeg": [(0.0, (0.0, 8.0, 0.0)), (2.0, (0.0, 10.0, 0.0)), (4.0, (0.0, 8.0, 0.0)), (6.0, (0.0, 6.0, 0.0))],
        "RightLeg": [(0.0, (0.0, 8.0, 0.0)), (2.0, (0.0, 6.0, 0.0)), (4.0, (0.0, 8.0, 0.0)), (6.0, (0.0, 10.0, 0.0))],
        "LeftFoot": [(0.0, (0.0, -4.0, 0.0)), (2.0, (-1.0, -5.0, 2.0)), (4.0, (0.0, -4.0, 0.0)), (6.0, (1.0, -3.0, -2.0))],
        "RightFoot": [(0.0, (0.0, -4.0, 0.0)), (2.0, (-1.0, -3.0, 2.0)), (4.0, (0.0, -4.0, 0.0)), (6.0, (1.0, -5.0, -2.0))],
    }
    return d, keys


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets")
    d, keys = idle()
    write_bvh(os.path.join(root, "idle.bvh"), d, keys)
    print("wrote assets/idle.bvh")


if __name__ == "__main__":
    main()
