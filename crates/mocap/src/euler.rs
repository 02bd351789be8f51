//! Euler angles in the six Tait–Bryan orders, to and from quaternions.
//!
//! An order names the axes left to right as the rotations are multiplied: `ZXY` is
//! `R = Rz(a) · Rx(b) · Ry(c)` (intrinsic: rotate about Z, then about the new X, then the new Y).
//! That is how BVH channel lists read (`Zrotation Xrotation Yrotation`). The decomposition follows
//! Shoemake, "Euler angle conversion", Graphics Gems IV (1994), made robust near gimbal lock by
//! taking each later angle from the residual rotation.

use glam::{DMat3, DQuat};

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// X.
    X,
    /// Y.
    Y,
    /// Z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The axis with index `i` (0, 1 or 2; larger values give Z).
    pub fn from_index(i: usize) -> Axis {
        match i {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        }
    }

    /// The rotation by `angle_rad` radians about this axis.
    pub fn rotation(self, angle_rad: f64) -> DQuat {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        self.quat_from_half_sin_cos(s, c)
    }

    /// The rotation whose half-angle has sine `s` and cosine `c`.
    #[inline(always)]
    pub(crate) fn quat_from_half_sin_cos(self, s: f64, c: f64) -> DQuat {
        match self {
            Axis::X => DQuat::from_xyzw(s, 0.0, 0.0, c),
            Axis::Y => DQuat::from_xyzw(0.0, s, 0.0, c),
            Axis::Z => DQuat::from_xyzw(0.0, 0.0, s, c),
        }
    }
}

/// The order of three Euler rotations, leftmost outermost (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EulerOrder {
    /// `Rx · Ry · Rz`.
    XYZ,
    /// `Rx · Rz · Ry`.
    XZY,
    /// `Ry · Rx · Rz`.
    YXZ,
    /// `Ry · Rz · Rx`.
    YZX,
    /// `Rz · Rx · Ry`.
    ZXY,
    /// `Rz · Ry · Rx`.
    ZYX,
}

impl EulerOrder {
    /// All six orders.
    pub const ALL: [EulerOrder; 6] = [
        EulerOrder::XYZ,
        EulerOrder::XZY,
        EulerOrder::YXZ,
        EulerOrder::YZX,
        EulerOrder::ZXY,
        EulerOrder::ZYX,
    ];

    /// The three axes, leftmost first.
    pub fn axes(self) -> [Axis; 3] {
        use Axis::*;
        match self {
            EulerOrder::XYZ => [X, Y, Z],
            EulerOrder::XZY => [X, Z, Y],
            EulerOrder::YXZ => [Y, X, Z],
            EulerOrder::YZX => [Y, Z, X],
            EulerOrder::ZXY => [Z, X, Y],
            EulerOrder::ZYX => [Z, Y, X],
        }
    }

    /// The order with these axes, if they are three distinct axes.
    pub fn from_axes(axes: [Axis; 3]) -> Option<EulerOrder> {
        EulerOrder::ALL.into_iter().find(|o| o.axes() == axes)
    }

    /// The same rotations multiplied in reverse: `XYZ` ↔ `ZYX`. An order applied in fixed
    /// (extrinsic) axes first-to-last equals the reverse order applied intrinsically.
    pub fn reversed(self) -> EulerOrder {
        let [a, b, c] = self.axes();
        EulerOrder::from_axes([c, b, a]).unwrap_or(self)
    }

    /// Parses `"XYZ"`-style text (case-insensitive).
    pub fn from_name(name: &str) -> Option<EulerOrder> {
        let b = name.as_bytes();
        if b.len() != 3 {
            return None;
        }
        let axis = |c: u8| match c.to_ascii_uppercase() {
            b'X' => Some(Axis::X),
            b'Y' => Some(Axis::Y),
            b'Z' => Some(Axis::Z),
            _ => None,
        };
        EulerOrder::from_axes([axis(b[0])?, axis(b[1])?, axis(b[2])?])
    }

    /// `R = R_a(angles[0]) · R_b(angles[1]) · R_c(angles[2])`, angles in radians.
    pub fn to_quat(self, angles_rad: [f64; 3]) -> DQuat {
        let [a, b, c] = self.axes();
        a.rotation(angles_rad[0]) * b.rotation(angles_rad[1]) * c.rotation(angles_rad[2])
    }

    /// [`EulerOrder::to_quat`] for angles in degrees (see [`EulerOrder::quat_from_half_sin_cos`]).
    #[cfg(test)]
    pub(crate) fn to_quat_deg(self, a_deg: f64, b_deg: f64, c_deg: f64) -> DQuat {
        let (s1, c1) = sin_cos_deg(0.5 * a_deg);
        let (s2, c2) = sin_cos_deg(0.5 * b_deg);
        let (s3, c3) = sin_cos_deg(0.5 * c_deg);
        self.quat_from_half_sin_cos([s1, s2, s3], [c1, c2, c3])
    }

