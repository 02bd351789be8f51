//! MotionCurve acceptance over whole clips: exact at the samples, derivatives against finite
//! differences, no sign flips, resampling at the clip's own rate reproduces it.
//!
//! [`check_clip`] holds every check and takes any [`Clip`]; it runs on every BVH and ASF/AMC clip
//! of the corpus, and on synthetic clips built to be hard: many joints, thousands of frames at
//! 120 Hz, rotations near ±180°, a fast spin, and quaternion samples whose sign alternates frame
//! to frame.

use glam::{DQuat, DVec3};
use mocap::{Clip, CurveOptions, MotionCurve, Pose};

/// Largest allowed rotation error at the samples with zero smoothing, degrees.
const MAX_SAMPLE_ERROR_DEG: f64 = 0.1;
/// Largest allowed translation error at the samples with zero smoothing, metres.
const MAX_SAMPLE_ERROR_M: f64 = 1e-9;
/// Central-difference step, seconds. Truncation is (h²/6)·|x'''|, and real clips have segments
/// with |q'''| ~ 3e6 /s³ (the interpolating spline rings for a few frames around a joint that
/// flips in the file, CMU 131_02): 1e-5 and 2e-6 gave 1.2e-6 and 1.8e-6 there; 5e-7 keeps
/// truncation near 1e-7 and rounding, 1e-16·|x|/h, near 1e-9.
const FD_STEP: f64 = 5e-7;
/// Allowed |finite difference − analytic velocity| / max(1, |analytic|).
const FD_TOL: f64 = 1e-6;
/// Largest allowed rotation of the evaluated curve across one frame (from a frame to the
/// half-frame after it to the next frame), degrees: a sign flip shows as a jump near 180°.
/// Where the samples themselves turn by more than this in one frame (real clips can: CMU 131_01
/// as converted by cgspeed turns a hand joint 179° between two frames), the curve must follow
/// them and may turn by at most the samples' own turn plus [`JUMP_SLACK_DEG`].
const MAX_FRAME_JUMP_DEG: f64 = 90.0;
/// Overshoot allowed beyond a sample-to-sample turn larger than [`MAX_FRAME_JUMP_DEG`], degrees.
const JUMP_SLACK_DEG: f64 = 1.0;

/// What [`check_clip`] measured on one clip.
#[derive(Debug)]
struct ClipReport {
    frames: usize,
    joints: usize,
    max_sample_error_deg: f64,
    max_sample_error_m: f64,
    max_fd_error: f64,
    max_frame_jump_deg: f64,
    /// Frames where the samples themselves turn a joint by more than [`MAX_FRAME_JUMP_DEG`].
    sample_flips: usize,
    max_resample_error_deg: f64,
}

