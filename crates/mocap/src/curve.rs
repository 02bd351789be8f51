//! Continuous motion from a sampled [`Clip`]: smoothing cubic splines for translations and a
//! normalised quaternion spline for rotations, evaluated with first and second derivatives.
//!
//! Method (see `spline.rs` for the scalar spline, Reinsch 1967):
//!
//! - Translations: one natural cubic smoothing spline per component of every joint whose local
//!   translation changes during the clip (the roots of BVH and glTF clips, and any joint with
//!   position channels). Joints whose translation is identical in every frame are stored as a
//!   constant.
//! - Rotations: the samples of each joint are first made hemisphere-consistent (each quaternion
//!   is negated when its dot product with the previous one is negative, so `q` and `−q`, the same
//!   rotation, never meet in one segment). The same spline is fitted to the four components
//!   `p = (x, y, z, w)`, and `q = p / |p|` is the rotation at any time. Derivatives of the
//!   normalisation are analytic: with `r = |p|` and `s = q·ṗ`,
//!   `q̇ = (ṗ − q s) / r` and `q̈ = (p̈ − 2 q̇ s − q ṡ) / r`, `ṡ = q̇·ṗ + q·p̈`.
//!   Angular velocity is `ω = 2 q̇ q*` and angular acceleration `α = 2 q̈ q*` (vector parts;
//!   their scalar parts vanish for a unit `q`). With zero smoothing the curve passes through every
//!   sample exactly (up to rounding), because `p` equals the unit sample there.
//!
//! Frames: like the [`Clip`], every rotation is the joint's local rotation `parent_from_joint`
//! and every translation is in the parent's frame (the world for a root). Angular velocities and
//! accelerations are of the joint relative to its parent, **expressed in the parent's frame**;
//! the same vector in the joint's own frame is `q⁻¹ · ω`.
//!
//! Time runs from 0 at the clip's first frame to [`MotionCurve::duration_s`] at its last, knots
//! one frame apart, so a segment is found by one division. Outside that range the curve holds
//! the end pose with zero velocity and acceleration (the derivatives of the clamped motion).

use glam::{DQuat, DVec3, DVec4};

use crate::Clip;
use crate::spline::{SegmentWeights, UniformSmoother};

/// Smoothing applied by [`MotionCurve::fit`]. Each value is the Reinsch parameter `λ` of the
/// objective `Σ (y_k − g(t_k))² + λ ∫ g''(t)² dt`, in `s³`; `0` interpolates the samples exactly.
///
/// For uniform samples `h` seconds apart the sum approximates `(1/h) ∫ (y − g)² dt`, so the
/// smoothing spline acts roughly as the low-pass filter `1 / (1 + λ h ω⁴)`, whose gain is one
/// half at `f_c = (λ h)^(−¼) / 2π` Hz; [`CurveOptions::with_cutoff_hz`] picks `λ` from that.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveOptions {
    /// `λ` for the quaternion components of every joint rotation, s³ (components are unitless).
    pub rotation_smoothing: f64,
    /// `λ` for the translation components, s³ (squared metres per `m²/s³` of roughness).
    pub translation_smoothing: f64,
}

impl Default for CurveOptions {
    /// No smoothing: the curve interpolates every sample.
    fn default() -> CurveOptions {
        CurveOptions {
            rotation_smoothing: 0.0,
            translation_smoothing: 0.0,
        }
    }
}

impl CurveOptions {
    /// Smoothing for samples `frame_time_s` apart whose gain is about one half at `cutoff_hz`
    /// (the same cutoff for rotations and translations): `λ = 1 / (h (2π f_c)⁴)`.
    pub fn with_cutoff_hz(frame_time_s: f64, cutoff_hz: f64) -> CurveOptions {
        let w = std::f64::consts::TAU * cutoff_hz;
        let lambda = 1.0 / (frame_time_s * w * w * w * w);
        CurveOptions {
            rotation_smoothing: lambda,
            translation_smoothing: lambda,
        }
    }
}

/// Why a [`Clip`] could not become a [`MotionCurve`], or a curve could not be resampled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// The clip has no frames or no joints.
    #[error("the clip has no frames or no joints")]
    Empty,
    /// The frame time (or a requested frame rate) is not a positive finite number.
    #[error("time step {0} s is not a positive finite number")]
    BadTimeStep(f64),
    /// A smoothing parameter is negative or not finite.
    #[error("smoothing parameter {0} is not a non-negative finite number")]
    BadSmoothing(f64),
    /// A sample is not finite or a quaternion has (near) zero length.
    #[error("frame {frame}, joint {joint}: sample is not finite or not a rotation")]
    BadSample {
        /// Frame index.
        frame: usize,
        /// Joint index.
        joint: usize,
    },
    /// The clip's arrays do not hold `num_frames × num_joints` entries.
    #[error("the clip's rotation and translation arrays disagree with its joint count")]
    Shape,
}

