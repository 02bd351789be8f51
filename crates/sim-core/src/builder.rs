//! The model builder: validates bodies, joints, inertias and shapes, and derives the
//! collision pairs.

use glam::{DMat3, DVec3};

use crate::model::{Body, BodyDef, BodyId, ContactParams, JointKind, Model, ModelError, ShapePair};
use crate::shape::{Shape, ShapeDef, ShapeKind};
use crate::spatial::Transform;

/// Builds a [`Model`], validating every body and shape.
#[derive(Clone, Debug)]
pub struct ModelBuilder {
    bodies: Vec<Body>,
    shapes: Vec<Shape>,
    gravity: DVec3,
    contact: ContactParams,
    nq: usize,
    nv: usize,
}

impl Default for ModelBuilder {
    fn default() -> Self {
        Self::new()
    }
}

/// Relative tolerance on unit axes and quaternions given by users.
const UNIT_TOLERANCE: f64 = 1e-9;

impl ModelBuilder {
    /// An empty model holding only the world body, with gravity `-9.81 Y`.
    pub fn new() -> Self {
        let world = Body {
            name: "world".into(),
            parent: BodyId::WORLD,
            joint: JointKind::Fixed,
            parent_from_joint: Transform::IDENTITY,
            mass: 0.0,
            com: DVec3::ZERO,
            inertia: DMat3::ZERO,
            damping: 0.0,
            q_offset: 0,
            v_offset: 0,
            tree: BodyId::WORLD,
        };
        Self {
            bodies: vec![world],
            shapes: Vec::new(),
            gravity: DVec3::new(0.0, -9.81, 0.0),
            contact: ContactParams::default(),
            nq: 0,
            nv: 0,
        }
    }

    /// Sets gravity, m/s², world frame.
    pub fn gravity(&mut self, g: DVec3) -> &mut Self {
        self.gravity = g;
        self
    }

    /// Sets the contact parameters.
    pub fn contact(&mut self, params: ContactParams) -> &mut Self {
        self.contact = params;
        self
    }

    /// Adds a body with its joint; returns its id.
    pub fn add_body(&mut self, def: BodyDef) -> Result<BodyId, ModelError> {
        let body = self.bodies.len();
        let name = def.name.clone();
        if def.parent.index() >= body {
            return Err(ModelError::UnknownParent {
                body,
                name,
                parent: def.parent.index(),
            });
        }
        if !(def.mass.is_finite() && def.mass > 0.0) {
            return Err(ModelError::BadMass {
                body,
                name,
                mass: def.mass,
            });
        }
        if !symmetric_positive_definite(&def.inertia) {
            return Err(ModelError::BadInertia { body, name });
        }
        if let JointKind::Hinge { axis } = def.joint
            && (!axis.is_finite() || (axis.length() - 1.0).abs() > UNIT_TOLERANCE)
        {
            return Err(ModelError::AxisNotUnit { body, name, axis });
        }
        let bad = |what| ModelError::BadValue {
            body,
            name: name.clone(),
            what,
        };
        if !valid_transform(&def.parent_from_joint) {
            return Err(bad("parent_from_joint"));
        }
        if !def.com.is_finite() {
            return Err(bad("com"));
        }
        if !(def.damping.is_finite() && def.damping >= 0.0) {
            return Err(bad("damping"));
        }
        let tree = if def.parent == BodyId::WORLD {
            BodyId(body as u32)
        } else {
            self.bodies[def.parent.index()].tree
        };
        self.bodies.push(Body {
            name: def.name,
            parent: def.parent,
            joint: def.joint,
            parent_from_joint: def.parent_from_joint,
            mass: def.mass,
            com: def.com,
            inertia: def.inertia,
            damping: def.damping,
            q_offset: self.nq,
            v_offset: self.nv,
            tree,
        });
        self.nq += def.joint.nq();
        self.nv += def.joint.nv();
        Ok(BodyId(body as u32))
    }

    /// Adds a collision shape; returns its index.
    pub fn add_shape(&mut self, def: ShapeDef) -> Result<usize, ModelError> {
        let shape = self.shapes.len();
        if def.body.index() >= self.bodies.len() {
            return Err(ModelError::UnknownShapeBody {
                shape,
                body: def.body.index(),
            });
        }
        let ok_size = match def.kind {
            ShapeKind::Sphere { radius } => radius.is_finite() && radius > 0.0,
            ShapeKind::Capsule {
                radius,
                half_length,
            } => {
                radius.is_finite() && radius > 0.0 && half_length.is_finite() && half_length >= 0.0
            }
            ShapeKind::Box { half_extents } => {
                half_extents.is_finite() && half_extents.min_element() > 0.0
            }
            ShapeKind::Plane => true,
        };
        let ok_material = def.material.is_none_or(|m| m.is_valid());
        if !ok_size || !ok_material || !valid_transform(&def.body_from_shape) {
            return Err(ModelError::BadShape { shape });
        }
        if def.kind == ShapeKind::Plane && def.body != BodyId::WORLD {
            return Err(ModelError::PlaneNotOnWorld { shape });
        }
        self.shapes.push(Shape {
            body: def.body,
            kind: def.kind,
            body_from_shape: def.body_from_shape,
            filter: def.filter,
            material: def.material,
        });
        Ok(shape)
    }

