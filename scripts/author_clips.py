#!/usr/bin/env python3
"""Authors the project's own clips in assets/ from keyframes.

Each clip is a list of keyframes per joint (time in seconds, Euler angles in degrees in the
joint's channel order Z X Y, and for the root a position in centimetres). Between keys the
script interpolates with a periodic Catmull-Rom spline, so every clip loops without a seam,
and writes a BVH at 60 frames per second. The skeleton is a generic 1.75 m humanoid with
Mixamo-style names.

The boxing clips (assets/clips/: guard; jab and cross to the head, jab_body and cross_body,
jab_short and cross_short landing at mid reach) key their arms by where the fist goes: a
fist point in the world (cm) and a pole the elbow bends toward, solved by an analytic two-bone
IK into Euler keys. Each punch gets a .keys file beside it (effector, start, hit and end times;
the format is described in crates/control/src/clip_keys.rs). Run from the repository root:

    python3 scripts/author_clips.py

The table-tennis clips (assets/clips/: tt_ready, the ready stance; tt_forehand_high and
tt_forehand_low, tt_backhand_high and tt_backhand_low) hold a paddle in the right hand and key
it by where the paddle's face is: its centre (cm), the direction its hitting face looks and
the direction the blade points from the wrist; the arm is solved to put the wrist where that
leaves it, and the hand is turned to give the face its orientation. Their .keys files name the
paddle effector and its tip (the face's centre in the hand joint's frame, m), which must match
the paddle shape of the table-tennis scenario (crates/control/src/table_tennis/paddle.rs).

The get-ups (assets/get_up.bvh from lying on the back, assets/get_up_front.bvh from lying face
down) rise to the idle's first pose and play once: their keys are held at the ends instead of
looping.

The dance phrase (assets/dance.bvh) is keyed like the idle: weight shifts on the beat, arm
waves, the feet planted.

The clips are licensed with the project (MIT OR Apache-2.0).
"""

import math
import os

import numpy as np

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
    return hermite_segment((tm, vm), (t0, v0), (t1, v1), (t2, v2), t)


def hermite_segment(km, k0, k1, k2, t):
    """The Catmull-Rom segment from key k0 to k1 at time t, its tangents from the neighbours
    km and k2 (non-uniform, scaled to the segment)."""
    (tm, vm), (t0, v0), (t1, v1), (t2, v2) = km, k0, k1, k2
    s = (t - t0) / (t1 - t0)
    out = []
    for a, b, c, d in zip(vm, v0, v1, v2):
        m0 = (c - a) / max(t1 - tm, 1e-9) * (t1 - t0)
        m1 = (d - b) / max(t2 - t0, 1e-9) * (t1 - t0)
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        out.append(h00 * b + h10 * m0 + h01 * c + h11 * m1)
    return tuple(out)


def catmull_rom_clamped(keys, t):
    """Catmull-Rom through (time, value-tuple) keys, held at the first and last key (for clips
    that play once)."""
    n = len(keys)
    if n == 1 or t <= keys[0][0]:
        return keys[0][1]
    if t >= keys[-1][0]:
        return keys[-1][1]
    i = max(k for k in range(n) if keys[k][0] <= t)
    return hermite_segment(keys[max(i - 1, 0)], keys[i], keys[i + 1], keys[min(i + 2, n - 1)], t)


def write_bvh(path, duration, keys, periodic=True):
    """keys: joint -> list of (time, (z, x, y)) or for Hips (time, (px, py, pz, z, x, y)).
    A clip that is not periodic is held at its first and last keys instead of looping."""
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
            default = [(0.0, (0, 95, 0, 0, 0, 0))] if name == "Hips" else [(0.0, (0, 0, 0))]
            k = keys.get(name, default)
            v = catmull_rom_periodic(k, t, duration) if periodic else catmull_rom_clamped(k, t)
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


