//! Grabbing a body with the mouse: a damped spring from a point on the body to a target point,
//! with its force capped (as the mouse joint of Box2D's samples, here a penalty force).
//!
//! `F = clamp(k·(target − p) − b·ṗ, cap)`, with `p` the grabbed point and `ṗ` its velocity, both
//! world frame. The cap keeps a far drag from launching the character; the damping keeps a light
//! limb from oscillating about the cursor.

use glam::DVec3;
use sim_core::{BodyId, World, WorldError};

/// The grab spring's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrabParams {
    /// Spring stiffness, N/m.
    pub stiffness_n_m: f64,
    /// Damping on the grabbed point's velocity, N·s/m.
    pub damping_n_s_m: f64,
    /// Largest force, N.
    pub cap_n: f64,
}

impl Default for GrabParams {
    /// 2000 N/m pulls with 1000 N at half a metre; 150 N·s/m is about critical damping for a
    /// 3 kg forearm on that spring (2·√(k·m) ≈ 155); 3000 N is about four body weights.
    fn default() -> GrabParams {
        GrabParams {
            stiffness_n_m: 2000.0,
            damping_n_s_m: 150.0,
            cap_n: 3000.0,
        }
    }
}

/// A body held at a point, pulled toward a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grab {
    /// The body held.
    pub body: BodyId,
    /// The point held, in the body's frame, m.
    pub point_in_body: DVec3,
    /// Where the point is pulled to, world frame, m.
    pub target: DVec3,
}

impl Grab {
    /// The held point now, world frame, m.
    pub fn point(&self, world: &World) -> DVec3 {
        world
            .world_from_body(self.body)
            .transform_point(self.point_in_body)
    }

    /// The spring force on the held point, world frame, N (zero for non-finite inputs).
    pub fn force(&self, world: &World, params: &GrabParams) -> DVec3 {
        let p = self.point(world);
        let v = world.point_velocity(self.body, p);
        let f = params.stiffness_n_m * (self.target - p) - params.damping_n_s_m * v;
        if !f.is_finite() {
            return DVec3::ZERO;
        }
        f.clamp_length_max(params.cap_n.max(0.0))
    }

    /// Applies [`Grab::force`] at the held point for the next step; returns the force, N.
    pub fn apply(&self, world: &mut World, params: &GrabParams) -> Result<DVec3, WorldError> {
        let f = self.force(world, params);
        world.apply_force(self.body, self.point(world), f)?;
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::scenes;

    fn ball() -> (World, Grab) {
        let world = scenes::ball_on_ground(1.0, 0.1, 1.0)
            .expect("ball builds")
            .world();
        // Held at its centre: a point off the centre would let the ball spin about it freely.
        let grab = Grab {
            body: BodyId(1),
            point_in_body: DVec3::ZERO,
            target: DVec3::new(0.0, 1.0, 0.0),
        };
        (world, grab)
    }

    #[test]
    fn a_grab_at_its_target_at_rest_pulls_nothing_and_a_far_one_is_capped() {
        let (world, mut grab) = ball();
        let params = GrabParams::default();
        assert!(grab.force(&world, &params).length() < 1e-9);
        grab.target.x += 0.1;
        let f = grab.force(&world, &params);
        assert!((f - DVec3::new(0.1 * params.stiffness_n_m, 0.0, 0.0)).length() < 1e-6);
        grab.target.x += 100.0;
        assert!((grab.force(&world, &params).length() - params.cap_n).abs() < 1e-6);
    }

    #[test]
    fn a_grab_pulls_the_body_to_the_target_and_damps_it() {
        let (mut world, mut grab) = ball();
        let params = GrabParams::default();
        grab.target += DVec3::new(0.3, 0.0, 0.0);
        let mut closest = f64::INFINITY;
        for _ in 0..2000 {
            // Hold the ball's weight at its centre, so only the spring pulls.
            let centre = world.world_from_body(BodyId(1)).translation;
            world
                .apply_force(BodyId(1), centre, DVec3::Y * 9.81)
                .expect("finite");
            grab.apply(&mut world, &params).expect("finite");
            world.step(1e-3);
            closest = closest.min(grab.point(&world).distance(grab.target));
        }
        let p = grab.point(&world);
        assert!(p.distance(grab.target) < 0.01, "{p} vs {}", grab.target);
        assert!(closest < 0.01);
        // Damped: it settles instead of swinging about the target.
        let v = world.point_velocity(grab.body, p);
        assert!(v.length() < 0.01, "{v}");
    }
}
