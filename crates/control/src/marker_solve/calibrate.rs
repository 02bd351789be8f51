//! Landmark calibration: the offsets of a marker set fitted to the data by least squares.

use glam::DVec3;
use mocap::MarkerData;

use super::MarkerSolver;
use super::linalg::rigid_fit;
use crate::joint_map::BodyPose;

impl MarkerSolver {
    /// Calibrates every landmark offset from frames whose poses are known (a static trial: the
    /// subject standing still in a known pose, typically the skeleton's rest T-pose, over a
    /// second or so): per frame the root is placed by a least-squares rigid fit of the landmarks
    /// to the markers, and each offset becomes the mean of its marker in the body's frame over
    /// the frames; the two alternate three times. Unlike [`MarkerSolver::calibrate`], nothing is
    /// left to trade off between a body's rotation and its landmarks, so the calibrated set
    /// gives unbiased joint angles.
    pub fn calibrate_at_poses(&mut self, data: &MarkerData, known: &[(usize, BodyPose)]) {
        let mut q = self.world.state().q.clone();
        let mut poses: Vec<(usize, BodyPose)> = known
            .iter()
            .filter(|(f, _)| *f < data.num_frames())
            .cloned()
            .collect();
        for _ in 0..3 {
            let mut sums = vec![DVec3::ZERO; self.landmarks.len()];
            let mut counts = vec![0usize; self.landmarks.len()];
            for (f, pose) in &mut poses {
                let frame = &data.frames[*f];
                self.character.write_q(self.world.model(), pose, &mut q);
                let _ = self.world.set_q(&q);
                let pairs: Vec<(DVec3, DVec3)> = (0..self.landmarks.len())
                    .filter_map(|l| {
                        frame[self.landmarks[l].marker].map(|m| (self.landmark_position(l), m))
                    })
                    .collect();
                if let Some((r, t)) = rigid_fit(&pairs) {
                    pose.root_rotation = (r * pose.root_rotation).normalize();
                    pose.root_position = r * pose.root_position + t;
                    self.character.write_q(self.world.model(), pose, &mut q);
                    let _ = self.world.set_q(&q);
                }
                for (l, lm) in self.landmarks.iter().enumerate() {
                    if let Some(m) = frame[lm.marker] {
                        let x = self.world.world_from_body(self.character.body_id(lm.body));
                        sums[l] += x.inverse() * m;
                        counts[l] += 1;
                    }
                }
            }
            for (l, lm) in self.landmarks.iter_mut().enumerate() {
                if counts[l] > 0 {
                    lm.offset = sums[l] / counts[l] as f64;
                }
            }
        }
        self.reset_velocity();
    }

    /// Calibrates every landmark offset by least squares over `frames`: poses are solved with
    /// the current offsets, then each offset becomes the mean of its marker in the body's frame
    /// (with the current offset counted as one more sample, which keeps badly seen markers near
    /// their guess). Three rounds. Leaves the solver at the first frame's pose.
    pub fn calibrate(&mut self, data: &MarkerData, frames: &[usize]) {
        let frames: Vec<usize> = frames
            .iter()
            .copied()
            .filter(|&f| f < data.num_frames())
            .collect();
        if frames.is_empty() {
            return;
        }
        let h = 1.0 / data.frame_rate_hz;
        let mut qs: Vec<Vec<f64>> = Vec::new();
        for round in 0..3 {
            let mut sums = vec![DVec3::ZERO; self.landmarks.len()];
            let mut counts = vec![0usize; self.landmarks.len()];
            for (i, &f) in frames.iter().enumerate() {
                if round == 0 {
                    self.initialise(&data.frames[f]);
                    self.solve_frame(&data.frames[f], &[], h, 40);
                    qs.push(self.world.state().q.clone());
                } else {
                    let _ = self.world.set_q(&qs[i]);
                    self.reset_velocity();
                    self.solve_frame(&data.frames[f], &[], h, 10);
                    qs[i].copy_from_slice(&self.world.state().q);
                }
                for (l, lm) in self.landmarks.iter().enumerate() {
                    if let Some(m) = data.frames[f][lm.marker] {
                        let x = self.world.world_from_body(self.character.body_id(lm.body));
                        sums[l] += x.inverse() * m;
                        counts[l] += 1;
                    }
                }
            }
            for (l, lm) in self.landmarks.iter_mut().enumerate() {
                lm.offset = (sums[l] + lm.offset) / (counts[l] + 1) as f64;
            }
        }
        let _ = self.world.set_q(&qs[0]);
        self.reset_velocity();
    }
}
