//! A fixed-length history of observation frames, flattened oldest first.
//!
//! The paper stacks the last 5 frames (t−4 … t); the release stacks 6. At an episode start the
//! history is filled with the first frame (`reset`); the release instead keeps the previous
//! episode's frames (spec §1.5), which [`ObsHistory::push`] without a reset reproduces.

use std::collections::VecDeque;

/// The last `len` frames of width `width`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObsHistory {
    width: usize,
    frames: VecDeque<Vec<f32>>,
    len: usize,
}

impl ObsHistory {
    /// A history of `len` zero frames of width `width`.
    pub fn new(len: usize, width: usize) -> Self {
        Self { width, len, frames: (0..len).map(|_| vec![0.0; width]).collect() }
    }

    /// Number of frames kept.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the history keeps no frames.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Width of the flattened history.
    pub fn flat_width(&self) -> usize {
        self.len * self.width
    }

    /// Fills every slot with `frame` (episode start).
    pub fn reset(&mut self, frame: &[f32]) {
        for f in &mut self.frames {
            f.copy_from_slice(frame);
        }
    }

    /// Appends `frame` as the newest, dropping the oldest.
    pub fn push(&mut self, frame: &[f32]) {
        if let Some(mut oldest) = self.frames.pop_front() {
            oldest.copy_from_slice(frame);
            self.frames.push_back(oldest);
        }
    }

    /// Appends the frames, oldest first, to `out`.
    pub fn extend_flat(&self, out: &mut Vec<f32>) {
        for f in &self.frames {
            out.extend_from_slice(f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_flattened_oldest_first() {
        let mut h = ObsHistory::new(3, 2);
        h.reset(&[1.0, 1.0]);
        h.push(&[2.0, 2.0]);
        h.push(&[3.0, 3.0]);
        let mut out = Vec::new();
        h.extend_flat(&mut out);
        assert_eq!(out, vec![1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
        h.push(&[4.0, 4.0]);
        out.clear();
        h.extend_flat(&mut out);
        assert_eq!(out, vec![2.0, 2.0, 3.0, 3.0, 4.0, 4.0]);
        assert_eq!(h.flat_width(), 6);
    }
}
