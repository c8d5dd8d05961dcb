//! The built-in demo problem: the earlier tool's wall task, so the first
//! thing a new user sees is a scene, a start, a goal and a Start button.

use quadplan_core::Problem;
use std::path::Path;

/// The demo problem file's text (`assets/problems/wall.toml`, through the
/// link `crates/viewer/assets/wall.toml` so that the packaged crate has it).
pub const DEMO_TOML: &str = include_str!("../assets/wall.toml");

/// The name the demo problem's errors and title use.
pub const DEMO_FILE_NAME: &str = "wall.toml";

/// The demo problem.
///
/// # Panics
/// Never in a released build: the text is compiled in and a test parses it.
pub fn demo_problem() -> Problem {
    Problem::from_toml_str(DEMO_TOML, Path::new(DEMO_FILE_NAME))
        .expect("the built-in demo problem parses (tested)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_problem_is_the_wall_task() {
        let p = demo_problem();
        assert_eq!(p.start.pos_in_world.x, 6.0);
        assert_eq!(p.goal.pos_in_world.x, 1.0);
        assert_eq!(p.scene.obstacles().len(), 4);
        assert!(p.validate().is_empty(), "{:?}", p.validate());
    }
}
