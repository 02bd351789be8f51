//! The simulation's own health check: a state that is not finite, a body moving faster than
//! anything a character does, or kinetic energy beyond what a body of the world's mass can carry
//! means the step has blown up (a gain far too stiff for the step, a degenerate model, a force
//! nobody meant). [`World::health`](crate::World::health) reports the first such problem; what to
//! do about it (reset to a known pose, stop, warn) is the caller's choice.

use crate::model::BodyId;

/// The bounds a healthy state stays within.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HealthLimits {
    /// Largest speed of any body's centre of mass, m/s. A sprinter's foot peaks near 20 m/s and
    /// a thrown ball of the scenarios at 30 m/s.
    pub max_speed_m_s: f64,
    /// Largest angular speed of any body, rad/s: a body 10 cm in radius spinning at the
    /// speed limit at its surface (a limp hand whipping about reaches ~60).
    pub max_angular_speed_rad_s: f64,
    /// Largest kinetic energy per kilogram of the world's total mass, J/kg: ½·v² of the whole
    /// world moving at v (½·30² = 450).
    pub max_kinetic_energy_j_per_kg: f64,
}

impl Default for HealthLimits {
    fn default() -> Self {
        Self {
            max_speed_m_s: 50.0,
            max_angular_speed_rad_s: 500.0,
            max_kinetic_energy_j_per_kg: 450.0,
        }
    }
}

/// What made a state unhealthy: the first problem found, in the order listed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HealthIssue {
    /// `q[index]` (`velocity: false`) or `v[index]` (`velocity: true`) is NaN or infinite.
    NonFinite {
        /// Whether the bad value is a velocity.
        velocity: bool,
        /// Its index in `q` or `v`.
        index: usize,
    },
    /// A body's centre of mass moves faster than the limit.
    Speed {
        /// The body.
        body: BodyId,
        /// Its speed, m/s.
        m_s: f64,
    },
    /// A body spins faster than the limit.
    Spin {
        /// The body.
        body: BodyId,
        /// Its angular speed, rad/s.
        rad_s: f64,
    },
    /// The kinetic energy per kilogram is above the limit.
    Energy {
        /// Kinetic energy over total mass, J/kg.
        j_per_kg: f64,
    },
}

impl std::fmt::Display for HealthIssue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            HealthIssue::NonFinite { velocity, index } => {
                let what = if velocity { "v" } else { "q" };
                write!(f, "{what}[{index}] is not finite")
            }
            HealthIssue::Speed { body, m_s } => {
                write!(f, "body {} moves at {m_s:.1} m/s", body.index())
            }
            HealthIssue::Spin { body, rad_s } => {
                write!(f, "body {} spins at {rad_s:.1} rad/s", body.index())
            }
            HealthIssue::Energy { j_per_kg } => {
                write!(f, "kinetic energy {j_per_kg:.1} J/kg")
            }
        }
    }
}