    /// The rotation from the sines `s` and cosines `c` of the three half-angles, in closed form:
    /// with σ = ±1 the order's parity (`e_i e_j = σ e_k`), `(c1 + s1 e_i)(c2 + s2 e_j)(c3 + s3 e_k)`
    /// expands to `w = c1c2c3 − σ s1s2s3`, `q_i = s1c2c3 + σ c1s2s3`, `q_j = c1s2c3 − σ s1c2s3`,
    /// `q_k = c1c2s3 + σ s1s2c3`.
    #[inline(always)]
    pub(crate) fn quat_from_half_sin_cos(self, s: [f64; 3], c: [f64; 3]) -> DQuat {
        let [s1, s2, s3] = s;
        let [c1, c2, c3] = c;
        let (c1c2, s1s2, c1s2, s1c2) = (c1 * c2, s1 * s2, c1 * s2, s1 * c2);
        let w0 = c1c2 * c3;
        let w1 = s1s2 * s3;
        let i0 = s1c2 * c3;
        let i1 = c1s2 * s3;
        let j0 = c1s2 * c3;
        let j1 = s1c2 * s3;
        let k0 = c1c2 * s3;
        let k1 = s1s2 * c3;
        // Cyclic orders (σ = +1), then the others (σ = −1); components placed by axis.
        match self {
            EulerOrder::XYZ => DQuat::from_xyzw(i0 + i1, j0 - j1, k0 + k1, w0 - w1),
            EulerOrder::YZX => DQuat::from_xyzw(k0 + k1, i0 + i1, j0 - j1, w0 - w1),
            EulerOrder::ZXY => DQuat::from_xyzw(j0 - j1, k0 + k1, i0 + i1, w0 - w1),
            EulerOrder::XZY => DQuat::from_xyzw(i0 - i1, k0 - k1, j0 + j1, w0 + w1),
            EulerOrder::YXZ => DQuat::from_xyzw(j0 + j1, i0 - i1, k0 - k1, w0 + w1),
            EulerOrder::ZYX => DQuat::from_xyzw(k0 - k1, j0 + j1, i0 - i1, w0 + w1),
        }
    }

    /// Angles in radians with `self.to_quat(angles) == q` (up to rounding): the first and last in
    /// (-π, π], the middle one in [-π/2, π/2]. Near gimbal lock the split between the first and
    /// last angle is arbitrary but the rotation is still reproduced.
    pub fn from_quat(self, q: DQuat) -> [f64; 3] {
        let [ai, aj, ak] = self.axes();
        let (i, j, k) = (ai.index(), aj.index(), ak.index());
        // +1 for cyclic orders (XYZ, YZX, ZXY), -1 for the others.
        let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
        let q = q.normalize();
        let m = DMat3::from_quat(q);
        let e = |m: &DMat3, r: usize, c: usize| m.col(c)[r];
        let a = f64::atan2(-s * e(&m, j, k), e(&m, k, k));
        let q1 = ai.rotation(a).inverse() * q;
        let m1 = DMat3::from_quat(q1);
        let b = f64::atan2(s * e(&m1, i, k), e(&m1, k, k));
        let q2 = aj.rotation(b).inverse() * q1;
        let v = [q2.x, q2.y, q2.z];
        let mut c = 2.0 * f64::atan2(v[k], q2.w);
        if c > std::f64::consts::PI {
            c -= std::f64::consts::TAU;
        } else if c <= -std::f64::consts::PI {
            c += std::f64::consts::TAU;
        }
        [a, b, c]
    }
}

/// Sine and cosine of an angle in degrees, within a few ulp of `f64::sin_cos` of the angle in
/// radians, several times faster: the angle is reduced exactly by multiples of 90° and the rest
/// evaluated by a minimax polynomial on [-π/4, π/4]. Branch-free and table-free, so that
/// [`sin_cos_half_deg_batch`] vectorizes.
#[inline(always)]
pub(crate) fn sin_cos_deg(deg: f64) -> (f64, f64) {
    // Round to the nearest quarter turn by adding and subtracting 1.5 · 2^52 (the sum's last
    // mantissa bits are then the integer k, in two's complement): one addition where `round`
    // is a library call on baseline x86-64 and `as i64` does not vectorize. |deg| ≤ 1e7 by the
    // reader's checks, far inside the 2^51 this needs.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let shifted = deg * (1.0 / 90.0) + ROUND;
    let k = shifted.to_bits();
    let r = (deg - 90.0 * (shifted - ROUND)) * (std::f64::consts::PI / 180.0);
    let x2 = r * r;
    // Minimax polynomial on [-π/4, π/4] from fdlibm's __kernel_sin (Sun Microsystems, 1993),
    // error below one ulp.
    const S: [f64; 6] = [
        -0.16666666666666632,
        0.00833333333332249,
        -0.0001984126982985795,
        2.7557313707070068e-06,
        -2.5050760253406863e-08,
        1.58969099521155e-10,
    ];
    // Plain Horner: `mul_add` is a software call on baseline x86-64.
    let ps = (((((S[5] * x2 + S[4]) * x2 + S[3]) * x2 + S[2]) * x2 + S[1]) * x2) + S[0];
    let sin = r + r * x2 * ps;
    // |r| ≤ π/4, so the cosine is positive and 1 - sin² ≥ 1/2 loses nothing to cancellation:
    // one square root replaces a second polynomial, within two ulp.
    let cos = (1.0 - sin * sin).sqrt();
    // Quarter turns k = 0, 1, 2, 3 (mod 4): (sin, cos) → (cos, -sin) → (-sin, -cos) → (-cos, sin),
    // by bit masks rather than branches, which random angles would mispredict.
    let (sb, cb) = (sin.to_bits(), cos.to_bits());
    let swap = (k & 1).wrapping_neg();
    let s = (sb & !swap) | (cb & swap);
    let c = (cb & !swap) | (sb & swap);
    (
        f64::from_bits(s ^ ((k & 2) << 62)),
        f64::from_bits(c ^ ((k.wrapping_add(1) & 2) << 62)),
    )
}

