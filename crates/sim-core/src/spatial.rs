//! Spatial vector algebra — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 2.
//!
//! Spatial vectors are (angular, linear). [`Motion`] (velocities, accelerations, joint axes)
//! and [`Force`] (forces, momenta) are distinct types so that the duality between them is
//! checked by the compiler. [`SpatialInertia`] is a symmetric 6×6 map from motion to force,
//! kept as three 3×3 blocks so that rigid and articulated inertias share one type.
//! [`Transform`] is the rigid transform users see (quaternion + translation);
//! [`SpatialTransform`] is its Plücker form (rotation matrix + translation) used inside the
//! algorithms, where matrix-vector products are cheaper than quaternion rotations.

use glam::{DMat3, DQuat, DVec3};

/// Skew-symmetric cross-product matrix: `skew(a) * b == a.cross(b)`.
pub fn skew(a: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, a.z, -a.y),
        DVec3::new(-a.z, 0.0, a.x),
        DVec3::new(a.y, -a.x, 0.0),
    )
}

/// A spatial motion vector: angular part (rad/s or rad/s²) and linear part (m/s or m/s²) of
/// the velocity of the point at the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part, rad/s (or rad/s² for accelerations).
    pub angular: DVec3,
    /// Linear part at the frame origin, m/s (or m/s²).
    pub linear: DVec3,
}

/// A spatial force vector: moment about the frame origin (N·m) and force (N).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the frame origin, N·m (or N·m·s for momenta).
    pub angular: DVec3,
    /// Force, N (or N·s for momenta).
    pub linear: DVec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Self = Self {
        angular: DVec3::ZERO,
        linear: DVec3::ZERO,
    };

    /// Builds a motion from its angular (rad/s) and linear (m/s) parts.
    pub const fn new(angular: DVec3, linear: DVec3) -> Self {
        Self { angular, linear }
    }

    /// Spatial cross product for motions, `self ×ₘ m` (Featherstone eq. 2.31).
    #[inline]
    pub fn cross_motion(self, m: Motion) -> Motion {
        Motion {
            angular: self.angular.cross(m.angular),
            linear: self.angular.cross(m.linear) + self.linear.cross(m.angular),
        }
    }

    /// Spatial cross product for forces, `self ×* f` (Featherstone eq. 2.32).
    #[inline]
    pub fn cross_force(self, f: Force) -> Force {
        Force {
            angular: self.angular.cross(f.angular) + self.linear.cross(f.linear),
            linear: self.angular.cross(f.linear),
        }
    }

    /// Power `self · f` (W for a velocity against a force).
    #[inline]
    pub fn dot(self, f: Force) -> f64 {
        self.angular.dot(f.angular) + self.linear.dot(f.linear)
    }

    /// Velocity (m/s) of the point `p` (same frame) moving with this motion.
    #[inline]
    pub fn point_velocity(self, p: DVec3) -> DVec3 {
        self.linear + self.angular.cross(p)
    }

    /// Component `i` (0..3 angular, 3..6 linear).
    #[inline]
    pub fn get(self, i: usize) -> f64 {
        if i < 3 {
            self.angular[i]
        } else {
            self.linear[i - 3]
        }
    }

    /// Scales both parts by `s`.
    #[inline]
    pub fn scale(self, s: f64) -> Motion {
        Motion {
            angular: self.angular * s,
            linear: self.linear * s,
        }
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Self = Self {
        angular: DVec3::ZERO,
        linear: DVec3::ZERO,
    };

    /// Builds a force from its moment (N·m) and force (N).
    pub const fn new(angular: DVec3, linear: DVec3) -> Self {
        Self { angular, linear }
    }

    /// The spatial force of `force` (N) acting at point `p` (m), both in the same frame.
    #[inline]
    pub fn at_point(force: DVec3, p: DVec3) -> Force {
        Force {
            angular: p.cross(force),
            linear: force,
        }
    }

    /// Component `i` (0..3 moment, 3..6 force).
    #[inline]
    pub fn get(self, i: usize) -> f64 {
        if i < 3 {
            self.angular[i]
        } else {
            self.linear[i - 3]
        }
    }

    /// Scales both parts by `s`.
    #[inline]
    pub fn scale(self, s: f64) -> Force {
        Force {
            angular: self.angular * s,
            linear: self.linear * s,
        }
    }
}

