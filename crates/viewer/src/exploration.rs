//! What the planner explored, as lines for the 3D view: the global
//! search's segment pool (faint), the graph's chosen path (highlighted) and
//! the sampling planners' trees, rebuilt from the step events'
//! [`Exploration`]s.
//!
//! The lines go to the GPU as one instance buffer that is written only when
//! they change (a new event with exploration, or a different step reached
//! by "Play all steps"), never every frame.

use crate::canvas3d::LineInstance;
use quadplan_core::{Exploration, ExplorationLayer, StepEvent};
use std::sync::Arc;

/// Width of pool and tree lines, points.
const THIN: f32 = 1.0;
/// Width of the chosen path, points.
const PATH_WIDTH: f32 = 3.0;
/// Pool segments: faint grey-blue.
pub const POOL_COLOR: [u8; 4] = [95, 105, 125, 255];
/// Tree edges: teal.
pub const TREE_COLOR: [u8; 4] = [40, 170, 150, 255];
/// The graph's chosen path: bright yellow.
pub const PATH_COLOR: [u8; 4] = [255, 225, 40, 255];

/// The explored lines so far, by layer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExplorationLines {
    /// Pool segments, start to end position.
    pub pool: Vec<[[f32; 3]; 2]>,
    /// The chosen path.
    pub path: Vec<[[f32; 3]; 2]>,
    /// Tree edges.
    pub tree: Vec<[[f32; 3]; 2]>,
}

impl ExplorationLines {
    /// The lines after the events `steps` (in order).
    pub fn from_steps<'a>(steps: impl IntoIterator<Item = &'a StepEvent>) -> Self {
        let mut out = Self::default();
        for e in steps {
            if let Some(x) = &e.exploration {
                out.apply(x);
            }
        }
        out
    }

    /// Adds (or, on `reset`, replaces) one event's lines.
    pub fn apply(&mut self, x: &Exploration) {
        let layer = match x.layer {
            ExplorationLayer::Pool => &mut self.pool,
            ExplorationLayer::Path => &mut self.path,
            ExplorationLayer::Tree => &mut self.tree,
        };
        if x.reset {
            layer.clear();
        }
        layer.extend_from_slice(&x.lines);
    }

    /// Lines in all layers.
    pub fn len(&self) -> usize {
        self.pool.len() + self.path.len() + self.tree.len()
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The GPU instances: pool first, then trees, the path last (on top
    /// where depths tie).
    pub fn instances(&self) -> Arc<Vec<LineInstance>> {
        let mut out = Vec::with_capacity(self.len());
        let mut add = |lines: &[[[f32; 3]; 2]], width: f32, color: [u8; 4]| {
            out.extend(lines.iter().map(|[a, b]| LineInstance {
                a: *a,
                width,
                b: *b,
                color,
            }));
        };
        add(&self.pool, THIN, POOL_COLOR);
        add(&self.tree, THIN, TREE_COLOR);
        add(&self.path, PATH_WIDTH, PATH_COLOR);
        Arc::new(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::StepKind;

    fn event(layer: ExplorationLayer, reset: bool, n: usize) -> StepEvent {
        let mut e = StepEvent::note(StepKind::Progress, 0.0, "");
        e.exploration = Some(Exploration {
            layer,
            reset,
            lines: (0..n)
                .map(|i| [[i as f32, 0.0, 0.0], [i as f32, 1.0, 0.0]])
                .collect(),
        });
        e
    }

    #[test]
    fn lines_accumulate_per_layer_and_a_reset_starts_the_layer_again() {
        let steps = [
            event(ExplorationLayer::Pool, true, 5),
            event(ExplorationLayer::Path, true, 2),
            event(ExplorationLayer::Pool, false, 3),
            event(ExplorationLayer::Path, true, 4),
            event(ExplorationLayer::Tree, true, 7),
            event(ExplorationLayer::Tree, false, 1),
        ];
        let x = ExplorationLines::from_steps(&steps);
        assert_eq!((x.pool.len(), x.path.len(), x.tree.len()), (8, 4, 8));
        let up_to_two = ExplorationLines::from_steps(&steps[..2]);
        assert_eq!((up_to_two.pool.len(), up_to_two.path.len()), (5, 2));
        let inst = x.instances();
        assert_eq!(inst.len(), 20);
        assert_eq!(
            inst.last().unwrap().color,
            PATH_COLOR,
            "the path drawn last"
        );
        let again = ExplorationLines::from_steps(&steps[4..5]);
        assert_eq!(again.tree.len(), 7);
    }
}