    /// Validates the whole model and builds it.
    pub fn build(&self) -> Result<Model, ModelError> {
        let c = &self.contact;
        let params = [
            c.stiffness,
            c.damping,
            c.friction,
            c.tangential_stiffness,
            c.tangential_damping,
        ];
        if params.iter().any(|p| !(p.is_finite() && *p >= 0.0)) || c.capacity == 0 {
            return Err(ModelError::BadContactParams);
        }
        let mut model = Model {
            inertias: self.bodies.iter().map(Body::spatial_inertia).collect(),
            axes: self
                .bodies
                .iter()
                .flat_map(|b| (0..b.nv()).map(|k| b.joint.axis(k)))
                .collect(),
            unit_axes: Vec::new(),
            bodies: self.bodies.clone(),
            shapes: self.shapes.clone(),
            pairs: Vec::new(),
            nq: self.nq,
            nv: self.nv,
            gravity: self.gravity,
            contact: self.contact,
        };
        model.pairs = collision_pairs(&model);
        model.unit_axes = model.axes.iter().map(|a| unit_axis(*a)).collect();
        Ok(model)
    }
}

/// Every pair of shapes that may touch: different bodies, not both static, not two planes,
/// different trees (or the same tree when self-collision is on and the bodies are not
/// adjacent), and allowed by the group/mask filters.
fn collision_pairs(model: &Model) -> Vec<ShapePair> {
    let shapes = &model.shapes;
    let mut pairs = Vec::new();
    for i in 0..shapes.len() {
        for j in i + 1..shapes.len() {
            let (si, sj) = (&shapes[i], &shapes[j]);
            if si.body == sj.body || (si.body == BodyId::WORLD && sj.body == BodyId::WORLD) {
                continue;
            }
            let same_tree = model.body(si.body).tree == model.body(sj.body).tree;
            if same_tree && (!model.contact.self_collision || model.adjacent(si.body, sj.body)) {
                continue;
            }
            if !si.filter.allows(&sj.filter) {
                continue;
            }
            let (a, b) = if si.kind.rank() >= sj.kind.rank() {
                (i, j)
            } else {
                (j, i)
            };
            pairs.push(ShapePair {
                a: a as u32,
                b: b as u32,
            });
        }
    }
    pairs
}

/// `Some(j)` when `a` is exactly the unit motion `e_j`.
fn unit_axis(a: crate::spatial::Motion) -> Option<u8> {
    let c: [f64; 6] = std::array::from_fn(|k| a.get(k));
    let ones = c.iter().filter(|x| **x == 1.0).count();
    let zeros = c.iter().filter(|x| **x == 0.0).count();
    (ones == 1 && zeros == 5).then(|| c.iter().position(|x| *x == 1.0).unwrap_or(0) as u8)
}

fn valid_transform(t: &Transform) -> bool {
    t.translation.is_finite()
        && t.rotation.is_finite()
        && (t.rotation.length() - 1.0).abs() < UNIT_TOLERANCE.sqrt()
}

/// Sylvester's criterion on a symmetric 3×3 matrix.
fn symmetric_positive_definite(m: &DMat3) -> bool {
    let a = m.to_cols_array_2d();
    let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    if !m.is_finite() || scale == 0.0 {
        return false;
    }
    let sym = (0..3).all(|i| (0..3).all(|j| (a[i][j] - a[j][i]).abs() <= 1e-9 * scale));
    let d1 = a[0][0];
    let d2 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    sym && d1 > 0.0 && d2 > 0.0 && m.determinant() > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builder_rejects_bad_bodies() {
        let mut b = ModelBuilder::new();
        let bad_mass = BodyDef {
            mass: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            b.add_body(bad_mass),
            Err(ModelError::BadMass { .. })
        ));
        let bad_inertia = BodyDef {
            inertia: DMat3::from_diagonal(DVec3::new(1.0, -1.0, 1.0)),
            ..Default::default()
        };
        assert!(matches!(
            b.add_body(bad_inertia),
            Err(ModelError::BadInertia { .. })
        ));
        let bad_axis = BodyDef {
            joint: JointKind::Hinge {
                axis: DVec3::new(1.0, 1.0, 0.0),
            },
            ..Default::default()
        };
        assert!(matches!(
            b.add_body(bad_axis),
            Err(ModelError::AxisNotUnit { .. })
        ));
        let orphan = BodyDef {
            parent: BodyId(5),
            ..Default::default()
        };
        assert!(matches!(
            b.add_body(orphan),
            Err(ModelError::UnknownParent { .. })
        ));
        let ok = b.add_body(BodyDef::default()).unwrap();
        assert_eq!(ok, BodyId(1));
        let plane = ShapeDef::new(ok, ShapeKind::Plane);
        assert!(matches!(
            b.add_shape(plane),
            Err(ModelError::PlaneNotOnWorld { .. })
        ));
        let m = b.build().unwrap();
        assert_eq!((m.nq(), m.nv()), (7, 6));
    }
}
