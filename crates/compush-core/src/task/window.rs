//! Sliding-window extrema in amortised O(1), for the stop rule's trailing `t_check` window.
//!
//! Monotonic-deque algorithm (the "ascending minima" method): each deque keeps the indices whose
//! values can still become the window's extreme. The deques are [`Deque`]s, a `Vec` with a
//! moving front (no wrap-around arithmetic, grown lazily): the window is pushed every control
//! step, and `VecDeque`'s general-purpose bookkeeping would be most of the cost there.

use serde::{Deserialize, Serialize};

/// A double-ended queue over a `Vec` whose front advances: `pop_front` moves `start`, and the
/// dead prefix is dropped once it is at least half the buffer (amortised O(1), memory at most
/// twice the live length plus a constant).
#[derive(Debug, Clone)]
struct Deque<T> {
    buf: Vec<T>,
    start: usize,
}

impl<T: Copy> Deque<T> {
    fn new() -> Self {
        Deque { buf: Vec::new(), start: 0 }
    }

    fn from_vec(buf: Vec<T>) -> Self {
        Deque { buf, start: 0 }
    }

    fn live(&self) -> &[T] {
        self.buf.get(self.start..).unwrap_or(&[])
    }

    #[inline]
    fn len(&self) -> usize {
        self.buf.len() - self.start
    }

    #[inline]
    fn front(&self) -> Option<&T> {
        self.buf.get(self.start)
    }

    #[inline]
    fn back(&self) -> Option<&T> {
        if self.buf.len() > self.start {
            self.buf.last()
        } else {
            None
        }
    }

    #[inline]
    fn push_back(&mut self, value: T) {
        self.buf.push(value);
    }

    #[inline]
    fn pop_back(&mut self) {
        if self.buf.len() > self.start {
            self.buf.pop();
        }
    }

    #[inline]
    fn pop_front(&mut self) -> Option<T> {
        let value = *self.buf.get(self.start)?;
        self.start += 1;
        if self.start == self.buf.len() {
            self.buf.clear();
            self.start = 0;
        } else if self.start >= 32 && 2 * self.start >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        Some(value)
    }

    fn clear(&mut self) {
        self.buf.clear();
        self.start = 0;
    }
}

impl<T: PartialEq + Copy> PartialEq for Deque<T> {
    fn eq(&self, other: &Self) -> bool {
        self.live() == other.live()
    }
}

/// Maximum and minimum over the last `capacity` samples of one signal.
#[derive(Debug, Clone, PartialEq)]
struct Extrema {
    max: Deque<(u64, f64)>,
    min: Deque<(u64, f64)>,
}

impl Extrema {
    fn new() -> Self {
        Extrema { max: Deque::new(), min: Deque::new() }
    }

    #[inline]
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

    fn clear(&mut self) {
        self.max.clear();
        self.min.clear();
    }
}

/// The last `capacity` control samples of measured yaw, heading and validity.
///
/// Serialises as it always has (the deques as sequences, oldest first), so snapshots made
/// before the `Deque` rewrite restore unchanged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "StopWindowRepr", into = "StopWindowRepr")]
pub struct StopWindow {
    capacity: usize,
    count: u64,
    yaw: Extrema,
    heading: Extrema,
    /// Yaw and validity of the samples in the window, oldest first.
    samples: Deque<(f64, bool)>,
    valid: usize,
}

/// The serialised form of [`StopWindow`].
#[derive(Serialize, Deserialize)]
#[serde(rename = "StopWindow")]
struct StopWindowRepr {
    capacity: usize,
    count: u64,
    yaw: ExtremaRepr,
    heading: ExtremaRepr,
    samples: Vec<(f64, bool)>,
    valid: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(rename = "Extrema")]
struct ExtremaRepr {
    max: Vec<(u64, f64)>,
    min: Vec<(u64, f64)>,
}