/// [`sin_cos_deg`] of half of each angle in `deg` (degrees), into `sin` and `cos` (the shortest
/// of the three lengths is used). One loop over contiguous arrays, which LLVM vectorizes.
pub(crate) fn sin_cos_half_deg_batch(deg: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    for ((&d, s), c) in deg.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
        (*s, *c) = sin_cos_deg(0.5 * d);
    }
}

/// Geodesic angle between two rotations, radians in [0, π] (`q` and `-q` are the same rotation).
pub fn rotation_angle_between(a: DQuat, b: DQuat) -> f64 {
    let d = a.inverse() * b;
    2.0 * f64::atan2(d.xyz().length(), d.w.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn sin_cos_deg_matches_std() {
        let mut r = rng(7);
        for _ in 0..100_000 {
            let d = (r() - 0.5) * 4000.0;
            let (s, c) = sin_cos_deg(d);
            let (s0, c0) = d.to_radians().sin_cos();
            // std rounds the angle in radians first: an error of one ulp of the radians.
            let tol = 4e-16 + d.to_radians().abs() * f64::EPSILON;
            assert!(
                (s - s0).abs() < tol && (c - c0).abs() < tol,
                "{d}: {s} {s0} {c} {c0}"
            );
        }
        assert_eq!(sin_cos_deg(90.0), (1.0, 0.0));
        assert_eq!(sin_cos_deg(-180.0).1, -1.0);
    }

    #[test]
    fn every_order_round_trips_through_quaternions() {
        let mut r = rng(11);
        for order in EulerOrder::ALL {
            for n in 0..2000 {
                let mut angles = [(r() - 0.5) * 6.2, (r() - 0.5) * 3.1, (r() - 0.5) * 6.2];
                // Exercise gimbal lock and its neighbourhood.
                if n % 10 == 0 {
                    angles[1] = std::f64::consts::FRAC_PI_2 * if n % 20 == 0 { 1.0 } else { -1.0 };
                    angles[1] -= (n as f64) * 1e-9;
                }
                let q = order.to_quat(angles);
                let back = order.to_quat(order.from_quat(q));
                let err = rotation_angle_between(q, back);
                assert!(err < 1e-12, "{order:?} {angles:?}: {err}");
            }
        }
    }

    #[test]
    fn closed_form_degrees_match_the_product_of_axis_rotations() {
        let mut r = rng(5);
        for order in EulerOrder::ALL {
            for _ in 0..1000 {
                let d = [
                    (r() - 0.5) * 720.0,
                    (r() - 0.5) * 720.0,
                    (r() - 0.5) * 720.0,
                ];
                let fast = order.to_quat_deg(d[0], d[1], d[2]);
                let slow = order.to_quat([d[0].to_radians(), d[1].to_radians(), d[2].to_radians()]);
                assert!(
                    rotation_angle_between(fast, slow) < 1e-14,
                    "{order:?} {d:?}"
                );
                assert!((fast.length() - 1.0).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn order_composition_matches_matrices() {
        let q = EulerOrder::ZXY.to_quat([0.3, -0.2, 0.1]);
        let m = DMat3::from_rotation_z(0.3)
            * DMat3::from_rotation_x(-0.2)
            * DMat3::from_rotation_y(0.1);
        assert!(rotation_angle_between(q, DQuat::from_mat3(&m)) < 1e-14);
        let a = EulerOrder::ZXY.from_quat(q);
        assert!(
            (a[0] - 0.3).abs() < 1e-14 && (a[1] + 0.2).abs() < 1e-14 && (a[2] - 0.1).abs() < 1e-14
        );
        assert_eq!(EulerOrder::XYZ.reversed(), EulerOrder::ZYX);
        assert_eq!(EulerOrder::from_name("zxy"), Some(EulerOrder::ZXY));
    }
}