def dance():
    """A modest dance phrase: knees bent, the weight shifted left and right every second, one
    arm then the other waved up overhead, then both out to the sides with the torso turning;
    the feet stay planted. 8 s loop."""
    d = 8.0
    beats = [1.0 * k for k in range(8)]
    hips, l_up, r_up, l_leg, r_leg, l_foot, r_foot, spine = [], [], [], [], [], [], [], []
    for k, t in enumerate(beats):
        # Weight over the left foot on even bars, the right on odd ones (every other beat).
        side = 1.0 if k % 2 == 0 else -1.0
        x = 2.0 * side
        # (1.07: the factor that keeps the feet within 2 mm, found by forward kinematics.)
        tilt = -1.07 * math.degrees(math.asin(x / 88.0))
        hips.append((t, (x, 91.5, 0.0, 0.0, 0.0, 0.0)))
        # The thighs lean against the shift so the feet stay where they are; the knees bend.
        l_up.append((t, (tilt, -7.0, 0.0)))
        r_up.append((t, (tilt, -7.0, 0.0)))
        l_leg.append((t, (0.0, 13.0, 0.0)))
        r_leg.append((t, (0.0, 13.0, 0.0)))
        l_foot.append((t, (-tilt, -6.0, 0.0)))
        r_foot.append((t, (-tilt, -6.0, 0.0)))
        spine.append((t, (-1.5 * side, 1.0, -3.0 * side)))
    keys = {
        "Hips": hips,
        "LeftUpLeg": l_up,
        "RightUpLeg": r_up,
        "LeftLeg": l_leg,
        "RightLeg": r_leg,
        "LeftFoot": l_foot,
        "RightFoot": r_foot,
        "Spine": spine,
        "Spine1": [(0.0, (0.0, 1.0, 0.0)), (6.0, (0.0, 1.0, 0.0)), (6.5, (0.0, 1.0, 12.0)), (7.0, (0.0, 1.0, 0.0)), (7.5, (0.0, 1.0, -12.0))],
        "Neck": [(0.0, (0.0, 2.0, 0.0)), (3.0, (0.0, 0.0, 10.0)), (5.0, (0.0, 0.0, -10.0)), (7.0, (0.0, 2.0, 0.0))],
        # Arms: down (about 75 degrees below the T-pose), the left waved up over 2-4 s, the
        # right over 4-6 s, both out to the sides over 6-8 s.
        "LeftArm": [
            (0.0, (-75.0, 0.0, 0.0)), (1.0, (-70.0, 8.0, 0.0)), (2.0, (-75.0, 0.0, 0.0)),
            (2.5, (-20.0, 10.0, 0.0)), (3.0, (40.0, 5.0, 0.0)), (3.5, (20.0, 10.0, 0.0)),
            (4.0, (-60.0, 5.0, 0.0)), (5.0, (-75.0, -5.0, 0.0)), (6.0, (-70.0, 0.0, 0.0)),
            (6.5, (-10.0, 0.0, 0.0)), (7.0, (-5.0, 10.0, 0.0)), (7.5, (-40.0, 0.0, 0.0)),
        ],
        "RightArm": [
            (0.0, (75.0, 0.0, 0.0)), (1.0, (70.0, -8.0, 0.0)), (2.0, (75.0, 5.0, 0.0)),
            (3.0, (75.0, 0.0, 0.0)), (4.0, (70.0, 0.0, 0.0)), (4.5, (20.0, 10.0, 0.0)),
            (5.0, (-40.0, 5.0, 0.0)), (5.5, (-20.0, 10.0, 0.0)), (6.0, (60.0, 5.0, 0.0)),
            (6.5, (10.0, 0.0, 0.0)), (7.0, (5.0, 10.0, 0.0)), (7.5, (40.0, 0.0, 0.0)),
        ],
        "LeftForeArm": [(0.0, (0.0, 0.0, -20.0)), (3.0, (0.0, 0.0, -35.0)), (4.0, (0.0, 0.0, -20.0)), (7.0, (0.0, 0.0, -10.0))],
        "RightForeArm": [(0.0, (0.0, 0.0, 20.0)), (4.0, (0.0, 0.0, 20.0)), (5.0, (0.0, 0.0, 35.0)), (7.0, (0.0, 0.0, 10.0))],
    }
    return d, keys