macro_rules! impl_vec_ops {
    ($t:ty) => {
        impl core::ops::Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                Self {
                    angular: self.angular + o.angular,
                    linear: self.linear + o.linear,
                }
            }
        }
        impl core::ops::Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                Self {
                    angular: self.angular - o.angular,
                    linear: self.linear - o.linear,
                }
            }
        }
        impl core::ops::Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                Self {
                    angular: -self.angular,
                    linear: -self.linear,
                }
            }
        }
        impl core::ops::AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.angular += o.angular;
                self.linear += o.linear;
            }
        }
        impl core::ops::SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.angular -= o.angular;
                self.linear -= o.linear;
            }
        }
    };
}
impl_vec_ops!(Motion);
impl_vec_ops!(Force);

/// A symmetric spatial inertia (rigid or articulated) mapping motion to force:
/// `angular = ang_ang·ω + ang_lin·v`, `linear = ang_linᵀ·ω + lin_lin·v`.
/// Units: kg·m² (ang_ang), kg·m (ang_lin), kg (lin_lin).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpatialInertia {
    /// Upper-left block (symmetric), kg·m².
    pub ang_ang: DMat3,
    /// Upper-right block, kg·m; the lower-left block is its transpose.
    pub ang_lin: DMat3,
    /// Lower-right block (symmetric), kg.
    pub lin_lin: DMat3,
}

impl SpatialInertia {
    /// The zero inertia.
    pub const ZERO: Self = Self {
        ang_ang: DMat3::ZERO,
        ang_lin: DMat3::ZERO,
        lin_lin: DMat3::ZERO,
    };

    /// Inertia of a rigid body about its frame origin: mass (kg), centre of mass (m, body
    /// frame) and rotational inertia about the centre of mass (kg·m², body axes).
    pub fn rigid(mass: f64, com: DVec3, inertia_at_com: DMat3) -> Self {
        let cx = skew(com);
        Self {
            ang_ang: inertia_at_com - cx * cx * mass,
            ang_lin: cx * mass,
            lin_lin: DMat3::from_diagonal(DVec3::splat(mass)),
        }
    }

    /// `self · m`.
    #[inline]
    pub fn mul_motion(&self, m: Motion) -> Force {
        Force {
            angular: self.ang_ang * m.angular + self.ang_lin * m.linear,
            linear: transpose_mul(&self.ang_lin, m.angular) + self.lin_lin * m.linear,
        }
    }

    /// `self · m` for a motion with zero linear part (a rotation axis), at half the cost.
    #[inline]
    pub fn mul_angular(&self, angular: DVec3) -> Force {
        Force {
            angular: self.ang_ang * angular,
            linear: transpose_mul(&self.ang_lin, angular),
        }
    }

    /// Column `j` of the 6×6 matrix, `self · e_j` (0..3 angular, 3..6 linear unit motions).
    #[inline]
    pub fn column(&self, j: usize) -> Force {
        if j < 3 {
            let b = &self.ang_lin;
            Force {
                angular: self.ang_ang.col(j),
                linear: DVec3::new(b.x_axis[j], b.y_axis[j], b.z_axis[j]),
            }
        } else {
            Force {
                angular: self.ang_lin.col(j - 3),
                linear: self.lin_lin.col(j - 3),
            }
        }
    }

    /// `self · s`, taking the cheaper path when `s` is a pure rotation (joint axes usually are).
    #[inline]
    pub fn mul_axis(&self, s: Motion) -> Force {
        if s.linear == DVec3::ZERO {
            self.mul_angular(s.angular)
        } else {
            self.mul_motion(s)
        }
    }

