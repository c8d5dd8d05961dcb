//! The splitting rule: long or sensitive segments are split in two at
//! their simulated midpoint, so the chain stays exactly joined.

use super::LocalSettings;
use super::eval::SegmentSensitivities;
use quadplan_core::{Problem, Segment, Simulator};

/// Splits segments per the splitting rule, with `sens` (each segment's, as
/// the last iteration computed them) as the indicator of stiffness;
/// returns whether any was split.
pub(super) fn split_long(
    problem: &Problem,
    sim: &dyn Simulator,
    segs: &mut Vec<Segment>,
    sens: Option<&[SegmentSensitivities]>,
    s: &LocalSettings,
) -> bool {
    let mut out = Vec::with_capacity(segs.len());
    let mut changed = false;
    for (i, seg) in segs.iter().enumerate() {
        let stiff = sens.is_some_and(|all| {
            all[i]
                .0
                .wrt_start
                .iter()
                .flatten()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                > s.max_sensitivity
        });
        let long = seg.duration > s.max_segment_duration;
        if (long || stiff)
            && segs.len() + (out.len() - i) < s.max_segments
            && seg.duration > 2.0 * s.min_duration
        {
            let half = Segment {
                duration: seg.duration / 2.0,
                ..*seg
            };
            if let Ok(mid) = sim.end_state(&problem.quadrotor, &half) {
                out.push(half);
                out.push(Segment { start: mid, ..half });
                changed = true;
                continue;
            }
        }
        out.push(*seg);
    }
    *segs = out;
    changed
}