# --- Rotations: BVH "Zrotation Xrotation Yrotation" is R = Rz Rx Ry (degrees). ---


def rot_x(a):
    c, s_ = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]])


def rot_y(a):
    c, s_ = math.cos(a), math.sin(a)
    return np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]])


def rot_z(a):
    c, s_ = math.cos(a), math.sin(a)
    return np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])


def from_zxy(zxy):
    z, x, y = (math.radians(v) for v in zxy)
    return rot_z(z) @ rot_x(x) @ rot_y(y)


def to_zxy(r):
    """Inverse of from_zxy: R = Rz(a) Rx(b) Ry(c) has R[2,1] = sin b."""
    b = math.asin(max(-1.0, min(1.0, r[2, 1])))
    a = math.atan2(-r[0, 1], r[1, 1])
    c = math.atan2(-r[2, 0], r[2, 2])
    return tuple(math.degrees(v) for v in (a, b, c))


def axis_angle(axis, angle):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def world_frames(pose):
    """World position (cm) and orientation of every joint for pose: joint -> zxy (and the Hips
    -> (px, py, pz, z, x, y))."""
    pos, ori = {}, {}
    for name, parent, off in SKELETON:
        v = pose.get(name)
        if name == "Hips":
            v = v or (0.0, 95.0, 0.0, 0.0, 0.0, 0.0)
            pos[name] = np.array(v[:3], dtype=float)
            ori[name] = from_zxy(v[3:])
        else:
            r = from_zxy(v or (0.0, 0.0, 0.0))
            pos[name] = pos[parent] + ori[parent] @ np.array(off, dtype=float)
            ori[name] = ori[parent] @ r
    return pos, ori


# Arms: upper arm 28 cm; forearm 25 cm plus half the 18 cm hand to the fist point (the hand keeps
# the forearm's line, so the fist rides 34 cm from the elbow).
UPPER_CM = 28.0
FOREARM_CM = 25.0
LOWER_CM = FOREARM_CM + 9.0


def arm_keys(pose, side, fist, pole, lower=LOWER_CM):
    """Euler keys (upper arm, forearm) putting the fist point of `side` at `fist` (world cm),
    the elbow bent toward `pole` (a world direction), given the torso of `pose`. `lower` is the
    distance from the elbow to the point placed (the fist; the wrist is FOREARM_CM)."""
    s_ = "Left" if side == "l" else "Right"
    pos, ori = world_frames(pose)
    shoulder = pos[s_ + "Arm"]
    parent = ori[s_ + "Shoulder"]
    reach = np.asarray(fist, dtype=float) - shoulder
    d = np.linalg.norm(reach)
    d = min(d, 0.995 * (UPPER_CM + lower))
    k = reach / np.linalg.norm(reach)
    # Law of cosines: the elbow's distance along k and off it.
    a = (UPPER_CM**2 - lower**2 + d * d) / (2 * d)
    h = math.sqrt(max(UPPER_CM**2 - a * a, 0.0))
    p = np.asarray(pole, dtype=float)
    p = p - k * (p @ k)
    p = p / np.linalg.norm(p)
    elbow = shoulder + k * a + p * h
    fist_pt = shoulder + k * d
    u = (elbow - shoulder) / UPPER_CM
    f = (fist_pt - elbow) / np.linalg.norm(fist_pt - elbow)
    # Rest frame: the bone along +X (left) or -X (right); the elbow flexes forward about -Y
    # (left) or +Y (right), the mirror image.
    rest_axis = np.array([1.0, 0, 0]) if side == "l" else np.array([-1.0, 0, 0])
    rest_bend = np.array([0, -1.0, 0]) if side == "l" else np.array([0, 1.0, 0])
    n = np.cross(u, f)
    beta = math.atan2(np.linalg.norm(n), u @ f)
    if np.linalg.norm(n) < 1e-9:
        n = np.cross(u, p)
    n = n / np.linalg.norm(n)
    local = np.column_stack([rest_axis, rest_bend, np.cross(rest_axis, rest_bend)])
    world = np.column_stack([u, n, np.cross(u, n)])
    upper_world = world @ local.T
    upper_local = parent.T @ upper_world
    fore_local = axis_angle(rest_bend, beta)
    return to_zxy(upper_local), to_zxy(fore_local)


