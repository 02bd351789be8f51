//! Per-shape contact materials: a shape may carry its own penalty spring and damper instead of
//! the model's [`crate::ContactParams`] (a 2.7 g table-tennis ball next to 70 kg characters
//! needs a spring soft enough for its mass and a damper set for its bounce).
//!
//! A pair uses the material of the shape that has one; when both do, the softer spring's (in
//! series the softer spring governs); when neither does, the model's parameters.
//!
//! Restitution of a linear spring-damper on a mass `m` (Hunt & Crossley, 1975, discuss why
//! this is only an approximation: the damper pulls at the end of the contact, which the
//! penalty force, clipped at zero, does not): with `ζ = c / (2 √(k m))`, the contact is a
//! damped half oscillation and the speed ratio is `e = exp(−ζ π / √(1 − ζ²))`, so
//! `ζ = −ln e / √(π² + ln² e)`. The clipped force ends the contact a little early, so the
//! measured bounce is slightly livelier than `e`; at coarse steps (`√(k/m)·dt` near 1) the
//! explicit spring adds its own error. Check it where it matters.

use crate::model::ContactParams;

/// Normal and tangential spring-dampers of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMaterial {
    /// Normal spring stiffness per contact point, N/m.
    pub stiffness: f64,
    /// Normal damping per contact point, N·s/m.
    pub damping: f64,
    /// Coulomb friction coefficient (dimensionless).
    pub friction: f64,
    /// Tangential (friction) spring stiffness per contact point, N/m.
    pub tangential_stiffness: f64,
    /// Tangential damping per contact point, N·s/m.
    pub tangential_damping: f64,
}

impl ContactMaterial {
    /// The material of a model's contact parameters.
    pub fn of_params(p: &ContactParams) -> ContactMaterial {
        ContactMaterial {
            stiffness: p.stiffness,
            damping: p.damping,
            friction: p.friction,
            tangential_stiffness: p.tangential_stiffness,
            tangential_damping: p.tangential_damping,
        }
    }

    /// A material for a body of mass `mass_kg` that bounces off a static surface with the
    /// speed ratio `restitution` (0 < e ≤ 1) on a spring of `stiffness` N/m: the damping from
    /// [`damping_for_restitution`]; friction `friction`, its spring a tenth of the normal one
    /// and its damper critical for the mass. `None` for values out of range.
    pub fn bouncy(
        mass_kg: f64,
        stiffness: f64,
        restitution: f64,
        friction: f64,
    ) -> Option<ContactMaterial> {
        let damping = damping_for_restitution(mass_kg, stiffness, restitution)?;
        if !(friction.is_finite() && friction >= 0.0) {
            return None;
        }
        let tangential_stiffness = 0.1 * stiffness;
        Some(ContactMaterial {
            stiffness,
            damping,
            friction,
            tangential_stiffness,
            tangential_damping: 2.0 * (tangential_stiffness * mass_kg).sqrt(),
        })
    }

    /// Whether every field is finite and non-negative.
    pub fn is_valid(&self) -> bool {
        [
            self.stiffness,
            self.damping,
            self.friction,
            self.tangential_stiffness,
            self.tangential_damping,
        ]
        .iter()
        .all(|p| p.is_finite() && *p >= 0.0)
    }

    /// The material a pair of shapes uses (see the module docs).
    pub fn of_pair(
        a: Option<&ContactMaterial>,
        b: Option<&ContactMaterial>,
        model: &ContactParams,
    ) -> ContactMaterial {
        match (a, b) {
            (Some(a), Some(b)) => {
                if a.stiffness <= b.stiffness {
                    *a
                } else {
                    *b
                }
            }
            (Some(m), None) | (None, Some(m)) => *m,
            (None, None) => ContactMaterial::of_params(model),
        }
    }
}

/// Normal damping, N·s/m, that makes a mass `mass_kg` on a spring of `stiffness` N/m bounce
/// with the speed ratio `restitution` (see the module docs for the formula and its limits);
/// `None` unless `mass_kg > 0`, `stiffness > 0` and `0 < restitution ≤ 1`.
pub fn damping_for_restitution(mass_kg: f64, stiffness: f64, restitution: f64) -> Option<f64> {
    let ok = mass_kg.is_finite()
        && mass_kg > 0.0
        && stiffness.is_finite()
        && stiffness > 0.0
        && restitution > 0.0
        && restitution <= 1.0;
    if !ok {
        return None;
    }
    let l = restitution.ln();
    let zeta = -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt();
    Some(2.0 * zeta * (stiffness * mass_kg).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_one_needs_no_damping_and_lower_restitution_more() {
        assert_eq!(damping_for_restitution(1.0, 100.0, 1.0), Some(0.0));
        let a = damping_for_restitution(1.0, 100.0, 0.9).expect("valid");
        let b = damping_for_restitution(1.0, 100.0, 0.5).expect("valid");
        assert!(0.0 < a && a < b, "{a} {b}");
        // ζ for e = 0.5: −ln 0.5 / √(π² + ln² 0.5) = 0.2155; c = 2 ζ √(k m) = 4.31.
        assert!((b - 4.310).abs() < 1e-3, "{b}");
        assert_eq!(damping_for_restitution(1.0, 100.0, 0.0), None);
        assert_eq!(damping_for_restitution(-1.0, 100.0, 0.5), None);
    }

    #[test]
    fn a_pair_takes_the_material_it_has_or_the_softer_one() {
        let model = ContactParams::default();
        let soft = ContactMaterial::bouncy(0.01, 1000.0, 0.9, 0.3).expect("valid");
        let hard = ContactMaterial {
            stiffness: 1e5,
            ..soft
        };
        assert_eq!(ContactMaterial::of_pair(None, Some(&soft), &model), soft);
        assert_eq!(
            ContactMaterial::of_pair(Some(&hard), Some(&soft), &model),
            soft
        );
        assert_eq!(
            ContactMaterial::of_pair(None, None, &model).stiffness,
            model.stiffness
        );
    }
}