/// Local pose of every joint at one instant, with velocities and accelerations: what
/// [`MotionCurve::evaluate_into`] writes. All vectors have one entry per joint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose {
    /// Local rotations `parent_from_joint`, unit quaternions.
    pub rotations: Vec<DQuat>,
    /// Local translations in the parent's frame, metres.
    pub translations: Vec<DVec3>,
    /// Angular velocity of each joint relative to its parent, in the parent's frame, rad/s.
    pub angular_velocities: Vec<DVec3>,
    /// Rate of change of the local translation, in the parent's frame, m/s.
    pub linear_velocities: Vec<DVec3>,
    /// Time derivative of `angular_velocities` (relative to the parent, in its frame), rad/s².
    pub angular_accelerations: Vec<DVec3>,
    /// Second derivative of the local translation, in the parent's frame, m/s².
    pub linear_accelerations: Vec<DVec3>,
}

impl Pose {
    /// A pose of `num_joints` joints at rest (identity rotations, zero everything else).
    pub fn new(num_joints: usize) -> Pose {
        Pose {
            rotations: vec![DQuat::IDENTITY; num_joints],
            translations: vec![DVec3::ZERO; num_joints],
            angular_velocities: vec![DVec3::ZERO; num_joints],
            linear_velocities: vec![DVec3::ZERO; num_joints],
            angular_accelerations: vec![DVec3::ZERO; num_joints],
            linear_accelerations: vec![DVec3::ZERO; num_joints],
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.rotations.len()
    }

    /// True when the pose has no joints.
    pub fn is_empty(&self) -> bool {
        self.rotations.is_empty()
    }

    fn resize(&mut self, n: usize) {
        self.rotations.resize(n, DQuat::IDENTITY);
        self.translations.resize(n, DVec3::ZERO);
        self.angular_velocities.resize(n, DVec3::ZERO);
        self.linear_velocities.resize(n, DVec3::ZERO);
        self.angular_accelerations.resize(n, DVec3::ZERO);
        self.linear_accelerations.resize(n, DVec3::ZERO);
    }
}

/// A continuous, twice-differentiable version of a [`Clip`] (see the module docs for the method
/// and frames). Build with [`MotionCurve::fit`]; evaluate with [`MotionCurve::evaluate_into`].
#[derive(Clone, Debug)]
pub struct MotionCurve {
    frame_time_s: f64,
    num_frames: usize,
    num_joints: usize,
    /// Knot values of the quaternion spline `p = (x, y, z, w)`, `[knot * num_joints + joint]`.
    rot_value: Vec<DVec4>,
    /// Second time derivatives of `p` at the knots, same layout, 1/s².
    rot_second: Vec<DVec4>,
    /// Joints whose translation varies, in index order.
    moving: Vec<usize>,
    /// Knot values of the translation spline, `[knot * moving.len() + m]`, metres.
    trans_value: Vec<DVec3>,
    /// Second derivatives of the translation spline, same layout, m/s².
    trans_second: Vec<DVec3>,
    /// Translation of every joint; the value used for joints not in `moving`, metres.
    const_translation: Vec<DVec3>,
}

/// Below this `|p|` the quaternion spline is taken as degenerate and the nearest knot is used
/// (unreachable for hemisphere-consistent samples in practice: it needs a 90° overshoot).
const MIN_QUATERNION_NORM: f64 = 1e-6;

impl MotionCurve {
    /// Fits a curve to every joint of `clip` with the given smoothing.
    pub fn fit(clip: &Clip, options: &CurveOptions) -> Result<MotionCurve, CurveError> {
        let nj = clip.num_joints;
        let nf = clip.num_frames();
        if nj == 0 || nf == 0 {
            return Err(CurveError::Empty);
        }
        if clip.rotations.len() != nf * nj || clip.translations.len() != nf * nj {
            return Err(CurveError::Shape);
        }
        let h = clip.frame_time_s;
        if !(h.is_finite() && h > 0.0) {
            return Err(CurveError::BadTimeStep(h));
        }
        for lambda in [options.rotation_smoothing, options.translation_smoothing] {
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(CurveError::BadSmoothing(lambda));
            }
        }
        for (i, (q, t)) in clip.rotations.iter().zip(&clip.translations).enumerate() {
            if !q.is_finite() || q.length() < MIN_QUATERNION_NORM || !t.is_finite() {
                return Err(CurveError::BadSample {
                    frame: i / nj,
                    joint: i % nj,
                });
            }
        }

