//! The integrated state: joint positions and velocities, time, and persistent contact anchors.

use glam::DVec3;

use crate::model::Model;

/// Identifies a contact across steps: the collision pair's index and the feature of the pair
/// (a corner, an end cap, …) that touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ContactKey {
    /// Index into [`Model::pairs`].
    pub pair: u32,
    /// Feature index within the pair (see `contact.rs`).
    pub feature: u32,
}

/// The friction spring of one persistent contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Which contact this is.
    pub key: ContactKey,
    /// Stretch of the tangential spring, from the anchor to the contact point, in the axes of
    /// the pair's body `b` (m). The anchor is where the contact started; it slides when the
    /// friction cone caps the spring.
    pub stretch_in_b: DVec3,
}

/// Fixed-capacity list of contact anchors, sorted by key. Never grows past its capacity, so
/// stepping does not allocate; cloning keeps the capacity (so a saved and restored state does
/// not allocate either).
#[derive(Debug, PartialEq)]
pub struct ContactAnchors {
    pub(crate) entries: Vec<Anchor>,
}

impl Clone for ContactAnchors {
    fn clone(&self) -> Self {
        let mut entries = Vec::with_capacity(self.entries.capacity());
        entries.extend_from_slice(&self.entries);
        Self { entries }
    }
}

impl ContactAnchors {
    /// An empty list able to hold `capacity` anchors.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            entries: Vec::with_capacity(capacity),
        }
    }

    /// The anchors, sorted by key.
    pub fn as_slice(&self) -> &[Anchor] {
        &self.entries
    }

    /// Removes every anchor (contacts restart without friction memory).
    pub fn clear(&mut self) {
        self.entries.clear();
    }
}

/// What is integrated, hashed, saved and scrubbed.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Joint positions, `nq` (quaternions `w, x, y, z`; see [`crate::JointKind`]).
    pub q: Vec<f64>,
    /// Joint velocities, `nv`.
    pub v: Vec<f64>,
    /// Simulated time, s.
    pub t: f64,
    /// Persistent friction anchors of the contacts active after the last step.
    pub anchors: ContactAnchors,
}

impl State {
    /// The neutral state of `model`: neutral pose, at rest, t = 0, no contacts.
    pub fn new(model: &Model) -> Self {
        Self {
            q: model.neutral_q(),
            v: vec![0.0; model.nv()],
            t: 0.0,
            anchors: ContactAnchors::with_capacity(model.contact.capacity),
        }
    }

    /// FNV-1a (64-bit) over the bits of `q`, `v`, `t` and the contact anchors.
    pub fn hash(&self) -> u64 {
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h = OFFSET;
        let mut eat = |x: u64| {
            for byte in x.to_le_bytes() {
                h ^= byte as u64;
                h = h.wrapping_mul(PRIME);
            }
        };
        for x in self.q.iter().chain(&self.v) {
            eat(x.to_bits());
        }
        eat(self.t.to_bits());
        for a in &self.anchors.entries {
            eat(((a.key.pair as u64) << 32) | a.key.feature as u64);
            for c in a.stretch_in_b.to_array() {
                eat(c.to_bits());
            }
        }
        h
    }
}
