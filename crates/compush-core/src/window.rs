//! Sliding-window extrema in amortised O(1), for the stop rule's trailing `t_check` window.
//!
//! Monotonic-deque algorithm (the "ascending minima" method): each deque keeps the indices whose
//! values can still become the window's extreme.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Maximum and minimum over the last `capacity` samples of one signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Extrema {
    max: VecDeque<(u64, f64)>,
    min: VecDeque<(u64, f64)>,
}

impl Extrema {
    fn new() -> Self {
        Extrema { max: VecDeque::new(), min: VecDeque::new() }
    }

    fn push(&mut self, index: u64, value: f64, oldest_kept: u64) {
        while self.max.back().is_some_and(|&(_, v)| v <= value) {
            self.max.pop_back();
        }
        self.max.push_back((index, value));
        while self.min.back().is_some_and(|&(_, v)| v >= value) {
            self.min.pop_back();
        }
        self.min.push_back((index, value));
        while self.max.front().is_some_and(|&(i, _)| i < oldest_kept) {
            self.max.pop_front();
        }
        while self.min.front().is_some_and(|&(i, _)| i < oldest_kept) {
            self.min.pop_front();
        }
    }

    fn max(&self) -> f64 {
        self.max.front().map_or(f64::NAN, |&(_, v)| v)
    }

    fn min(&self) -> f64 {
        self.min.front().map_or(f64::NAN, |&(_, v)| v)
    }
}

/// The last `capacity` control samples of measured yaw, heading and validity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopWindow {
    capacity: usize,
    count: u64,
    yaw: Extrema,
    heading: Extrema,
    /// Yaw and validity of the samples in the window, oldest first.
    samples: VecDeque<(f64, bool)>,
    valid: usize,
}

impl StopWindow {
    /// An empty window of `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        StopWindow {
            capacity,
            count: 0,
            yaw: Extrema::new(),
            heading: Extrema::new(),
            samples: VecDeque::with_capacity(capacity + 1),
            valid: 0,
        }
    }

    /// Empties the window (a new phase).
    pub fn clear(&mut self) {
        *self = StopWindow::new(self.capacity);
    }

    /// Adds one control sample.
    pub fn push(&mut self, yaw: f64, heading: f64, valid: bool) {
        let index = self.count;
        self.count += 1;
        let oldest_kept = self.count.saturating_sub(self.capacity as u64);
        self.yaw.push(index, yaw, oldest_kept);
        self.heading.push(index, heading, oldest_kept);
        self.samples.push_back((yaw, valid));
        self.valid += usize::from(valid);
        if self.samples.len() > self.capacity {
            if let Some((_, v)) = self.samples.pop_front() {
                self.valid -= usize::from(v);
            }
        }
    }

    /// Whether the window holds `capacity` samples.
    pub fn is_full(&self) -> bool {
        self.samples.len() == self.capacity
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether no sample is held.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Range (max − min) of the yaw over the window [rad].
    pub fn yaw_range(&self) -> f64 {
        self.yaw.max() - self.yaw.min()
    }

    /// Largest and smallest heading in the window [rad].
    pub fn heading_extrema(&self) -> (f64, f64) {
        (self.heading.max(), self.heading.min())
    }

    /// Yaw of the oldest sample, if any [rad].
    pub fn oldest_yaw(&self) -> Option<f64> {
        self.samples.front().map(|&(y, _)| y)
    }

    /// Fraction of valid samples in the window.
    pub fn valid_fraction(&self) -> f64 {
        if self.samples.is_empty() {
            0.0
        } else {
            self.valid as f64 / self.samples.len() as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_match_brute_force_over_a_sliding_window() {
        let mut w = StopWindow::new(5);
        let values: Vec<f64> = (0..40).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        for (i, v) in values.iter().enumerate() {
            w.push(*v, -v, i % 3 != 0);
            let lo = (i + 1).saturating_sub(5);
            let win = &values[lo..=i];
            let max = win.iter().cloned().fold(f64::MIN, f64::max);
            let min = win.iter().cloned().fold(f64::MAX, f64::min);
            assert_eq!(w.yaw_range(), max - min, "at sample {i}");
            assert_eq!(w.heading_extrema(), (-min, -max));
            let valid = (lo..=i).filter(|k| k % 3 != 0).count();
            assert_eq!(w.valid_fraction(), valid as f64 / win.len() as f64);
        }
        assert!(w.is_full());
    }
}
