//! Errors that exit with code 2 (bad input: a file, a name, a parameter)
//! rather than 1, shared by every subcommand.

use anyhow::Result;
use quadplan_core::{ParamValues, Registry};

/// An error that exits with code 2 (bad input) rather than 1.
#[derive(Debug)]
pub(crate) struct BadInput(pub(crate) String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

pub(crate) fn bad(message: impl Into<String>) -> anyhow::Error {
    BadInput(message.into()).into()
}

/// The simulator `name` of the registry with its default parameters; an
/// unknown name is bad input.
pub(crate) fn build_simulator(
    registry: &Registry,
    name: &str,
) -> Result<Box<dyn quadplan_core::Simulator>> {
    registry
        .simulator(name, &ParamValues::default())
        .map_err(|errors| {
            bad(errors
                .iter()
                .map(|e| e.message.clone())
                .collect::<Vec<_>>()
                .join("\n"))
        })
}