# Boxing stance, orthodox: the torso turned 20 degrees to the right (left shoulder leading), the
# legs and hips of the idle clip's first key, so the feet stay where idle has them.
STANCE_LEGS = {
    "LeftUpLeg": (0.0, -4.0, 0.0),
    "RightUpLeg": (0.0, -4.0, 0.0),
    "LeftLeg": (0.0, 8.0, 0.0),
    "RightLeg": (0.0, 8.0, 0.0),
    "LeftFoot": (0.0, -4.0, 0.0),
    "RightFoot": (0.0, -4.0, 0.0),
}
HIPS = (0.0, 93.0, 0.0, 0.0, 0.0, 0.0)


def torso(turn_deg, lean_deg, hips=HIPS):
    """Torso keys: `turn_deg` about Y (negative: to the right) and `lean_deg` forward, spread over
    the spine; the neck turns back so the head keeps facing the target, the chin tucked."""
    pose = {"Hips": hips}
    pose.update(STANCE_LEGS)
    pose["Spine"] = (0.0, 0.4 * lean_deg, 0.4 * turn_deg)
    pose["Spine1"] = (0.0, 0.35 * lean_deg, 0.35 * turn_deg)
    pose["Spine2"] = (0.0, 0.25 * lean_deg, 0.25 * turn_deg)
    pose["Neck"] = (0.0, -0.6 * lean_deg + 4.0, -0.8 * turn_deg)
    pose["Head"] = (0.0, -0.4 * lean_deg + 4.0, -0.2 * turn_deg)
    return pose


# Fist points (world cm, the character at the origin facing +Z) and elbow poles.
GUARD_L = ((9.0, 146.0, 24.0), (0.3, -1.0, 0.0))
GUARD_R = ((-9.0, 145.0, 16.0), (-0.3, -1.0, 0.0))
GUARD_TURN, GUARD_LEAN = -20.0, 4.0


def pose_with_fists(turn, lean, left, right, hips=HIPS):
    pose = torso(turn, lean, hips)
    pose["LeftArm"], pose["LeftForeArm"] = arm_keys(pose, "l", *left)
    pose["RightArm"], pose["RightForeArm"] = arm_keys(pose, "r", *right)
    # The hands keep the forearm's line; the fist is a bone, not fingers.
    pose["LeftHand"] = (0.0, 0.0, 0.0)
    pose["RightHand"] = (0.0, 0.0, 0.0)
    return pose


def clip_from_poses(timed_poses):
    """Keys per joint from (time, pose) pairs, every joint keyed at every time, Euler angles
    unwrapped so no key jumps by a full turn."""
    keys = {}
    for t, pose in timed_poses:
        for name, v in pose.items():
            v = tuple(float(x) for x in v)
            seq = keys.setdefault(name, [])
            if seq:
                prev = seq[-1][1]
                start = 3 if name == "Hips" else 0
                v = tuple(
                    x if i < start else x + 360.0 * round((prev[i] - x) / 360.0)
                    for i, x in enumerate(v)
                )
            seq.append((t, v))
    return keys


def guard():
    """Boxing guard: the stance with both fists up, a small bounce. 2 s loop."""
    d = 2.0
    low = (0.0, 92.4, 0.0, 0.0, 0.0, 0.0)
    up = pose_with_fists(GUARD_TURN, GUARD_LEAN, GUARD_L, GUARD_R)
    down = pose_with_fists(GUARD_TURN, GUARD_LEAN + 1.0, GUARD_L, GUARD_R, hips=low)
    down["LeftLeg"] = down["RightLeg"] = (0.0, 10.0, 0.0)
    down["LeftUpLeg"] = down["RightUpLeg"] = (0.0, -5.0, 0.0)
    down["LeftFoot"] = down["RightFoot"] = (0.0, -5.0, 0.0)
    return d, clip_from_poses([(0.0, up), (0.5, down), (1.0, up), (1.5, down)])