/// Rotation angle between two unit quaternions, radians, accurate near zero.
fn angle(a: DQuat, b: DQuat) -> f64 {
    let d = a.inverse() * b;
    2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

/// Deterministic uniform numbers in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Largest rotation across one frame of a curve: from the start `a` to the half-frame `mid` to
/// the end `b`, and from `a` to `b`, degrees.
fn frame_jump_deg(a: DQuat, mid: DQuat, b: DQuat) -> f64 {
    angle(a, mid)
        .max(angle(mid, b))
        .max(angle(a, b))
        .to_degrees()
}

/// Every MotionCurve acceptance check on one clip; panics naming the clip on failure.
///
/// The corpus plugs in here: for each BVH (or ASF/AMC) file that loads,
/// `rows.push((name.clone(), check_clip(&name, &clip)))`, then `print_table(&rows)`.
fn check_clip(name: &str, clip: &Clip) -> ClipReport {
    let curve = MotionCurve::fit(clip, &CurveOptions::default())
        .unwrap_or_else(|e| panic!("{name}: fit failed: {e}"));
    let (nf, nj, h) = (clip.num_frames(), clip.num_joints, clip.frame_time_s);
    let mut pose = curve.new_pose();
    let mut prev = curve.new_pose();
    let mut mid = curve.new_pose();

    // Exact at the samples, and no jump across a frame of the evaluated curve (checked at the
    // half-frame too, where a bad sign would put |p| near zero).
    let (mut err_deg, mut err_m, mut jump_deg, mut sample_flips) = (0.0f64, 0.0f64, 0.0f64, 0);
    for f in 0..nf {
        curve.evaluate_into(f as f64 * h, &mut pose);
        for j in 0..nj {
            err_deg = err_deg.max(angle(pose.rotations[j], clip.rotation(f, j)).to_degrees());
            err_m = err_m.max((pose.translations[j] - clip.translation(f, j)).length());
        }
        if f > 0 {
            curve.evaluate_into((f as f64 - 0.5) * h, &mut mid);
            for j in 0..nj {
                let jump = frame_jump_deg(prev.rotations[j], mid.rotations[j], pose.rotations[j]);
                let turn = angle(clip.rotation(f - 1, j), clip.rotation(f, j)).to_degrees();
                if turn > MAX_FRAME_JUMP_DEG {
                    sample_flips += 1;
                    assert!(
                        jump <= turn + JUMP_SLACK_DEG,
                        "{name}: joint {j} turns {jump}° in frame {f}, its samples {turn}°"
                    );
                } else {
                    assert!(
                        jump <= MAX_FRAME_JUMP_DEG,
                        "{name}: joint {j} jumps {jump}° in frame {f} (samples turn {turn}°)"
                    );
                    jump_deg = jump_deg.max(jump);
                }
            }
        }
        std::mem::swap(&mut pose, &mut prev);
    }
    assert!(
        err_deg <= MAX_SAMPLE_ERROR_DEG,
        "{name}: rotation error {err_deg}° at a sample"
    );
    assert!(
        err_m <= MAX_SAMPLE_ERROR_M,
        "{name}: translation error {err_m} m at a sample"
    );

    // Velocities against central differences, inside segments and straddling knots.
    let mut rng = Lcg(nf as u64 * 31 + nj as u64);
    let (mut lo, mut mid, mut hi) = (Pose::new(nj), Pose::new(nj), Pose::new(nj));
    let mut fd_err = 0.0f64;
    if nf > 2 {
        for i in 0..400 {
            let t = if i % 2 == 0 {
                let k = (rng.next() * (nf - 1) as f64) as usize;
                k as f64 * h + rng.range(10.0 * FD_STEP, h - 10.0 * FD_STEP)
            } else {
                let knot = 1 + (rng.next() * (nf - 2) as f64) as usize;
                knot as f64 * h + rng.range(-0.5, 0.5) * FD_STEP
            };
            curve.evaluate_into(t - FD_STEP, &mut lo);
            curve.evaluate_into(t, &mut mid);
            curve.evaluate_into(t + FD_STEP, &mut hi);
            for j in 0..nj {
                let qd = (hi.rotations[j] - lo.rotations[j]) * (0.5 / FD_STEP);
                let w = qd * mid.rotations[j].conjugate() * 2.0;
                let exact = mid.angular_velocities[j];
                let e = (DVec3::new(w.x, w.y, w.z) - exact).length() / exact.length().max(1.0);
                let v = (hi.translations[j] - lo.translations[j]) * (0.5 / FD_STEP);
                let exact_v = mid.linear_velocities[j];
                let ev = (v - exact_v).length() / exact_v.length().max(1.0);
                assert!(
                    e < FD_TOL && ev < FD_TOL,
                    "{name}: joint {j} at t = {t}: {e}, {ev}"
                );
                fd_err = fd_err.max(e).max(ev);
            }
        }
    }

    // Resampling at the clip's own rate gives the clip back.
    let again = curve
        .resample(clip.frame_rate())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(again.num_frames(), nf, "{name}: resampled frame count");
    let mut resample_deg = 0.0f64;
    for i in 0..clip.rotations.len() {
        resample_deg = resample_deg.max(angle(again.rotations[i], clip.rotations[i]).to_degrees());
        let e = (again.translations[i] - clip.translations[i]).length();
        assert!(
            e <= MAX_SAMPLE_ERROR_M,
            "{name}: resampled translation off by {e} m"
        );
    }
    assert!(
        resample_deg <= MAX_SAMPLE_ERROR_DEG,
        "{name}: resampled rotation off {resample_deg}°"
    );

    ClipReport {
        frames: nf,
        joints: nj,
        max_sample_error_deg: err_deg,
        max_sample_error_m: err_m,
        max_fd_error: fd_err,
        max_frame_jump_deg: jump_deg,
        sample_flips,
        max_resample_error_deg: resample_deg,
    }
}

/// Prints one table row per clip.
fn print_table(rows: &[(String, ClipReport)]) {
    println!(
        "{:<28} {:>6} {:>4} {:>12} {:>11} {:>10} {:>9} {:>6} {:>12}",
        "clip",
        "frames",
        "jnts",
        "max err °",
        "max err m",
        "fd rel",
        "jump °",
        "flips",
        "resample °"
    );
    for (name, r) in rows {
        println!(
            "{:<28} {:>6} {:>4} {:>12.3e} {:>11.3e} {:>10.2e} {:>9.3} {:>6} {:>12.3e}",
            name,
            r.frames,
            r.joints,
            r.max_sample_error_deg,
            r.max_sample_error_m,
            r.max_fd_error,
            r.max_frame_jump_deg,
            r.sample_flips,
            r.max_resample_error_deg
        );
    }
}

/// Smooth random motion: `joints` joints at 120 Hz, each rotation exp of a sum of three
/// sinusoids (up to 1.6 rad, up to 3 Hz) about `offset_axis` rotated by `offset_angle`; the root
/// walks forward and bobs; joint 3 has a small translation motion.
fn synthetic(joints: usize, frames: usize, seed: u64, offset_angle: f64) -> Clip {
    let mut rng = Lcg(seed);
    let rate = 120.0;
    let mut axis = || {
        DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        )
        .normalize_or(DVec3::Y)
    };
    let axes: Vec<[DVec3; 4]> = (0..joints)
        .map(|_| [axis(), axis(), axis(), axis()])
        .collect();
    let mut rng = Lcg(seed ^ 0x9e37);
    let waves: Vec<[(f64, f64, f64); 3]> = (0..joints)
        .map(|_| {
            let mut w = || {
                (
                    rng.range(0.05, 0.55),
                    rng.range(0.1, 3.0),
                    rng.range(0.0, 6.3),
                )
            };
            [w(), w(), w()]
        })
        .collect();
    let mut clip = Clip {
        frame_time_s: 1.0 / rate,
        num_joints: joints,
        rotations: Vec::with_capacity(frames * joints),
        translations: Vec::with_capacity(frames * joints),
    };
    for f in 0..frames {
        let t = f as f64 / rate;
        for j in 0..joints {
            let mut v = DVec3::ZERO;
            for (i, (a, fr, ph)) in waves[j].iter().enumerate() {
                v += axes[j][i] * (a * (std::f64::consts::TAU * fr * t + ph).sin());
            }
            let q = DQuat::from_axis_angle(axes[j][3], offset_angle) * DQuat::from_scaled_axis(v);
            clip.rotations.push(q);
            clip.translations.push(match j {
                0 => DVec3::new(
                    1.2 * t,
                    0.95 + 0.04 * (9.0 * t).sin(),
                    0.2 * (0.7 * t).sin(),
                ),
                3 => DVec3::new(0.0, 0.1 + 0.02 * (2.0 * t).sin(), 0.01),
                _ => DVec3::new(0.0, 0.12, 0.03),
            });
        }
    }
    clip
}