        // Hemisphere-consistent unit samples, frame-major like the clip.
        let mut samples: Vec<DVec4> = Vec::with_capacity(nf * nj);
        for f in 0..nf {
            for j in 0..nj {
                let mut q = DVec4::from(clip.rotation(f, j).normalize());
                if f > 0 && q.dot(samples[(f - 1) * nj + j]) < 0.0 {
                    q = -q;
                }
                samples.push(q);
            }
        }

        let mut y = vec![0.0; nf];
        let mut g = vec![0.0; nf];
        let mut c = vec![0.0; nf];

        let rot_fit = UniformSmoother::new(nf, h, options.rotation_smoothing);
        let mut rot_value = vec![DVec4::ZERO; nf * nj];
        let mut rot_second = vec![DVec4::ZERO; nf * nj];
        for j in 0..nj {
            for axis in 0..4 {
                for f in 0..nf {
                    y[f] = samples[f * nj + j][axis];
                }
                rot_fit.fit(&y, &mut g, &mut c);
                for f in 0..nf {
                    rot_value[f * nj + j][axis] = g[f];
                    rot_second[f * nj + j][axis] = c[f];
                }
            }
        }

        let const_translation: Vec<DVec3> = clip.frame_translations(0).to_vec();
        let moving: Vec<usize> = (0..nj)
            .filter(|&j| (1..nf).any(|f| clip.translation(f, j) != const_translation[j]))
            .collect();
        let nm = moving.len();
        let trans_fit = UniformSmoother::new(nf, h, options.translation_smoothing);
        let mut trans_value = vec![DVec3::ZERO; nf * nm];
        let mut trans_second = vec![DVec3::ZERO; nf * nm];
        for (m, &j) in moving.iter().enumerate() {
            for axis in 0..3 {
                for f in 0..nf {
                    y[f] = clip.translation(f, j)[axis];
                }
                trans_fit.fit(&y, &mut g, &mut c);
                for f in 0..nf {
                    trans_value[f * nm + m][axis] = g[f];
                    trans_second[f * nm + m][axis] = c[f];
                }
            }
        }

        Ok(MotionCurve {
            frame_time_s: h,
            num_frames: nf,
            num_joints: nj,
            rot_value,
            rot_second,
            moving,
            trans_value,
            trans_second,
            const_translation,
        })
    }

    /// Number of joints.
    pub fn num_joints(&self) -> usize {
        self.num_joints
    }

    /// Number of knots (the frames of the fitted clip).
    pub fn num_knots(&self) -> usize {
        self.num_frames
    }

    /// Seconds between knots (the fitted clip's frame time).
    pub fn knot_spacing_s(&self) -> f64 {
        self.frame_time_s
    }

    /// Length of the curve in seconds: time runs from 0 (first frame) to this (last frame).
    pub fn duration_s(&self) -> f64 {
        (self.num_frames - 1) as f64 * self.frame_time_s
    }

    /// Joints whose translation varies (and is splined); the others hold a constant.
    pub fn moving_joints(&self) -> &[usize] {
        &self.moving
    }

    /// A pose sized for this curve, to pass to [`MotionCurve::evaluate_into`].
    pub fn new_pose(&self) -> Pose {
        Pose::new(self.num_joints)
    }

    /// The pose, velocities and accelerations at `t` seconds (a new [`Pose`]).
    pub fn evaluate(&self, t: f64) -> Pose {
        let mut pose = self.new_pose();
        self.evaluate_into(t, &mut pose);
        pose
    }