# Punch timing (s): from the guard at 0, chamber until START, the fist on the target at HIT,
# held until HOLD, back in guard at END, then guard until the clip loops at 1 s.
PUNCH_S = 1.0
START, HIT, HOLD, END = 0.12, 0.32, 0.37, 0.65


def punch(side, target, turn, lean, pole):
    g = pose_with_fists(GUARD_TURN, GUARD_LEAN, GUARD_L, GUARD_R)
    if side == "l":
        hit = pose_with_fists(turn, lean, (target, pole), GUARD_R)
    else:
        hit = pose_with_fists(turn, lean, GUARD_L, (target, pole))
    timed = [(0.0, g), (START, g), (HIT, hit), (HOLD, hit), (END, g), (0.85, g)]
    return PUNCH_S, clip_from_poses(timed)


# The punches do not lean the torso: with an 8-10 degree lean the simulated character (full
# body, balance on) lost its COM over the toes at the hit and fell backward on the recoil.


def jab():
    """Lead (left) straight: the torso turns a further 10 degrees, the left fist goes straight
    out to head height in front."""
    return punch("l", (4.0, 150.0, 78.0), -30.0, 0.0, (0.6, -1.0, 0.0))


def cross():
    """Rear (right) straight: the torso turns through 45 degrees to the left, the right fist goes
    out to head height in front."""
    return punch("r", (-2.0, 150.0, 76.0), 25.0, 0.0, (-0.6, -1.0, 0.0))


def jab_body():
    """Lead (left) straight to the body: as the jab, the fist 25 cm lower (a second example of
    the lead hand, for interpolating between head and body height)."""
    return punch("l", (6.0, 125.0, 72.0), -30.0, 0.0, (0.8, -0.6, 0.0))


def cross_body():
    """Rear (right) straight to the body: as the cross, the fist 25 cm lower."""
    return punch("r", (-4.0, 125.0, 70.0), 25.0, 0.0, (-0.8, -0.6, 0.0))


def jab_short():
    """Lead (left) straight that lands at mid reach: as the jab, the fist 33 cm shorter, the
    elbow still bent at the hit, so IK can move the hit 20 cm in every direction (the examples
    of the punch-to-target trials)."""
    return punch("l", (4.0, 150.0, 45.0), -30.0, 0.0, (0.6, -1.0, 0.0))


def cross_short():
    """Rear (right) straight that lands at mid reach: as the cross, the fist 33 cm shorter."""
    return punch("r", (-2.0, 150.0, 43.0), 25.0, 0.0, (-0.6, -1.0, 0.0))


