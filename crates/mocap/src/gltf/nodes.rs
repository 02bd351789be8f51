//! The node hierarchy (glTF 2.0 §3.5): parents, a parents-first order, the skin's joints in
//! that order, and world transforms of every node from local ones.

use ::gltf::json::Root;
use glam::{DMat4, DQuat, DVec3, DVec4};

use super::invalid;
use crate::ParseError;

/// Node parents and a parents-first visiting order of every node.
pub(super) struct Hierarchy {
    parent: Vec<Option<usize>>,
    /// Every node, each after its parent.
    order: Vec<usize>,
}

impl Hierarchy {
    pub(super) fn new(root: &Root) -> Result<Hierarchy, ParseError> {
        let n = root.nodes.len();
        let mut parent = vec![None; n];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, node) in root.nodes.iter().enumerate() {
            for child in node.children.iter().flatten() {
                let c = child.value();
                if c >= n {
                    return Err(invalid(format!(
                        "nodes[{i}].children refers to missing node {c}"
                    )));
                }
                if c == i || parent[c].is_some() {
                    return Err(invalid(format!(
                        "nodes[{c}] is a child of more than one node (or of itself)"
                    )));
                }
                parent[c] = Some(i);
                children[i].push(c);
            }
        }
        // Depth-first from the roots; a node never reached is on a cycle.
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = (0..n).rev().filter(|&i| parent[i].is_none()).collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(children[i].iter().rev().copied());
        }
        if order.len() != n {
            return Err(invalid("the node hierarchy has a cycle"));
        }
        Ok(Hierarchy { parent, order })
    }

    /// The skin's joints in depth-first order and each one's parent joint (index into that
    /// order): a joint's parent is its nearest ancestor node that is a joint of the skin.
    #[allow(clippy::type_complexity)] // (order, parents) is clearer as a pair than as a struct.
    pub(super) fn joint_order(
        &self,
        skin_nodes: &[usize],
        skin: usize,
    ) -> Result<(Vec<usize>, Vec<Option<usize>>), ParseError> {
        let n = self.parent.len();
        let mut slot = vec![None; n];
        for (k, &node) in skin_nodes.iter().enumerate() {
            let Some(entry) = slot.get_mut(node) else {
                return Err(invalid(format!(
                    "skins[{skin}].joints refers to missing node {node}"
                )));
            };
            if entry.replace(k).is_some() {
                return Err(invalid(format!(
                    "skins[{skin}].joints lists node {node} twice"
                )));
            }
        }
        // self.order is depth-first over all nodes, so its joints are parents-first too.
        let order: Vec<usize> = self
            .order
            .iter()
            .copied()
            .filter(|&i| slot[i].is_some())
            .collect();
        let mut index_of = vec![usize::MAX; n];
        for (j, &node) in order.iter().enumerate() {
            index_of[node] = j;
        }
        let parents = order
            .iter()
            .map(|&node| {
                let mut up = self.parent[node];
                while let Some(p) = up {
                    if slot[p].is_some() {
                        return Some(index_of[p]);
                    }
                    up = self.parent[p];
                }
                None
            })
            .collect();
        Ok((order, parents))
    }

    /// World transforms of every node from the local ones in `pose`.
    pub(super) fn world(&self, pose: &mut NodePose) {
        for &i in &self.order {
            let local = DMat4::from_scale_rotation_translation(
                pose.scale[i],
                pose.rotation[i],
                pose.translation[i],
            );
            let (m, r) = match self.parent[i] {
                Some(p) => (
                    pose.world_mat[p] * local,
                    pose.world_rot[p] * pose.rotation[i],
                ),
                None => (local, pose.rotation[i]),
            };
            pose.world_mat[i] = m;
            pose.world_rot[i] = r.normalize();
            pose.world_pos[i] = m.w_axis.truncate();
        }
    }
}

/// Local and world transforms of every node at one instant.
pub(super) struct NodePose {
    /// Local translation of each node, file units (metres).
    pub(super) translation: Vec<DVec3>,
    /// Local rotation of each node, unit quaternions.
    pub(super) rotation: Vec<DQuat>,
    /// Local scale of each node.
    scale: Vec<DVec3>,
    /// `world_from_node`, scale included.
    pub(super) world_mat: Vec<DMat4>,
    /// World rotation without scale: the product of the node rotations down the chain.
    pub(super) world_rot: Vec<DQuat>,
    /// World position of each node's origin, metres.
    pub(super) world_pos: Vec<DVec3>,
}

impl NodePose {
    pub(super) fn rest(root: &Root) -> NodePose {
        let n = root.nodes.len();
        let mut pose = NodePose {
            translation: vec![DVec3::ZERO; n],
            rotation: vec![DQuat::IDENTITY; n],
            scale: vec![DVec3::ONE; n],
            world_mat: vec![DMat4::IDENTITY; n],
            world_rot: vec![DQuat::IDENTITY; n],
            world_pos: vec![DVec3::ZERO; n],
        };
        pose.reset(root);
        pose
    }

    /// Back to the nodes' own (rest) transforms.
    pub(super) fn reset(&mut self, root: &Root) {
        for (i, node) in root.nodes.iter().enumerate() {
            let (t, r, s) = match node.matrix {
                Some(m) => {
                    let m = DMat4::from_cols_array(&m.map(f64::from));
                    let (s, r, t) = m.to_scale_rotation_translation();
                    (t, r, s)
                }
                None => (
                    node.translation
                        .map_or(DVec3::ZERO, |t| DVec3::from(t.map(f64::from))),
                    node.rotation.map_or(DQuat::IDENTITY, |r| {
                        DQuat::from_vec4(DVec4::from(r.0.map(f64::from)))
                    }),
                    node.scale
                        .map_or(DVec3::ONE, |s| DVec3::from(s.map(f64::from))),
                ),
            };
            self.translation[i] = t;
            let unit = r.is_finite() && r.length() > 1e-6;
            self.rotation[i] = if unit { r.normalize() } else { DQuat::IDENTITY };
            self.scale[i] = s;
        }
    }
}