/// The synthetic clips [`check_clip`] runs on until the corpus readers are on this branch.
fn synthetic_clips() -> Vec<(String, Clip)> {
    let mut clips = vec![
        ("smooth-65j-5000f".to_string(), synthetic(65, 5000, 1, 0.0)),
        ("smooth-22j-3000f".to_string(), synthetic(22, 3000, 2, 0.5)),
    ];
    // Rotations oscillating around ±180°: w changes sign all the time.
    clips.push((
        "near-180deg-30j-3000f".to_string(),
        synthetic(30, 3000, 3, std::f64::consts::PI),
    ));
    // Input with alternating quaternion signs (same rotations as a smooth clip).
    let mut alt = synthetic(40, 3000, 4, 2.8);
    for f in (1..alt.num_frames()).step_by(2) {
        for j in 0..alt.num_joints {
            alt.rotations[f * alt.num_joints + j] = -alt.rotations[f * alt.num_joints + j];
        }
    }
    clips.push(("sign-alternating-40j-3000f".to_string(), alt));
    // A fast spin: 1.5 turns per second about Y, through every angle.
    let mut spin = synthetic(3, 2400, 5, 0.0);
    for f in 0..spin.num_frames() {
        let turn = DQuat::from_rotation_y(std::f64::consts::TAU * 1.5 * f as f64 / 120.0);
        spin.rotations[f * 3] = turn * spin.rotations[f * 3];
    }
    clips.push(("spin-1.5rev-per-s".to_string(), spin));
    clips
}

#[test]
fn motion_curve_acceptance_on_synthetic_clips() {
    let rows: Vec<(String, ClipReport)> = synthetic_clips()
        .into_iter()
        .map(|(name, clip)| {
            let report = check_clip(&name, &clip);
            (name, report)
        })
        .collect();
    print_table(&rows);
    assert_eq!(rows.len(), 5);
}

#[test]
fn motion_curve_acceptance_on_every_corpus_clip() {
    let Some(dir) = puppetry_tests::corpus_or_skip("motion_curve_acceptance_on_every_corpus_clip")
    else {
        return;
    };
    let files = puppetry_tests::corpus_files(&dir, &["bvh", "amc"]);
    let rows: Vec<(String, ClipReport)> = files
        .iter()
        .map(|p| {
            let name = p.strip_prefix(&dir).unwrap_or(p).display().to_string();
            let loaded = mocap::load_any(p, None).unwrap_or_else(|e| panic!("{e}"));
            let report = check_clip(&name, &loaded.animation.clip);
            (name, report)
        })
        .collect();
    print_table(&rows);
    assert!(rows.len() >= 30, "the whole corpus: {} clips", rows.len());
}

#[test]
fn the_jump_check_sees_a_sign_flip() {
    // What skipping the hemisphere pass does: q and −q (one rotation) averaged componentwise give
    // p = 0, normalised to an arbitrary rotation mid-frame. The check must see that jump.
    let q = DQuat::from_rotation_x(120f64.to_radians());
    let p = glam::DVec4::from(q) + glam::DVec4::from(-q);
    let naive_mid = DQuat::from_vec4(p.normalize_or(glam::DVec4::W));
    assert!(frame_jump_deg(q, naive_mid, -q) > MAX_FRAME_JUMP_DEG);
    assert!(frame_jump_deg(q, q, -q) < 1e-6, "q and −q are one rotation");
}