# --- Table tennis. The paddle's face centre sits PADDLE_TIP_CM from the right wrist along the
# hand bone (the hand joint's -X); the forehand face looks along the hand's -Y (the palm), the
# backhand face along +Y. Keep in step with crates/control/src/table_tennis/paddle.rs.
PADDLE_TIP_CM = 20.0
# The ready stance: knees bent, the torso leaning forward (an upper-body scenario: the legs
# follow the clip kinematically, so the lean costs no balance).
TT_HIPS = (0.0, 87.0, 0.0, 0.0, 0.0, 0.0)
TT_LEGS = {
    "LeftUpLeg": (0.0, -22.0, 0.0),
    "RightUpLeg": (0.0, -22.0, 0.0),
    "LeftLeg": (0.0, 44.0, 0.0),
    "RightLeg": (0.0, 44.0, 0.0),
    "LeftFoot": (0.0, -22.0, 0.0),
    "RightFoot": (0.0, -22.0, 0.0),
}
TT_LEAN = 20.0
# The free (left) hand, out in front for balance.
TT_LEFT = ((28.0, 108.0, 12.0), (0.5, -1.0, 0.0))


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def tt_pose(turn, paddle, face, blade, backhand, left=TT_LEFT):
    """A table-tennis pose: the torso turned `turn` degrees (negative: to the right) and leaning,
    the paddle's face centre at `paddle` (world cm), its hitting face looking along `face`, the
    blade pointing along `blade` (from the wrist; made square to the face)."""
    pose = {"Hips": TT_HIPS}
    pose.update(TT_LEGS)
    lean = TT_LEAN
    pose["Spine"] = (0.0, 0.4 * lean, 0.4 * turn)
    pose["Spine1"] = (0.0, 0.35 * lean, 0.35 * turn)
    pose["Spine2"] = (0.0, 0.25 * lean, 0.25 * turn)
    # The head looks ahead, at the ball, whatever the trunk does.
    pose["Neck"] = (0.0, -0.6 * lean, -0.6 * turn)
    pose["Head"] = (0.0, -0.3 * lean, -0.4 * turn)
    n = unit(face)
    d = unit(blade)
    d = unit(d - n * (d @ n))
    wrist = np.asarray(paddle, dtype=float) - PADDLE_TIP_CM * d
    # The elbow bends down and out to the right.
    pose["RightArm"], pose["RightForeArm"] = arm_keys(
        pose, "r", wrist, (-0.6, -1.0, -0.2), lower=FOREARM_CM
    )
    pose["LeftArm"], pose["LeftForeArm"] = arm_keys(pose, "l", *left)
    pose["LeftHand"] = (0.0, 0.0, 0.0)
    # The hand's world frame: its -X along the blade, its -Y (forehand) or +Y (backhand) the
    # face; then local to the forearm.
    x = -d
    y = n if backhand else -n
    z = np.cross(x, y)
    hand_world = np.column_stack([x, y, z])
    _, ori = world_frames(pose)
    pose["RightHand"] = to_zxy(ori["RightForeArm"].T @ hand_world)
    return pose


def yawed(deg, pitch=0.25):
    """A face direction `deg` degrees to the left of straight ahead (+Z), tilted up by `pitch`."""
    a = math.radians(deg)
    return (math.sin(a), pitch, math.cos(a))


# Swing timing (s): ready until TT_START, the backswing at TT_BACK, the paddle on the ball at
# TT_HIT, the follow-through at TT_FOLLOW, back at ready at TT_END, held until the clip loops.
TT_S = 1.2
TT_START, TT_BACK, TT_HIT, TT_FOLLOW, TT_END = 0.10, 0.30, 0.45, 0.58, 0.95
TT_READY = tt_pose(0.0, (-18.0, 100.0, 34.0), yawed(0.0, 0.2), (-0.3, 0.7, 0.5), False)


def tt_ready():
    """Table-tennis ready stance: knees bent, leaning in, the paddle low in front; a small
    bounce. 1.2 s loop."""
    low = dict(TT_READY)
    low["Hips"] = (0.0, 86.4, 0.0, 0.0, 0.0, 0.0)
    return TT_S, clip_from_poses([(0.0, TT_READY), (0.6, low)])


def tt_swing(back, hit, follow):
    timed = [
        (0.0, TT_READY),
        (TT_START, TT_READY),
        (TT_BACK, back),
        (TT_HIT, hit),
        (TT_FOLLOW, follow),
        (TT_END, TT_READY),
        (1.1, TT_READY),
    ]
    return TT_S, clip_from_poses(timed)


def tt_forehand(y):
    """Forehand drive meeting the ball at height `y` (cm), out to the right: the trunk turns back
    25 degrees, the paddle swings forward and up, its face turning from the right to the left
    through square at the hit."""
    # A compact stroke (0.45 m from the backswing to the follow-through): the simulated arm
    # comes through faster than its reference, and a longer one sent returns past the end.
    back = tt_pose(-20.0, (-52.0, y - 5.0, 12.0), yawed(-25.0, 0.18), (-0.75, 0.35, -0.5), False)
    hit = tt_pose(0.0, (-40.0, y, 30.0), yawed(0.0), (-0.85, 0.45, 0.0), False)
    follow = tt_pose(15.0, (-22.0, y + 12.0, 42.0), yawed(25.0, 0.28), (-0.5, 0.75, 0.25), False)
    return tt_swing(back, hit, follow)