    /// Writes the pose, velocities and accelerations at `t` seconds into `pose`, O(joints), with
    /// no allocation once `pose` has [`MotionCurve::num_joints`] entries (it is resized
    /// otherwise). `t` is clamped to `[0, duration_s]`; outside it (and for a NaN `t`, taken as 0)
    /// velocities and accelerations are zero.
    pub fn evaluate_into(&self, t: f64, pose: &mut Pose) {
        let nj = self.num_joints;
        if pose.len() != nj || pose.translations.len() != nj {
            pose.resize(nj);
        }
        let (k, w, moving) = self.locate(t);
        let (v, d1, d2) = (w.value, w.first, w.second);

        let r0 = &self.rot_value[k * nj..];
        let c0 = &self.rot_second[k * nj..];
        let (r1, c1) = if self.num_frames > 1 {
            (
                &self.rot_value[(k + 1) * nj..],
                &self.rot_second[(k + 1) * nj..],
            )
        } else {
            (r0, c0)
        };
        for j in 0..nj {
            let (a, b, ca, cb) = (r0[j], r1[j], c0[j], c1[j]);
            let p = v[0] * a + v[1] * b + v[2] * ca + v[3] * cb;
            let r = p.length();
            if r < MIN_QUATERNION_NORM || !moving {
                let p = if r < MIN_QUATERNION_NORM {
                    if v[1] > 0.5 { b } else { a }
                } else {
                    p
                };
                pose.rotations[j] = DQuat::from_vec4(p.normalize_or(DVec4::W));
                pose.angular_velocities[j] = DVec3::ZERO;
                pose.angular_accelerations[j] = DVec3::ZERO;
                continue;
            }
            let pd = d1[0] * a + d1[1] * b + d1[2] * ca + d1[3] * cb;
            let pdd = d2[2] * ca + d2[3] * cb;
            let inv_r = 1.0 / r;
            let q = p * inv_r;
            let s = q.dot(pd);
            let qd = (pd - q * s) * inv_r;
            let sd = qd.dot(pd) + q.dot(pdd);
            let qdd = (pdd - 2.0 * s * qd - sd * q) * inv_r;
            let q = DQuat::from_vec4(q);
            let conj = q.conjugate();
            pose.rotations[j] = q;
            pose.angular_velocities[j] = 2.0 * vector_part(DQuat::from_vec4(qd) * conj);
            pose.angular_accelerations[j] = 2.0 * vector_part(DQuat::from_vec4(qdd) * conj);
        }

        pose.translations.copy_from_slice(&self.const_translation);
        pose.linear_velocities.fill(DVec3::ZERO);
        pose.linear_accelerations.fill(DVec3::ZERO);
        let nm = self.moving.len();
        if nm == 0 {
            return;
        }
        let k1 = if self.num_frames > 1 { k + 1 } else { k };
        let (t0, t1) = (&self.trans_value[k * nm..], &self.trans_value[k1 * nm..]);
        let (s0, s1) = (&self.trans_second[k * nm..], &self.trans_second[k1 * nm..]);
        for (m, &j) in self.moving.iter().enumerate() {
            let (a, b, ca, cb) = (t0[m], t1[m], s0[m], s1[m]);
            pose.translations[j] = v[0] * a + v[1] * b + v[2] * ca + v[3] * cb;
            if moving {
                pose.linear_velocities[j] = d1[0] * a + d1[1] * b + d1[2] * ca + d1[3] * cb;
                pose.linear_accelerations[j] = d2[2] * ca + d2[3] * cb;
            }
        }
    }

    /// Segment index, its weights at `t`, and whether `t` lies inside the curve's time range
    /// (outside, derivatives are zero).
    fn locate(&self, t: f64) -> (usize, SegmentWeights, bool) {
        let h = self.frame_time_s;
        if self.num_frames < 2 {
            return (0, SegmentWeights::at(0.0, h), false);
        }
        let last = self.num_frames - 2;
        let s = t / h;
        if s.is_nan() || s < 0.0 {
            return (0, SegmentWeights::at(0.0, h), false);
        }
        if s > (last + 1) as f64 {
            return (last, SegmentWeights::at(h, h), false);
        }
        // Truncation toward zero is floor here (s ≥ 0); the last knot belongs to the last segment.
        let k = (s as usize).min(last);
        let a = (t - k as f64 * h).clamp(0.0, h);
        (k, SegmentWeights::at(a, h), true)
    }

