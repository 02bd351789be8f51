//! MotionCurve: exactness at the samples, derivatives against finite differences, smoothing,
//! resampling.

use glam::{DQuat, DVec3};
use mocap::{Clip, CurveOptions, MotionCurve, Pose};

/// Deterministic uniform numbers in [0, 1) (a 64-bit LCG; tests need no rand crate).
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
    fn unit(&mut self) -> DVec3 {
        DVec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
        .normalize_or(DVec3::X)
    }
}

/// Smooth random motion: each joint's rotation is exp of a sum of sinusoids; joint 0 and 2 move.
fn smooth_clip(joints: usize, frames: usize, rate: f64, seed: u64) -> Clip {
    clip_up_to(joints, frames, rate, seed, 2.5)
}

/// As [`smooth_clip`], with sinusoids of at most `max_hz`.
fn clip_up_to(joints: usize, frames: usize, rate: f64, seed: u64, max_hz: f64) -> Clip {
    let mut rng = Lcg(seed);
    let waves: Vec<Vec<(DVec3, f64, f64)>> = (0..joints)
        .map(|_| {
            (0..3)
                .map(|_| {
                    (
                        rng.unit() * rng.range(0.2, 1.2),
                        rng.range(0.2, max_hz),
                        rng.range(0.0, 6.3),
                    )
                })
                .collect()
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
        for (j, w) in waves.iter().enumerate() {
            let v: DVec3 = w
                .iter()
                .map(|(a, fr, ph)| *a * (std::f64::consts::TAU * fr * t + ph).sin())
                .sum();
            clip.rotations.push(DQuat::from_scaled_axis(v));
            let tr = match j {
                0 => DVec3::new(0.8 * t, 0.9 + 0.05 * (7.0 * t).sin(), 0.3 * (1.3 * t).cos()),
                2 => DVec3::new(0.1, 0.2 + 0.01 * (3.0 * t).sin(), 0.0),
                _ => DVec3::new(0.0, 0.25, 0.0),
            };
            clip.translations.push(tr);
        }
    }
    clip
}

/// Rotation angle between two unit quaternions, radians, accurate near zero.
fn angle(a: DQuat, b: DQuat) -> f64 {
    let d = a.inverse() * b;
    2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

#[test]
fn interpolates_samples_exactly_at_zero_smoothing() {
    let clip = smooth_clip(6, 500, 120.0, 1);
    let curve = MotionCurve::fit(&clip, &CurveOptions::default()).unwrap();
    assert_eq!(curve.moving_joints(), &[0, 2]);
    let mut pose = curve.new_pose();
    let (mut max_rot, mut max_tr) = (0.0f64, 0.0f64);
    for f in 0..clip.num_frames() {
        curve.evaluate_into(f as f64 * clip.frame_time_s, &mut pose);
        for j in 0..clip.num_joints {
            max_rot = max_rot.max(angle(pose.rotations[j], clip.rotation(f, j)));
            max_tr = max_tr.max((pose.translations[j] - clip.translation(f, j)).length());
        }
    }
    assert!(max_rot < 1e-9, "max rotation error {max_rot} rad");
    assert!(max_tr < 1e-12, "max translation error {max_tr} m");
}

/// Central-difference step, s: truncation ~h²·|x'''| and rounding ~1e-16·|x|/h both stay
/// well under the 1e-6 tolerance for mocap-like motion.
const FD_STEP: f64 = 5e-7;
/// Allowed |finite difference − analytic| relative to max(1, |analytic|).
const FD_TOL: f64 = 1e-6;

fn fd_check(curve: &MotionCurve, t: f64, check_acceleration: bool) -> f64 {
    let (mut lo, mut mid, mut hi) = (Pose::new(0), Pose::new(0), Pose::new(0));
    curve.evaluate_into(t - FD_STEP, &mut lo);
    curve.evaluate_into(t, &mut mid);
    curve.evaluate_into(t + FD_STEP, &mut hi);
    let mut worst = 0.0f64;
    let mut check = |fd: DVec3, exact: DVec3, what: &str, j: usize, tol: f64| {
        let err = (fd - exact).length() / exact.length().max(1.0);
        assert!(
            err < tol,
            "{what} of joint {j} at t = {t}: fd {fd} vs {exact}"
        );
        worst = worst.max(err);
    };
    for j in 0..curve.num_joints() {
        let q = mid.rotations[j];
        let qd = (hi.rotations[j] - lo.rotations[j]) * (0.5 / FD_STEP);
        let w = qd * q.conjugate() * 2.0;
        check(
            DVec3::new(w.x, w.y, w.z),
            mid.angular_velocities[j],
            "ω",
            j,
            FD_TOL,
        );
        let v = (hi.translations[j] - lo.translations[j]) * (0.5 / FD_STEP);
        check(v, mid.linear_velocities[j], "v", j, FD_TOL);
        if check_acceleration {
            let a = (hi.angular_velocities[j] - lo.angular_velocities[j]) * (0.5 / FD_STEP);
            check(a, mid.angular_accelerations[j], "α", j, 1e-5);
            let a = (hi.linear_velocities[j] - lo.linear_velocities[j]) * (0.5 / FD_STEP);
            check(a, mid.linear_accelerations[j], "a", j, 1e-5);
        }
    }
    worst
}

#[test]
fn velocities_and_accelerations_match_finite_differences() {
    for options in [
        CurveOptions::default(),
        CurveOptions::with_cutoff_hz(1.0 / 120.0, 6.0),
    ] {
        let clip = smooth_clip(8, 600, 120.0, 7);
        let curve = MotionCurve::fit(&clip, &options).unwrap();
        let mut rng = Lcg(3);
        let h = clip.frame_time_s;
        for _ in 0..300 {
            // Inside a segment, at least 10 FD steps from either knot.
            let k = (rng.next() * (clip.num_frames() - 1) as f64) as usize;
            let t = k as f64 * h + rng.range(10.0 * FD_STEP, h - 10.0 * FD_STEP);
            fd_check(&curve, t, true);
            // Straddling an interior knot: the stencil spans two segments (C² join).
            let knot = 1 + (rng.next() * (clip.num_frames() - 2) as f64) as usize;
            fd_check(
                &curve,
                knot as f64 * h + rng.range(-0.5, 0.5) * FD_STEP,
                false,
            );
        }
    }
}

#[test]
fn smoothing_brings_a_noisy_signal_closer_to_the_clean_one() {
    // Human motion is mostly below 2 Hz; the 6 Hz cutoff passes it and removes most white noise.
    let clean = clip_up_to(4, 1200, 120.0, 11, 1.0);
    let mut noisy = clean.clone();
    let mut rng = Lcg(5);
    for (q, t) in noisy
        .rotations
        .iter_mut()
        .zip(noisy.translations.iter_mut())
    {
        *q = DQuat::from_scaled_axis(rng.unit() * 0.02) * *q; // ~1.1° of noise
        *t += rng.unit() * 0.005; // 5 mm of noise
    }
    let rms = |curve: &MotionCurve| {
        let (mut rot, mut tr, mut n) = (0.0, 0.0, 0.0);
        let mut pose = curve.new_pose();
        for f in 0..clean.num_frames() {
            curve.evaluate_into(f as f64 * clean.frame_time_s, &mut pose);
            for j in 0..clean.num_joints {
                rot += angle(pose.rotations[j], clean.rotation(f, j)).powi(2);
                tr += (pose.translations[j] - clean.translation(f, j)).length_squared();
                n += 1.0;
            }
        }
        ((rot / n).sqrt(), (tr / n).sqrt())
    };
    let raw = rms(&MotionCurve::fit(&noisy, &CurveOptions::default()).unwrap());
    let smooth =
        rms(&MotionCurve::fit(&noisy, &CurveOptions::with_cutoff_hz(1.0 / 120.0, 6.0)).unwrap());
    println!(
        "noise RMS: rotation {:.4}° → {:.4}°, translation {:.2} mm → {:.2} mm",
        raw.0.to_degrees(),
        smooth.0.to_degrees(),
        raw.1 * 1e3,
        smooth.1 * 1e3
    );
    assert!(
        smooth.0 < 0.5 * raw.0,
        "rotation noise {raw:?} → {smooth:?}"
    );
    assert!(
        smooth.1 < 0.5 * raw.1,
        "translation noise {raw:?} → {smooth:?}"
    );
}

#[test]
fn resampling_at_the_clips_rate_reproduces_it() {
    let clip = smooth_clip(5, 361, 120.0, 2);
    let curve = MotionCurve::fit(&clip, &CurveOptions::default()).unwrap();
    let same = curve.resample(120.0).unwrap();
    assert_eq!(same.num_frames(), clip.num_frames());
    assert_eq!(same.num_joints, clip.num_joints);
    for i in 0..clip.rotations.len() {
        assert!(angle(same.rotations[i], clip.rotations[i]) < 1e-9);
        assert!((same.translations[i] - clip.translations[i]).length() < 1e-12);
    }
    // Twice the rate: 721 frames, the even ones are the original samples.
    let double = curve.resample(240.0).unwrap();
    assert_eq!(double.num_frames(), 721);
    assert!(angle(double.rotation(100, 3), clip.rotation(50, 3)) < 1e-9);
    // 30 Hz over 3 s: 91 frames.
    assert_eq!(curve.resample(30.0).unwrap().num_frames(), 91);
}

#[test]
fn evaluate_into_reuses_the_pose_buffers() {
    let clip = smooth_clip(20, 100, 120.0, 4);
    let curve = MotionCurve::fit(&clip, &CurveOptions::default()).unwrap();
    let mut pose = curve.new_pose();
    let ptrs = (
        pose.rotations.as_ptr(),
        pose.translations.as_ptr(),
        pose.angular_velocities.as_ptr(),
    );
    for i in 0..1000 {
        curve.evaluate_into(i as f64 * 1e-3, &mut pose);
    }
    assert_eq!(
        ptrs,
        (
            pose.rotations.as_ptr(),
            pose.translations.as_ptr(),
            pose.angular_velocities.as_ptr()
        )
    );
}