def tt_backhand(y):
    """Backhand drive meeting the ball at height `y` (cm), in front to the left: the paddle
    drawn in to the belly, then pushed forward and right, the back of the hand to the ball."""
    back = tt_pose(15.0, (22.0, y - 8.0, 12.0), yawed(35.0, 0.15), (0.5, 0.5, -0.5), True)
    hit = tt_pose(0.0, (12.0, y, 28.0), yawed(0.0), (0.8, 0.5, 0.0), True)
    follow = tt_pose(-15.0, (-10.0, y + 15.0, 45.0), yawed(-35.0, 0.3), (0.4, 0.8, 0.3), True)
    return tt_swing(back, hit, follow)


def tt_forehand_high():
    """Forehand meeting the ball at 1.18 m."""
    return tt_forehand(118.0)


def tt_forehand_low():
    """Forehand meeting the ball at 1.00 m."""
    return tt_forehand(100.0)


def tt_backhand_high():
    """Backhand meeting the ball at 1.18 m."""
    return tt_backhand(118.0)


def tt_backhand_low():
    """Backhand meeting the ball at 1.00 m."""
    return tt_backhand(100.0)


def write_keys(path, effector, times=None, tip=None):
    start, hit, end = times or (START, HIT, END)
    with open(path, "w", newline="\n") as fh:
        fh.write(f"# Key times of {os.path.basename(path)[:-5]}.bvh, written by scripts/author_clips.py\n")
        fh.write(f"effector {effector}\nstart {start:.4f}\nhit {hit:.4f}\nend {end:.4f}\n")
        if tip is not None:
            fh.write(f"tip {tip[0]:.4f} {tip[1]:.4f} {tip[2]:.4f}\n")


def lying_pose(hips, hip_flex, knee, ankle, left_arm, right_arm):
    """A whole-body key for the get-ups: the hips (position cm, Z X Y deg), both legs alike
    (hip flexion, knee, ankle about X), the upper arms' Z X Y, the elbows a little bent."""
    return {
        "Hips": hips,
        "LeftUpLeg": (0.0, hip_flex, 0.0),
        "RightUpLeg": (0.0, hip_flex, 0.0),
        "LeftLeg": (0.0, knee, 0.0),
        "RightLeg": (0.0, knee, 0.0),
        "LeftFoot": (0.0, ankle, 0.0),
        "RightFoot": (0.0, ankle, 0.0),
        "LeftArm": left_arm,
        "RightArm": right_arm,
        "LeftForeArm": (0.0, 0.0, -15.0),
        "RightForeArm": (0.0, 0.0, 15.0),
    }


def timed_keys(duration, timed):
    """Per-joint keys from whole-body keys at times."""
    keys = {}
    for t, p in timed:
        for joint, v in p.items():
            keys.setdefault(joint, []).append((t, v))
    return duration, keys


def get_up():
    """Getting up from lying on the back: sit up, draw the knees in with the feet planted,
    rise through a crouch over the feet and stand in the idle's first pose. Plays once, 4 s;
    the feet stay where the knees planted them (the ankles at (±9, 5.2, 26) cm from 2 s on)."""
    arms = lambda down, fwd: ((-down, fwd, 0.0), (down, fwd, 0.0))  # noqa: E731
    lying = lying_pose((0.0, 12.0, 0.0, 0.0, -90.0, 0.0), 0.0, 0.0, 0.0, *arms(75.0, 0.0))
    sitting = lying_pose((0.0, 12.0, 0.0, 0.0, -20.0, 0.0), -70.0, 0.0, 0.0, *arms(60.0, -30.0))
    knees = lying_pose((0.0, 23.5, 0.1, 0.0, -10.0, 0.0), -120.0, 140.0, -20.0, *arms(60.0, -60.0))
    crouch = lying_pose((0.0, 40.8, 1.2, 0.0, 30.0, 0.0), -130.0, 120.0, -20.0, *arms(60.0, -60.0))
    standing = lying_pose((0.0, 93.0, 25.9, 0.0, 0.0, 0.0), -4.0, 8.0, -4.0, *arms(75.0, 0.0))
    return timed_keys(
        4.0,
        [(0.0, lying), (0.4, lying), (1.2, sitting), (2.0, knees), (2.8, crouch), (3.6, standing), (4.0, standing)],
    )