    /// Subtracts the rank-one update `a·bᵀ·s` where `a`, `b` are forces (as 6-vectors), used by
    /// ABA for `IA − U D⁻¹ Uᵀ`. Only the three stored blocks are touched.
    #[inline]
    pub fn sub_outer(&mut self, a: Force, b: Force, s: f64) {
        self.ang_ang -= outer(a.angular, b.angular * s);
        self.ang_lin -= outer(a.angular, b.linear * s);
        self.lin_lin -= outer(a.linear, b.linear * s);
    }
}

impl core::ops::AddAssign for SpatialInertia {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.ang_ang += o.ang_ang;
        self.ang_lin += o.ang_lin;
        self.lin_lin += o.lin_lin;
    }
}

/// `mᵀ v` without forming the transpose.
#[inline]
pub fn transpose_mul(m: &DMat3, v: DVec3) -> DVec3 {
    DVec3::new(m.x_axis.dot(v), m.y_axis.dot(v), m.z_axis.dot(v))
}

/// `E M Eᵀ` for a symmetric `M`: the upper triangle from `E M`, mirrored.
#[inline]
pub(crate) fn rotate_symmetric(e: &DMat3, m: &DMat3) -> DMat3 {
    let em = *e * *m;
    // Row r of E M dotted with row s of E.
    let (r0, r1, r2) = (em.row(0), em.row(1), em.row(2));
    let (e0, e1, e2) = (e.row(0), e.row(1), e.row(2));
    let (xx, xy, xz) = (r0.dot(e0), r0.dot(e1), r0.dot(e2));
    let (yy, yz, zz) = (r1.dot(e1), r1.dot(e2), r2.dot(e2));
    DMat3::from_cols(
        DVec3::new(xx, xy, xz),
        DVec3::new(xy, yy, yz),
        DVec3::new(xz, yz, zz),
    )
}

/// `[p]× M`: the columns `p × M_j`.
#[inline]
fn cross_columns(p: DVec3, m: &DMat3) -> DMat3 {
    DMat3::from_cols(p.cross(m.x_axis), p.cross(m.y_axis), p.cross(m.z_axis))
}

/// Outer product `a bᵀ`.
#[inline]
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// A rigid transform `a_from_b`: `p_in_a = rotation * p_in_b + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation from b-axes to a-axes (unit quaternion).
    pub rotation: DQuat,
    /// Position of b's origin in a, m.
    pub translation: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// Builds a transform from a rotation and a translation (m).
    pub const fn new(rotation: DQuat, translation: DVec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation (m).
    pub const fn from_translation(translation: DVec3) -> Self {
        Self {
            rotation: DQuat::IDENTITY,
            translation,
        }
    }

    /// A pure rotation.
    pub const fn from_rotation(rotation: DQuat) -> Self {
        Self {
            rotation,
            translation: DVec3::ZERO,
        }
    }

    /// Maps a point from b to a.
    #[inline]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// Maps a direction from b to a.
    #[inline]
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// The inverse transform `b_from_a`.
    #[inline]
    pub fn inverse(&self) -> Self {
        let r = self.rotation.inverse();
        Self {
            rotation: r,
            translation: -(r * self.translation),
        }
    }
}

impl core::ops::Mul for Transform {
    type Output = Transform;
    /// Composition: `a_from_b * b_from_c = a_from_c`.
    #[inline]
    fn mul(self, o: Transform) -> Transform {
        Transform {
            rotation: self.rotation * o.rotation,
            translation: self.rotation * o.translation + self.translation,
        }
    }
}

impl core::ops::Mul<DVec3> for Transform {
    type Output = DVec3;
    #[inline]
    fn mul(self, p: DVec3) -> DVec3 {
        self.transform_point(p)
    }
}

/// Plücker form of a rigid transform `a_from_b`: `rot` maps b-axes to a-axes, `pos` is b's
/// origin in a (m). Applies to motions, forces and inertias (Featherstone §2.8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialTransform {
    /// Rotation from b-axes to a-axes.
    pub rot: DMat3,
    /// Position of b's origin in a, m.
    pub pos: DVec3,
}

impl Default for SpatialTransform {
    fn default() -> Self {
        Self {
            rot: DMat3::IDENTITY,
            pos: DVec3::ZERO,
        }
    }
}

