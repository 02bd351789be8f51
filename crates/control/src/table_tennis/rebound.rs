//! The model the swings are aimed with: a light ball off a heavy paddle, then a ballistic
//! flight to the table.
//!
//! With `w = v_p − v_in` the paddle's velocity relative to the ball and `n` the face's unit
//! normal, the normal impulse per unit mass is `(1 + e)·max(0, w·n)`; friction adds, along the
//! tangential part `w_t`, at most `μ` times that and at most `κ |w_t|` (κ = 1: the ball
//! sticks): `v_out = v_in + (1 + e)(w·n) n + min(μ(1 + e)(w·n), κ |w_t|) ŵ_t`. A point mass, not a
//! rolling sphere: the ball's spin is damped away within milliseconds
//! ([`crate::table_tennis::ball::DAMPING`] on its small inertia), so it does not roll on the
//! face.
//! The flight after it has no drag. The aim solves the face's yaw for the landing's direction
//! and the paddle's speed scale for its distance (bisections); the simulated arm and the
//! penalty contact do not follow the model exactly, which the scenario's measurements show.

use glam::{DQuat, DVec3};

/// The ball's bounce off the paddle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rebound {
    /// Speed ratio along the normal.
    pub restitution: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// The share of the tangential relative velocity friction takes away when it does not
    /// slide (1: the ball sticks to the face).
    pub grip: f64,
}

/// The horizontal heading of a direction (0 along +Z, positive toward +X, the player's left),
/// rad: [`crate::support::heading`], re-exported where the rebound's model uses it.
pub use crate::support::heading;

impl Rebound {
    /// The ball's velocity after it meets, arriving at `v_in`, a paddle moving at `v_p` with
    /// face normal `n` (unit; world, m/s).
    pub fn out(&self, v_in: DVec3, v_p: DVec3, n: DVec3) -> DVec3 {
        let w = v_p - v_in;
        let w_n = w.dot(n).max(0.0);
        let w_t = w - w.dot(n) * n;
        let normal = (1.0 + self.restitution) * w_n;
        let slide = (self.friction * normal).min(self.grip * w_t.length());
        v_in + normal * n + slide * w_t.normalize_or_zero()
    }
}

/// Where a ball leaving `from` at `v` (world, m and m/s) comes down through the height `y`
/// (m), under gravity `g` (m/s², positive); `None` if it never does.
pub fn landing(from: DVec3, v: DVec3, y: f64, g: f64) -> Option<DVec3> {
    // y(t) = from.y + v.y t − g t²/2 = y: the later root.
    let disc = v.y * v.y + 2.0 * g * (from.y - y);
    if disc < 0.0 || g <= 0.0 {
        return None;
    }
    let t = (v.y + disc.sqrt()) / g;
    (t > 0.0).then(|| DVec3::new(from.x + v.x * t, y, from.z + v.z * t))
}

/// The face's heading and the paddle's speed scale that land a ball arriving at `v_in` on
/// `target` (its centre's landing point, world, m), met at `from` by a paddle moving at `v_p`
/// with face normal `n_ref` (which is turned about +Y; its pitch kept). The scale is held in
/// `scale_range`; `g` is gravity, m/s² (positive).
pub fn aim(
    rebound: &Rebound,
    v_in: DVec3,
    v_p: DVec3,
    n_ref: DVec3,
    from: DVec3,
    target: DVec3,
    g: f64,
    scale_range: (f64, f64),
) -> (f64, f64) {
    let base = heading(n_ref);
    let goal = heading(target - from);
    let turned = |psi: f64| DQuat::from_rotation_y(psi - base) * n_ref;
    let bisect = |mut lo: f64, mut hi: f64, f: &dyn Fn(f64) -> f64| {
        let (f_lo, f_hi) = (f(lo), f(hi));
        if !(f_lo.is_finite() && f_hi.is_finite()) || f_lo.signum() == f_hi.signum() {
            return None;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if f(mid).signum() == f_lo.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(0.5 * (lo + hi))
    };
    let mut psi = goal;
    let mut scale = 1.0;
    let reach = ((target - from) * DVec3::new(1.0, 0.0, 1.0)).length();
    for _ in 0..4 {
        let v = v_p * scale;
        psi = bisect(base - 1.2, base + 1.2, &|p| {
            heading(rebound.out(v_in, v, turned(p))) - goal
        })
        .unwrap_or(psi);
        let n = turned(psi);
        let distance = |s: f64| {
            let out = rebound.out(v_in, v_p * s, n);
            landing(from, out, target.y, g).map_or(f64::INFINITY, |l| {
                ((l - from) * DVec3::new(1.0, 0.0, 1.0)).length() - reach
            })
        };
        scale = bisect(scale_range.0, scale_range.1, &distance).unwrap_or_else(|| {
            // Out of range: the end that comes nearer.
            if distance(scale_range.0).abs() < distance(scale_range.1).abs() {
                scale_range.0
            } else {
                scale_range.1
            }
        });
    }
    (psi, scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    #[test]
    fn a_square_face_without_friction_reflects_the_ball_with_the_restitution() {
        let r = Rebound {
            restitution: 0.8,
            friction: 0.0,
            grip: 1.0,
        };
        let out = r.out(DVec3::new(0.0, 0.0, -4.0), DVec3::ZERO, DVec3::Z);
        assert!((out - DVec3::new(0.0, 0.0, 3.2)).length() < 1e-12, "{out}");
    }

    #[test]
    fn friction_drags_the_ball_along_a_sweeping_paddle() {
        let r = Rebound {
            restitution: 0.8,
            friction: 0.2,
            grip: 1.0,
        };
        let out = r.out(
            DVec3::new(0.0, 0.0, -4.0),
            DVec3::new(2.0, 0.0, 3.0),
            DVec3::Z,
        );
        // μ (1 + e) w_n = 0.2 · 1.8 · 7 = 2.52 > |w_t| = 2: the ball sticks, taking all of it.
        assert!((out.x - 2.0).abs() < 1e-12, "{out}");
    }

    #[test]
    fn a_ball_thrown_up_lands_where_ballistics_says() {
        let l =
            landing(DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 0.0, 3.0), 0.0, G).expect("lands");
        let t = (2.0f64 / G).sqrt();
        assert!((l.z - 3.0 * t).abs() < 1e-12, "{l}");
        assert!(landing(DVec3::ZERO, DVec3::ZERO, 1.0, G).is_none());
    }

    #[test]
    fn the_aim_lands_the_modelled_return_on_the_target() {
        let r = Rebound {
            restitution: 0.88,
            friction: 0.2,
            grip: 1.0,
        };
        let from = DVec3::new(-0.4, 1.1, 0.3);
        let v_in = DVec3::new(0.1, 1.0, -4.0);
        let v_p = DVec3::new(0.6, 0.4, 1.8);
        let n_ref = DVec3::new(0.0, 0.25, 1.0).normalize();
        for target in [DVec3::new(0.5, 0.78, 2.6), DVec3::new(-0.5, 0.78, 2.4)] {
            let (psi, s) = aim(&r, v_in, v_p, n_ref, from, target, G, (0.3, 2.5));
            let n = DQuat::from_rotation_y(psi - heading(n_ref)) * n_ref;
            let l = landing(from, r.out(v_in, v_p * s, n), target.y, G).expect("lands");
            assert!(
                (l - target).length() < 0.01,
                "{target}: landed {l}, scale {s}"
            );
        }
    }
}
