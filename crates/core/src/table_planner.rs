//! One way to write a planner whose parameters are one
//! [`settings_table!`](crate::settings_table): implement [`TablePlanner`]
//! (its name, description and capabilities as constants, the checks across
//! its settings' fields, its answer when the start already counts as the
//! goal, and `solve_with` on settings already read and checked) and it is
//! a [`Planner`]: its parameters are the table's, `check_params` reads the
//! settings with every error at once ([`settings_from`]), and `solve`
//! reads them the same way, begins the run through
//! [`outcome::start`](crate::outcome::start) (the problem checked, the
//! clock started, the hover value found, `at_goal` asked), hands it to
//! `solve_with` and ends it through [`outcome::finish`](crate::outcome::finish)
//! (the statuses' rule and the one `Finished` event). Every built-in
//! planner is written so, and a third-party one can be
//! (`examples/third-party-planner`).

use crate::outcome::{Ending, Started, finish, start};
use crate::params::{ParamDescriptor, ParamError, ParamTable, ParamValues};
use crate::planner::{Capabilities, EventSink, PlanOutcome, Planner, PlannerError};
use crate::problem::Problem;
use crate::simulator::Simulator;
use crate::termination::Termination;

/// A failed check across fields of a settings table: its error, and the
/// parameters it read.
#[derive(Clone, Debug)]
pub struct CrossCheck {
    /// What is wrong, named after the first parameter read.
    pub error: ParamError,
    /// The parameters the check read (full names).
    pub reads: [String; 2],
}

/// The failed check when `lo` (a parameter's full name and value) is above
/// `hi`; `None` when it is not.
pub fn at_most(lo: (&str, f64), hi: (&str, f64)) -> Option<CrossCheck> {
    (lo.1 > hi.1).then(|| CrossCheck {
        error: ParamError {
            name: lo.0.to_string(),
            message: format!("{} = {} is above {} = {}", lo.0, lo.1, hi.0, hi.1),
        },
        reads: [lo.0.to_string(), hi.0.to_string()],
    })
}

/// Settings `T` from `params`: every parameter checked against its
/// descriptor, then `cross` on the values as read (a failed check that read
/// a parameter already wrong is left out: it would repeat that error);
/// every error at once, as [`PlannerError::Params`].
pub fn settings_from<T: ParamTable>(
    params: &ParamValues,
    cross: impl FnOnce(&T) -> Vec<CrossCheck>,
) -> Result<T, PlannerError> {
    let mut descriptors = Vec::new();
    T::describe_params("", &mut descriptors);
    let mut errors = params.validate(&descriptors).err().unwrap_or_default();
    // Reading does not need valid values (every conversion is total); the
    // values are only used when every check passed.
    let read = T::read_params(params, "");
    let failed = cross(&read);
    let wrong = |name: &str| errors.iter().any(|e| e.name == name);
    let kept: Vec<ParamError> = failed
        .into_iter()
        .filter(|c| !c.reads.iter().any(|n| wrong(n)))
        .map(|c| c.error)
        .collect();
    errors.extend(kept);
    if errors.is_empty() {
        Ok(read)
    } else {
        Err(PlannerError::Params(errors))
    }
}

/// What differs between planners whose parameters are one settings table;
/// a type that implements it is a [`Planner`] (see the module docs).
pub trait TablePlanner: Send + Sync {
    /// The settings, declared by [`settings_table!`](crate::settings_table).
    type Settings: ParamTable;

    /// Registry name, e.g. `"global-local"` ([`Planner::name`]).
    const NAME: &'static str;
    /// A paragraph for the "?" button ([`Planner::description`]).
    const DESCRIPTION: &'static str;
    /// What it can do ([`Planner::capabilities`]).
    const CAPABILITIES: Capabilities;
    /// The checks across the settings' fields that ranges cannot state
    /// (`min_duration ≤ max_duration`); none by default.
    fn cross_check(_settings: &Self::Settings) -> Vec<CrossCheck> {
        Vec::new()
    }
    /// The run's answer when the start already counts as the goal, asked
    /// once the problem is checked and the hover value found; `None`: plan.
    /// [`outcome::start_within_tolerance`](crate::outcome::start_within_tolerance)
    /// answers for a planner with an exact goal,
    /// [`outcome::already_at_goal`](crate::outcome::already_at_goal) for a
    /// goal region.
    fn at_goal(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        settings: &Self::Settings,
    ) -> Option<Ending>;

    /// Plans with settings already read and checked, in a run already
    /// `started` (its clock and hover value), and says how it ended;
    /// [`Planner::solve`] then ends it through
    /// [`outcome::finish`](crate::outcome::finish). An `Err` is a problem
    /// or settings this planner refuses.
    fn solve_with(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        settings: &Self::Settings,
        started: Started,
        stop: &Termination,
        events: &mut dyn EventSink,
    ) -> Result<Ending, PlannerError>;

    /// The settings from `params`, every error at once.
    fn settings(params: &ParamValues) -> Result<Self::Settings, PlannerError> {
        settings_from(params, Self::cross_check)
    }
}

impl<T: TablePlanner> Planner for T {
    fn name(&self) -> &str {
        T::NAME
    }

    fn description(&self) -> &str {
        T::DESCRIPTION
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        let mut out = Vec::new();
        T::Settings::describe_params("", &mut out);
        out
    }

    fn capabilities(&self) -> Capabilities {
        T::CAPABILITIES
    }

    fn check_params(&self, params: &ParamValues) -> Result<(), PlannerError> {
        T::settings(params).map(drop)
    }

    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        stop: &Termination,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        let settings = T::settings(params)?;
        let at_goal = || self.at_goal(problem, simulator, &settings);
        let started = match start(problem, simulator, events, at_goal)? {
            Ok(started) => started,
            Err(done) => return Ok(done),
        };
        let ending = self.solve_with(problem, simulator, &settings, started, stop, events)?;
        Ok(finish(events, started.t_start, ending))
    }
}