impl From<Transform> for SpatialTransform {
    fn from(t: Transform) -> Self {
        Self {
            rot: DMat3::from_quat(t.rotation),
            pos: t.translation,
        }
    }
}

impl SpatialTransform {
    /// Motion in b-coordinates to a-coordinates.
    #[inline]
    pub fn apply_motion(&self, m: Motion) -> Motion {
        let w = self.rot * m.angular;
        Motion {
            angular: w,
            linear: self.rot * m.linear + self.pos.cross(w),
        }
    }

    /// Motion in a-coordinates to b-coordinates.
    #[inline]
    pub fn inv_apply_motion(&self, m: Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion {
            angular: rt * m.angular,
            linear: rt * (m.linear - self.pos.cross(m.angular)),
        }
    }

    /// Force in b-coordinates to a-coordinates.
    #[inline]
    pub fn apply_force(&self, f: Force) -> Force {
        let lin = self.rot * f.linear;
        Force {
            angular: self.rot * f.angular + self.pos.cross(lin),
            linear: lin,
        }
    }

    /// Force in a-coordinates to b-coordinates.
    #[inline]
    pub fn inv_apply_force(&self, f: Force) -> Force {
        let rt = self.rot.transpose();
        Force {
            angular: rt * (f.angular - self.pos.cross(f.linear)),
            linear: rt * f.linear,
        }
    }

    /// Inertia in b-coordinates to a-coordinates: `X* I X⁻¹`.
    #[inline]
    pub fn apply_inertia(&self, i: &SpatialInertia) -> SpatialInertia {
        let e = self.rot;
        let a = rotate_symmetric(&e, &i.ang_ang);
        let b = e * i.ang_lin * e.transpose();
        let c = rotate_symmetric(&e, &i.lin_lin);
        // Shift to a's origin: with rx = [pos]×, A' = A − B rx + rx Bᵀ − rx C rx (and
        // rx Bᵀ = −(B rx)ᵀ), B' = B + rx C. Products with rx are cross products: rx M has the
        // columns pos × M_j, and M rx = −(rx Mᵀ)ᵀ.
        let p = self.pos;
        let rxc = cross_columns(p, &c);
        let b_rx = -cross_columns(p, &b.transpose()).transpose();
        // rx C rx is symmetric; rx (rx C)ᵀ = rx C rxᵀ = −rx C rx.
        let rxc_rx = -cross_columns(p, &rxc.transpose());
        SpatialInertia {
            ang_ang: a - b_rx - b_rx.transpose() - rxc_rx,
            ang_lin: b + rxc,
            lin_lin: c,
        }
    }

    /// Composition `a_from_b * b_from_c`.
    #[inline]
    pub fn compose(&self, o: &SpatialTransform) -> SpatialTransform {
        SpatialTransform {
            rot: self.rot * o.rot,
            pos: self.rot * o.pos + self.pos,
        }
    }
}

/// Quaternion exponential: the rotation by the rotation vector `w` (rad).
#[inline]
pub fn quat_exp(w: DVec3) -> DQuat {
    let angle = w.length();
    if angle < SERIES_ANGLE {
        // A step's rotation is small: sin(θ/2)/θ and cos(θ/2) from their series, to below
        // an ulp (the next terms are θ⁸/92897280 and θ⁸/10321920), without sin, cos and a
        // division; smooth through zero.
        let a2 = angle * angle;
        let half_sinc = 0.5 + a2 * (-1.0 / 48.0 + a2 * (1.0 / 3840.0 - a2 / 645_120.0));
        let cos = 1.0 + a2 * (-1.0 / 8.0 + a2 * (1.0 / 384.0 - a2 / 46_080.0));
        let v = w * half_sinc;
        DQuat::from_xyzw(v.x, v.y, v.z, cos).normalize()
    } else {
        DQuat::from_axis_angle(w / angle, angle)
    }
}

