//! [`FrameBench`]: `--bench-frames`, the frame-time measurement.

use eframe::egui;

/// Frame-time measurement (`--bench-frames`): the camera orbits every
/// frame and the time between frames is recorded.
pub(crate) struct FrameBench {
    frames: usize,
    last: Option<std::time::Instant>,
    times_secs: Vec<f64>,
}

impl FrameBench {
    /// Measures `frames` frames.
    pub fn new(frames: usize) -> Self {
        Self {
            frames,
            last: None,
            times_secs: Vec::with_capacity(frames),
        }
    }

    /// Records a frame; whether all have been measured.
    pub fn frame(&mut self) -> bool {
        let now = std::time::Instant::now();
        if let Some(last) = self.last {
            self.times_secs.push((now - last).as_secs_f64());
        }
        self.last = Some(now);
        self.times_secs.len() >= self.frames
    }

    /// The measurement, in one line.
    pub fn report(
        &self,
        triangles: usize,
        points: usize,
        lines: usize,
        size: egui::Vec2,
    ) -> String {
        let mut t = self.times_secs.clone();
        t.sort_by(f64::total_cmp);
        let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
        let median = t.get(t.len() / 2).copied().unwrap_or(0.0);
        format!(
            "frames {}, {triangles} triangles, {points} points, {lines} exploration lines, {:.0}x{:.0} points: mean {:.1} ms, median {:.1} ms, max {:.1} ms",
            t.len(),
            size.x,
            size.y,
            mean * 1e3,
            median * 1e3,
            t.last().copied().unwrap_or(0.0) * 1e3
        )
    }
}
