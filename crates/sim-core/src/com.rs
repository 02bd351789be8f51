//! Centre of mass, its velocity and Jacobian; total momentum and energy.
//! Definitions as in Featherstone (2008), Rigid Body Dynamics Algorithms, §2.13 (momentum)
//! and §9.4 (energy).

use glam::DVec3;

use crate::model::Model;
use crate::spatial::Force;
use crate::workspace::Workspace;

/// Centre of mass of the moving bodies, world frame, m (poses must be current).
pub fn center_of_mass(model: &Model, ws: &Workspace) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        sum += ws.world_from_body[i].transform_point(b.com) * b.mass;
    }
    sum / model.total_mass()
}

/// Velocity of the centre of mass, world frame, m/s (kinematics must be current).
pub fn center_of_mass_velocity(model: &Model, ws: &Workspace) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        // The body's COM velocity in its own axes, v + ω × c, turned into the world's.
        let v = ws.body_velocity[i];
        sum += ws.world_from_body_x[i].rot * (v.linear + v.angular.cross(b.com)) * b.mass;
    }
    sum / model.total_mass()
}

/// Total spatial momentum, world frame about the world origin: angular (N·m·s), linear (N·s).
pub fn momentum(model: &Model, ws: &Workspace) -> Force {
    let mut h = Force::ZERO;
    for i in 1..model.body_count() {
        let hb = model.inertias()[i].mul_motion(ws.body_velocity[i]);
        h += ws.world_from_body_x[i].apply_force(hb);
    }
    h
}

/// Kinetic energy, J.
pub fn kinetic_energy(model: &Model, ws: &Workspace) -> f64 {
    (1..model.body_count())
        .map(|i| {
            let v = ws.body_velocity[i];
            0.5 * v.dot(model.inertias()[i].mul_motion(v))
        })
        .sum()
}

/// Gravitational potential energy, J, zero at the world origin.
pub fn potential_energy(model: &Model, ws: &Workspace) -> f64 {
    let mut e = 0.0;
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        e -= b.mass
            * model
                .gravity
                .dot(ws.world_from_body[i].transform_point(b.com));
    }
    e
}