/// Quaternion logarithm: the rotation vector (rad) of `q`, taking the short way round.
#[inline]
pub fn quat_log(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-10 {
        v * 2.0
    } else if s < SERIES_ANGLE * q.w {
        // A small rotation (a servo's error): atan(r)/r for r = s/w < 0.05 from its series,
        // to below an ulp (the next term is r¹²/13), without atan2.
        let r = s / q.w;
        let r2 = r * r;
        let atan_over_r = 1.0
            + r2 * (-1.0 / 3.0
                + r2 * (1.0 / 5.0 + r2 * (-1.0 / 7.0 + r2 * (1.0 / 9.0 - r2 / 11.0))));
        v * (2.0 * atan_over_r / q.w)
    } else {
        v * (2.0 * s.atan2(q.w) / s)
    }
}

/// Below this angle (rad) [`quat_exp`] and [`quat_log`] use series instead of trigonometry.
const SERIES_ANGLE: f64 = 0.05;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_transform_matches_power_invariance() {
        let x = SpatialTransform {
            rot: DMat3::from_quat(DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1)),
            pos: DVec3::new(0.2, -0.4, 0.9),
        };
        let i = SpatialInertia::rigid(
            2.0,
            DVec3::new(0.1, 0.2, -0.3),
            DMat3::from_diagonal(DVec3::new(0.3, 0.4, 0.5)),
        );
        let m_b = Motion::new(DVec3::new(0.5, -1.0, 2.0), DVec3::new(1.0, 0.3, -0.2));
        // Kinetic energy is frame independent.
        let e_b = m_b.dot(i.mul_motion(m_b));
        let ia = x.apply_inertia(&i);
        let m_a = x.apply_motion(m_b);
        let e_a = m_a.dot(ia.mul_motion(m_a));
        assert!((e_a - e_b).abs() < 1e-12 * e_b.abs(), "{e_a} {e_b}");
        // Force transform is consistent with inertia transform.
        let f = x.apply_force(i.mul_motion(m_b));
        let f2 = ia.mul_motion(m_a);
        assert!((f.angular - f2.angular).length() < 1e-12);
        assert!((f.linear - f2.linear).length() < 1e-12);
        let back = x.inv_apply_motion(m_a);
        assert!((back.angular - m_b.angular).length() < 1e-12);
        assert!((back.linear - m_b.linear).length() < 1e-12);
    }

    #[test]
    fn quat_log_inverts_exp() {
        let w = DVec3::new(0.4, -1.2, 0.7);
        assert!((quat_log(quat_exp(w)) - w).length() < 1e-12);
        let small = DVec3::new(1e-10, 0.0, -2e-10);
        assert!((quat_log(quat_exp(small)) - small).length() < 1e-18);
    }

    #[test]
    fn the_small_angle_series_match_the_trigonometric_forms_to_an_ulp() {
        // Axes in every octant, angles from 1e-7 rad to past the series' range.
        let (mut worst_exp, mut worst_log) = (0.0_f64, 0.0_f64);
        for i in 0..2000 {
            let u = i as f64;
            let axis = DVec3::new(
                (0.37 * u).sin(),
                (0.71 * u + 1.0).cos(),
                (1.3 * u).sin() - 0.2,
            )
            .normalize();
            let angle = 1e-7 * 1.01_f64.powi(i % 1600);
            let w = axis * angle;
            let q = quat_exp(w);
            let reference = DQuat::from_axis_angle(axis, angle);
            let d = (glam::DVec4::from(q) - glam::DVec4::from(reference))
                .abs()
                .max_element();
            worst_exp = worst_exp.max(d);
            let back = quat_log(reference);
            let exact = {
                let v = DVec3::new(reference.x, reference.y, reference.z);
                v * (2.0 * v.length().atan2(reference.w) / v.length())
            };
            worst_log = worst_log.max((back - exact).length() / angle);
        }
        eprintln!("worst: exp {worst_exp:e}, log {worst_log:e} (relative to the angle)");
        assert!(worst_exp < 4.0 * f64::EPSILON, "exp: {worst_exp:e}");
        assert!(worst_log < 4.0 * f64::EPSILON, "log: {worst_log:e}");
    }
}
