//! "Save plan as…": the shown plan written for another tool by
//! `quadplan_export` (the same exporter as `quadplan-cli export`), from the
//! flight the selected simulator re-simulates.

use super::QuadplanApp;
use quadplan_export::{Format, Options};
use std::path::Path;

impl QuadplanApp {
    /// Writes the shown plan to `path` in `format`; the message line says
    /// what the exporter reported, or why nothing was written.
    pub fn export_plan_to(&mut self, format: Format, path: &Path) {
        let Some(shown) = &self.shared.shown.plan else {
            return self
                .shared
                .error("No plan to save: run the planner or open a plan");
        };
        let sim = match self.modules.simulator(&self.shared.registry) {
            Ok(sim) => sim,
            Err(e) => return self.shared.error(format!("simulator: {}", e.join("; "))),
        };
        let problem = &self.shared.doc.problem;
        let exported = quadplan_export::export(
            format,
            problem,
            sim.as_ref(),
            &shown.plan,
            &Options::default(),
        );
        let message = match exported {
            Ok(out) => match std::fs::write(path, &out.bytes) {
                Ok(()) => Ok(format!(
                    "Saved {}\n{}",
                    path.display(),
                    out.report.join("\n")
                )),
                Err(e) => Err(format!("{}: cannot write: {e}", path.display())),
            },
            Err(e) => Err(format!(
                "{}: not written as {}: {e:#}",
                path.display(),
                format.label()
            )),
        };
        match message {
            Ok(m) => self.shared.note(m),
            Err(e) => self.shared.error(e),
        }
    }
}