impl From<StopWindow> for StopWindowRepr {
    fn from(w: StopWindow) -> Self {
        let extrema = |e: &Extrema| ExtremaRepr { max: e.max.live().to_vec(), min: e.min.live().to_vec() };
        StopWindowRepr {
            capacity: w.capacity,
            count: w.count,
            yaw: extrema(&w.yaw),
            heading: extrema(&w.heading),
            samples: w.samples.live().to_vec(),
            valid: w.valid,
        }
    }
}

impl From<StopWindowRepr> for StopWindow {
    fn from(r: StopWindowRepr) -> Self {
        let extrema = |e: ExtremaRepr| Extrema { max: Deque::from_vec(e.max), min: Deque::from_vec(e.min) };
        StopWindow {
            capacity: r.capacity,
            count: r.count,
            yaw: extrema(r.yaw),
            heading: extrema(r.heading),
            samples: Deque::from_vec(r.samples),
            valid: r.valid,
        }
    }
}

impl StopWindow {
    /// An empty window of `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        StopWindow { capacity, count: 0, yaw: Extrema::new(), heading: Extrema::new(), samples: Deque::new(), valid: 0 }
    }

    /// Empties the window (a new phase), keeping its buffers.
    pub fn clear(&mut self) {
        self.capacity = self.capacity.max(1);
        self.count = 0;
        self.yaw.clear();
        self.heading.clear();
        self.samples.clear();
        self.valid = 0;
    }

    /// Adds one control sample.
    #[inline]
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
                self.valid = self.valid.saturating_sub(usize::from(v));
            }
        }
    }

    /// Whether the window holds `capacity` samples.
    pub fn is_full(&self) -> bool {
        self.samples.len() == self.capacity
    }

    /// Whether no sample is held.
    pub fn is_empty(&self) -> bool {
        self.samples.len() == 0
    }

    /// Range (max − min) of the yaw over the window \[rad\].
    pub fn yaw_range(&self) -> f64 {
        self.yaw.max() - self.yaw.min()
    }

    /// Largest and smallest heading in the window \[rad\].
    pub fn heading_extrema(&self) -> (f64, f64) {
        (self.heading.max(), self.heading.min())
    }

    /// Yaw of the oldest sample, if any \[rad\].
    pub fn oldest_yaw(&self) -> Option<f64> {
        self.samples.front().map(|&(y, _)| y)
    }

    /// Fraction of valid samples in the window.
    pub fn valid_fraction(&self) -> f64 {
        if self.is_empty() {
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
        // Long enough for the deques' dead prefix to be dropped several times.
        let values: Vec<f64> = (0..400).map(|i| ((i * 7919) % 13) as f64 - 6.0 + 0.01 * i as f64).collect();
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

    #[test]
    fn serde_round_trip_keeps_the_old_layout_and_continues_identically() {
        let mut w = StopWindow::new(7);
        for i in 0..100 {
            w.push(0.01 * i as f64, if i % 2 == 0 { 0.3 } else { -0.3 }, i % 5 != 0);
        }
        let json = serde_json::to_string(&w).unwrap();
        // The layout snapshots have always had: plain sequences, oldest first.
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        let mut fields: Vec<&str> = value.as_object().unwrap().keys().map(String::as_str).collect();
        fields.sort_unstable();
        assert_eq!(fields, ["capacity", "count", "heading", "samples", "valid", "yaw"]);
        assert!(json.starts_with(r#"{"capacity":7,"count":100,"yaw":{"max":[["#), "{json}");
        assert_eq!(value["samples"].as_array().unwrap().len(), 7);
        let mut restored: StopWindow = serde_json::from_str(&json).unwrap();
        assert_eq!(restored, w);
        for i in 100..300 {
            let (y, h, v) = ((i as f64 * 0.37).sin(), (i as f64).cos(), i % 3 != 0);
            w.push(y, h, v);
            restored.push(y, h, v);
            assert_eq!(restored.yaw_range(), w.yaw_range());
            assert_eq!(restored.heading_extrema(), w.heading_extrema());
            assert_eq!(restored.valid_fraction(), w.valid_fraction());
            assert_eq!(restored.oldest_yaw(), w.oldest_yaw());
        }
        assert_eq!(serde_json::to_string(&restored).unwrap(), serde_json::to_string(&w).unwrap());
    }
}
