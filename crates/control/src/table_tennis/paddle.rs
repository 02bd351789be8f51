//! The paddle: a thin box fixed to the right hand's body ([`crate::scenery::HeldShape`]), so
//! the ball's contact with it is a contact with the hand body through that one shape. It adds
//! no mass (a real blade is about 0.17 kg against the hand's ~0.5 kg) and no joint: the wrist's
//! servo holds it.
//!
//! Frame: the mocap hand joint's (= the hand body's). The blade's centre sits [`TIP`] from the
//! wrist along the hand bone (−X for the right hand of the project's skeleton); the forehand
//! face looks along the hand's −Y (the palm), the backhand face along +Y. The shipped clips
//! (`scripts/author_clips.py`, `PADDLE_TIP_CM`) and their `.keys` tips use the same numbers.

use glam::{DQuat, DVec3};
use sim_core::{ShapeKind, Transform};

use crate::anatomy::{Part, Side};
use crate::scenery::HeldShape;

/// The blade's centre in the hand joint's frame, m: the IK tip of the swings.
pub const TIP: DVec3 = DVec3::new(-0.20, 0.0, 0.0);
/// Half the blade's length along the hand bone, m.
pub const HALF_LENGTH_M: f64 = 0.08;
/// Half the blade's width, m.
pub const HALF_WIDTH_M: f64 = 0.075;
/// Half the blade's thickness, m: thicker than a real blade (about 6 mm with its rubbers) so
/// that a ball at 10 m/s, sinking some 13 mm into its penalty spring, stays on its side.
pub const HALF_THICKNESS_M: f64 = 0.012;

/// The forehand face's normal in the hand's frame (the backhand face's is its opposite).
pub const FOREHAND_NORMAL: DVec3 = DVec3::NEG_Y;

/// The paddle in the right hand.
pub fn held() -> HeldShape {
    HeldShape {
        part: Part::Hand(Side::Right),
        kind: ShapeKind::Box {
            half_extents: DVec3::new(HALF_LENGTH_M, HALF_THICKNESS_M, HALF_WIDTH_M),
        },
        body_from_shape: Transform::new(DQuat::IDENTITY, TIP),
        material: None,
    }
}

/// Distance from the point `p` to the paddle's box placed at `world_from_paddle` (world, m; 0
/// inside).
pub fn distance(world_from_paddle: &Transform, p: DVec3) -> f64 {
    let local = world_from_paddle.inverse().transform_point(p);
    let h = DVec3::new(HALF_LENGTH_M, HALF_THICKNESS_M, HALF_WIDTH_M);
    (local.abs() - h).max(DVec3::ZERO).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_zero_inside_and_the_gap_outside() {
        let at = Transform::new(DQuat::IDENTITY, DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(distance(&at, DVec3::new(1.0, 0.0, 0.0)), 0.0);
        let d = distance(&at, DVec3::new(1.0, 0.1, 0.0));
        assert!((d - (0.1 - HALF_THICKNESS_M)).abs() < 1e-12, "{d}");
    }
}