    /// Samples the curve every `1 / frame_rate_hz` seconds from 0 to [`MotionCurve::duration_s`]
    /// (the last frame at or before the end, within 1e-6 of a frame) into a new [`Clip`].
    pub fn resample(&self, frame_rate_hz: f64) -> Result<Clip, CurveError> {
        if !(frame_rate_hz.is_finite() && frame_rate_hz > 0.0) {
            return Err(CurveError::BadTimeStep(1.0 / frame_rate_hz));
        }
        let dt = 1.0 / frame_rate_hz;
        let frames = (self.duration_s() * frame_rate_hz + 1e-6).floor() as usize + 1;
        let nj = self.num_joints;
        let mut clip = Clip {
            frame_time_s: dt,
            num_joints: nj,
            rotations: Vec::with_capacity(frames * nj),
            translations: Vec::with_capacity(frames * nj),
        };
        let mut pose = self.new_pose();
        for f in 0..frames {
            self.evaluate_into((f as f64 * dt).min(self.duration_s()), &mut pose);
            clip.rotations.extend_from_slice(&pose.rotations);
            clip.translations.extend_from_slice(&pose.translations);
        }
        Ok(clip)
    }
}

fn vector_part(q: DQuat) -> DVec3 {
    DVec3::new(q.x, q.y, q.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip_of(rotations: Vec<DQuat>, translations: Vec<DVec3>, h: f64) -> Clip {
        Clip {
            frame_time_s: h,
            num_joints: 1,
            rotations,
            translations,
        }
    }

    #[test]
    fn sign_alternating_samples_are_made_consistent() -> Result<(), CurveError> {
        // Regression: q and −q in adjacent frames put |p| ≈ 0 mid-segment and the normalised
        // rotation spins wildly; the hemisphere pass must negate every other sample.
        let n = 20;
        let rot: Vec<DQuat> = (0..n)
            .map(|k| {
                let q = DQuat::from_rotation_y(0.05 * k as f64);
                if k % 2 == 1 { -q } else { q }
            })
            .collect();
        let c = clip_of(rot, vec![DVec3::ZERO; n], 0.1);
        let curve = MotionCurve::fit(&c, &CurveOptions::default())?;
        for i in 0..(n - 1) * 4 {
            let t = i as f64 * 0.025;
            let q = curve.evaluate(t).rotations[0];
            let expected = DQuat::from_rotation_y(0.05 * t / 0.1);
            assert!(q.angle_between(expected) < 1e-3, "t = {t}");
        }
        Ok(())
    }

    #[test]
    fn outside_the_range_the_end_pose_is_held_at_rest() -> Result<(), CurveError> {
        let rot: Vec<DQuat> = (0..5)
            .map(|k| DQuat::from_rotation_x(0.2 * k as f64))
            .collect();
        let tr: Vec<DVec3> = (0..5).map(|k| DVec3::X * k as f64).collect();
        let curve = MotionCurve::fit(&clip_of(rot, tr, 0.5), &CurveOptions::default())?;
        let after = curve.evaluate(10.0);
        assert!(after.rotations[0].angle_between(DQuat::from_rotation_x(0.8)) < 1e-12);
        assert!((after.translations[0] - DVec3::X * 4.0).length() < 1e-12);
        assert_eq!(after.angular_velocities[0], DVec3::ZERO);
        assert_eq!(after.linear_velocities[0], DVec3::ZERO);
        let before = curve.evaluate(-1.0);
        assert!(before.rotations[0].angle_between(DQuat::IDENTITY) < 1e-12);
        assert_eq!(curve.evaluate(f64::NAN).translations[0], DVec3::ZERO);
        Ok(())
    }

    #[test]
    fn single_frame_and_bad_input() -> Result<(), CurveError> {
        let c = clip_of(
            vec![DQuat::from_rotation_z(1.0)],
            vec![DVec3::Y],
            1.0 / 30.0,
        );
        let curve = MotionCurve::fit(&c, &CurveOptions::default())?;
        let p = curve.evaluate(0.3);
        assert!(p.rotations[0].angle_between(DQuat::from_rotation_z(1.0)) < 1e-12);
        assert_eq!(curve.resample(60.0)?.num_frames(), 1);
        let bad = clip_of(
            vec![DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0)],
            vec![DVec3::Y],
            0.1,
        );
        assert_eq!(
            MotionCurve::fit(&bad, &CurveOptions::default()).err(),
            Some(CurveError::BadSample { frame: 0, joint: 0 })
        );
        let empty = clip_of(vec![], vec![], 0.1);
        assert_eq!(
            MotionCurve::fit(&empty, &CurveOptions::default()).err(),
            Some(CurveError::Empty)
        );
        let opts = CurveOptions {
            rotation_smoothing: -1.0,
            translation_smoothing: 0.0,
        };
        assert!(MotionCurve::fit(&c, &opts).is_err());
        assert!(curve.resample(0.0).is_err());
        Ok(())
    }
}
