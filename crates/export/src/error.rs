//! The export crate's errors.

/// Why a plan could not be exported; its text says what to do about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExportError {
    /// The plan has nothing to fly: no segments, or too short for the
    /// format's time step.
    NothingToFly(String),
    /// Re-simulating the plan failed (the segment and the simulator's
    /// reason).
    Simulation(String),
    /// The format cannot hold this plan: more pieces than a Crazyflie
    /// stores, no polynomial that fits, or a problem that is not one of
    /// dynobench's.
    Unsupported(String),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::NothingToFly(m)
            | ExportError::Simulation(m)
            | ExportError::Unsupported(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ExportError {}

/// The export crate's result: [`ExportError`] unless said otherwise.
pub type Result<T, E = ExportError> = std::result::Result<T, E>;