def get_up_front():
    """Getting up from lying face down (head toward +Z): push up onto hands and knees, kneel
    upright, step the feet under into a crouch and stand in the idle's first pose. Plays once,
    4 s; the ankles end at (±9, 5.2, 0) cm, under where the knees were."""
    down = ((-75.0, 0.0, 0.0), (75.0, 0.0, 0.0))
    hands = ((0.0, 0.0, -90.0), (0.0, 0.0, 90.0))
    prone = lying_pose((0.0, 12.0, 0.0, 0.0, 90.0, 0.0), 0.0, 0.0, 40.0, *down)
    fours = lying_pose((0.0, 52.0, 0.0, 0.0, 90.0, 0.0), -90.0, 90.0, 40.0, *hands)
    kneel = lying_pose((0.0, 50.0, 0.0, 0.0, 0.0, 0.0), 0.0, 90.0, 70.0, *down)
    crouch = lying_pose(
        (0.0, 40.8, -24.8, 0.0, 30.0, 0.0), -130.0, 120.0, -20.0, (-60.0, -60.0, 0.0), (60.0, -60.0, 0.0)
    )
    standing = lying_pose((0.0, 93.0, -0.1, 0.0, 0.0, 0.0), -4.0, 8.0, -4.0, *down)
    return timed_keys(
        4.0,
        [(0.0, prone), (0.4, prone), (1.2, fours), (2.0, kneel), (2.8, crouch), (3.6, standing), (4.0, standing)],
    )


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets")
    d, keys = idle()
    write_bvh(os.path.join(root, "idle.bvh"), d, keys)
    print("wrote assets/idle.bvh")
    d, keys = dance()
    write_bvh(os.path.join(root, "dance.bvh"), d, keys)
    print("wrote assets/dance.bvh")
    for name, make in (("get_up", get_up), ("get_up_front", get_up_front)):
        d, keys = make()
        write_bvh(os.path.join(root, name + ".bvh"), d, keys, periodic=False)
        print(f"wrote assets/{name}.bvh")
    clips = os.path.join(root, "clips")
    os.makedirs(clips, exist_ok=True)
    clip_list = (
        ("guard", guard, None),
        ("jab", jab, "hand.l"),
        ("cross", cross, "hand.r"),
        ("jab_body", jab_body, "hand.l"),
        ("cross_body", cross_body, "hand.r"),
        ("jab_short", jab_short, "hand.l"),
        ("cross_short", cross_short, "hand.r"),
    )
    tt_keys = ((TT_START, TT_HIT, TT_END), (-PADDLE_TIP_CM / 100.0, 0.0, 0.0))
    tt_list = (
        ("tt_ready", tt_ready, None),
        ("tt_forehand_high", tt_forehand_high, "paddle.r"),
        ("tt_forehand_low", tt_forehand_low, "paddle.r"),
        ("tt_backhand_high", tt_backhand_high, "paddle.r"),
        ("tt_backhand_low", tt_backhand_low, "paddle.r"),
    )
    for name, make, effector in clip_list + tt_list:
        d, keys = make()
        write_bvh(os.path.join(clips, name + ".bvh"), d, keys)
        print(f"wrote assets/clips/{name}.bvh")
        if effector:
            times, tip = tt_keys if effector.startswith("paddle") else (None, None)
            write_keys(os.path.join(clips, name + ".keys"), effector, times, tip)
            print(f"wrote assets/clips/{name}.keys")


if __name__ == "__main__":
    main()
