//! The table and the net: regulation sizes (ITTF: 2.74 × 1.525 m, the playing surface 0.76 m
//! above the floor, the net 0.1525 m high and overhanging the sides by 0.1525 m), as static
//! box shapes on the world body, so the ball bounces on them and the viewer draws them.
//!
//! Frame: the world's (Y up). The table's long axis is Z; the player stands at the near end
//! (smaller z) facing +Z, so the player's left is +X. The far half is the opponent's.

use glam::DVec3;
use sim_core::{ShapeKind, Transform};

use crate::scenery::StaticShape;

/// Length of the table, m.
pub const LENGTH_M: f64 = 2.74;
/// Width of the table, m.
pub const WIDTH_M: f64 = 1.525;
/// Height of the playing surface above the floor, m.
pub const TOP_M: f64 = 0.76;
/// Height of the net above the playing surface, m.
pub const NET_HEIGHT_M: f64 = 0.1525;
/// How far the net reaches past each side line, m.
pub const NET_OVERHANG_M: f64 = 0.1525;
/// Thickness of the table top's slab, m.
const SLAB_M: f64 = 0.05;
/// Thickness of the net (a box, thick enough that a fast ball cannot pass through its
/// penalty spring), m.
const NET_THICKNESS_M: f64 = 0.01;
/// Side of the square legs, m, and how far in from the corners they stand.
const LEG_M: f64 = 0.05;
const LEG_INSET_M: f64 = 0.2;

/// Where a ball landed on the table, as the player sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Third {
    /// The player's left third of the width (+X).
    Left,
    /// The middle third.
    Centre,
    /// The player's right third (−X).
    Right,
}

impl Third {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Third::Left => "left",
            Third::Centre => "centre",
            Third::Right => "right",
        }
    }

    /// The third of the width that `x` (m, world) falls in.
    pub fn of_x(x: f64) -> Third {
        let third = WIDTH_M / 3.0;
        if x > 0.5 * third {
            Third::Left
        } else if x < -0.5 * third {
            Third::Right
        } else {
            Third::Centre
        }
    }

    /// The middle of this third across the table, m (world x).
    pub fn centre_x(self) -> f64 {
        match self {
            Third::Left => WIDTH_M / 3.0,
            Third::Centre => 0.0,
            Third::Right => -WIDTH_M / 3.0,
        }
    }
}

/// A table placed with its near end line at `near_z_m` (m, world z), centred on x = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    /// World z of the near end line (the player's), m.
    pub near_z_m: f64,
}

impl Table {
    /// World z of the far end line, m.
    pub fn far_z(&self) -> f64 {
        self.near_z_m + LENGTH_M
    }

    /// World z of the net, m.
    pub fn net_z(&self) -> f64 {
        self.near_z_m + 0.5 * LENGTH_M
    }

    /// Whether the point `p` (world, m) is over the playing surface's far half (x within the
    /// side lines, z between the net and the far end line).
    pub fn on_far_half(&self, p: DVec3) -> bool {
        p.x.abs() <= 0.5 * WIDTH_M && p.z > self.net_z() && p.z <= self.far_z()
    }

    /// Whether `p` (world, m) is over the near half.
    pub fn on_near_half(&self, p: DVec3) -> bool {
        p.x.abs() <= 0.5 * WIDTH_M && p.z >= self.near_z_m && p.z < self.net_z()
    }

    /// The top slab, the net and four legs, in that order.
    pub fn shapes(&self) -> Vec<StaticShape> {
        let boxed = |centre: DVec3, half: DVec3| StaticShape {
            kind: ShapeKind::Box { half_extents: half },
            world_from_shape: Transform::from_translation(centre),
            material: None,
        };
        let mid_z = self.near_z_m + 0.5 * LENGTH_M;
        let mut out = vec![
            boxed(
                DVec3::new(0.0, TOP_M - 0.5 * SLAB_M, mid_z),
                DVec3::new(0.5 * WIDTH_M, 0.5 * SLAB_M, 0.5 * LENGTH_M),
            ),
            boxed(
                DVec3::new(0.0, TOP_M + 0.5 * NET_HEIGHT_M, mid_z),
                DVec3::new(
                    0.5 * WIDTH_M + NET_OVERHANG_M,
                    0.5 * NET_HEIGHT_M,
                    0.5 * NET_THICKNESS_M,
                ),
            ),
        ];
        let leg_h = TOP_M - SLAB_M;
        for sx in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let x = sx * (0.5 * WIDTH_M - LEG_INSET_M);
                let z = mid_z + sz * (0.5 * LENGTH_M - LEG_INSET_M);
                out.push(boxed(
                    DVec3::new(x, 0.5 * leg_h, z),
                    DVec3::new(0.5 * LEG_M, 0.5 * leg_h, 0.5 * LEG_M),
                ));
            }
        }
        out
    }
}

/// Index of the table top among [`Table::shapes`].
pub const TOP_SHAPE: usize = 0;
/// Index of the net among [`Table::shapes`].
pub const NET_SHAPE: usize = 1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirds_split_the_width_as_the_player_sees_it() {
        assert_eq!(Third::of_x(0.6), Third::Left);
        assert_eq!(Third::of_x(0.0), Third::Centre);
        assert_eq!(Third::of_x(-0.3), Third::Right);
        for t in [Third::Left, Third::Centre, Third::Right] {
            assert_eq!(Third::of_x(t.centre_x()), t);
        }
    }

    #[test]
    fn the_top_is_at_regulation_height_and_the_net_halves_it() {
        let table = Table { near_z_m: 0.5 };
        let shapes = table.shapes();
        let top = &shapes[TOP_SHAPE];
        let ShapeKind::Box { half_extents } = top.kind else {
            panic!("the top is a box");
        };
        assert!((top.world_from_shape.translation.y + half_extents.y - TOP_M).abs() < 1e-12);
        assert!((2.0 * half_extents.z - LENGTH_M).abs() < 1e-12);
        let net = &shapes[NET_SHAPE];
        assert!((net.world_from_shape.translation.z - table.net_z()).abs() < 1e-12);
        assert!(table.on_far_half(DVec3::new(0.0, TOP_M, 2.5)));
        assert!(!table.on_far_half(DVec3::new(0.0, TOP_M, 1.0)));
        assert!(table.on_near_half(DVec3::new(0.7, TOP_M, 1.0)));
    }
}
