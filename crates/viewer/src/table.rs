//! A plan as a table: one row per time point with time, the 12 state
//! variables and the 4 actuators, grouped by segment; and its CSV.

use quadplan_core::PlanSample;
use quadplan_core::state::STATE_NAMES;
use std::fmt::Write as _;

/// The table's columns after `segment` and `time`.
pub fn value_columns() -> Vec<&'static str> {
    STATE_NAMES
        .iter()
        .copied()
        .chain(["d1", "d2", "d3", "d4"])
        .collect()
}

/// One group of rows: a segment.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentRows {
    /// Segment index, from 0.
    pub segment: usize,
    /// Its rows, in time order; the first and the last sample of the
    /// segment are always among them.
    pub rows: Vec<PlanSample>,
}

/// The rows of a plan's table: `samples` thinned to at most one row every
/// `step_secs` within each segment, keeping each segment's first and last.
pub fn plan_rows(samples: &[PlanSample], step_secs: f64) -> Vec<SegmentRows> {
    let mut groups: Vec<SegmentRows> = Vec::new();
    for s in samples {
        match groups.last_mut() {
            Some(g) if g.segment == s.segment => g.rows.push(*s),
            _ => groups.push(SegmentRows {
                segment: s.segment,
                rows: vec![*s],
            }),
        }
    }
    for g in &mut groups {
        let all = std::mem::take(&mut g.rows);
        let last = all.len().saturating_sub(1);
        let mut next_time = f64::NEG_INFINITY;
        for (i, s) in all.into_iter().enumerate() {
            if i == 0 || i == last || s.time_secs >= next_time - 1e-9 {
                next_time = s.time_secs + step_secs;
                g.rows.push(s);
            }
        }
    }
    groups
}

/// The table as CSV: a header line `segment,time_s,x,…,d4`, then one line
/// per row.
pub fn to_csv(groups: &[SegmentRows]) -> String {
    let mut out = String::from("segment,time_s");
    for c in value_columns() {
        out.push(',');
        out.push_str(c);
    }
    out.push('\n');
    for g in groups {
        for s in &g.rows {
            let _ = write!(out, "{},{}", g.segment, s.time_secs);
            for v in s.state.to_array().iter().chain(&s.actuators.0) {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::math::Vec3;
    use quadplan_core::{Actuators, State};

    fn samples() -> Vec<PlanSample> {
        (0..=20)
            .map(|k| PlanSample {
                time_secs: f64::from(k) * 0.01 + if k > 10 { -0.01 } else { 0.0 },
                segment: usize::from(k > 10),
                state: State::at_rest(Vec3::new(f64::from(k), 0.0, 1.0)),
                actuators: Actuators::uniform(2.0 + f64::from(k)),
            })
            .collect()
    }

    #[test]
    fn rows_are_grouped_by_segment_and_keep_segment_ends() {
        let groups = plan_rows(&samples(), 0.045);
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[0].segment, 0);
        assert_eq!(groups[0].rows.first().unwrap().state.pos_in_world.x, 0.0);
        assert_eq!(groups[0].rows.last().unwrap().state.pos_in_world.x, 10.0);
        assert!(
            groups[0].rows.len() < 11,
            "thinned: {}",
            groups[0].rows.len()
        );
        assert_eq!(groups[1].rows.last().unwrap().state.pos_in_world.x, 20.0);
    }

    #[test]
    fn csv_has_a_header_and_one_line_per_row_with_18_fields() {
        let groups = plan_rows(&samples(), 0.0);
        let csv = to_csv(&groups);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "segment,time_s,x,y,z,roll,pitch,yaw,u,v,w,p,q,r,d1,d2,d3,d4"
        );
        assert_eq!(lines.len(), 1 + 21);
        assert!(lines.iter().all(|l| l.split(',').count() == 18));
        assert!(lines[1].starts_with("0,0,0,0,1,"), "{}", lines[1]);
        assert!(lines[21].starts_with("1,"), "{}", lines[21]);
        assert!(lines[21].ends_with(",22,22,22,22"), "{}", lines[21]);
    }
}
