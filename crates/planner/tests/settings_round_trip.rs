//! Every settings struct's parameters land in the right field: each
//! parameter, set alone to a valid value other than its default, is read by
//! `from_params` into exactly its own field (checked against a setter
//! written here, independently of the settings tables), every other field
//! keeping its default; and `to_params` reads back to the same settings.
//! This guards what a parameter written three times (field, descriptor,
//! parsing by name) could get wrong: a name read into the wrong field, a
//! missing or extra descriptor, a prefix or a rename lost.

use quadplan_core::{ParamDescriptor, ParamKind, ParamValues};
use quadplan_planner::local::LocalSettings;
use quadplan_planner::{GlobalLocalSettings, RrtSqpSettings, SamplingSettings, SstSettings};
use quadplan_sim::{Method, Rk4Settings, Rk45Settings};
use std::fmt::Debug;

/// Sets one field from a parameter's value, as the parameter means it.
type Setter<T> = Box<dyn Fn(&mut T, f64)>;

/// `(name, setter)` pairs of a settings struct `T`, in the parameters'
/// order.
macro_rules! fields {
    ($t:ty; $($name:literal => |$s:ident, $x:ident| $body:expr),* $(,)?) => {
        vec![$((
            $name,
            Box::new(|$s: &mut $t, $x: f64| $body) as Setter<$t>,
        )),*]
    };
}

/// A valid value of `d` other than its default, away from the default's
/// neighbours where the range allows (so that an off-by-one shows).
fn other_value(d: &ParamDescriptor) -> f64 {
    let v = match d.kind {
        ParamKind::Bool => 1.0 - d.default,
        ParamKind::Integer => {
            if d.default + 3.0 <= d.max {
                d.default + 3.0
            } else {
                d.max.min(d.default - 1.0).max(d.min)
            }
        }
        ParamKind::Real => {
            if d.default < d.max {
                d.default + (d.max - d.default) * 0.375
            } else {
                d.min + (d.default - d.min) * 0.375
            }
        }
    };
    assert_ne!(v, d.default, "{}: no other valid value", d.name);
    assert!(d.check(v).is_ok(), "{}: {v} is not valid", d.name);
    v
}

/// Checks the round trip for one settings struct: `fields` names every
/// parameter, in the descriptors' order, with its setter.
fn check<T: Clone + Debug + Default + PartialEq>(
    descriptors: Vec<ParamDescriptor>,
    read: impl Fn(&ParamValues) -> T,
    write: impl Fn(&T) -> ParamValues,
    fields: Vec<(&str, Setter<T>)>,
) {
    let names: Vec<&str> = descriptors.iter().map(|d| d.name.as_str()).collect();
    let expected_names: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, expected_names, "parameters and fields differ");
    assert_eq!(read(&ParamValues::default()), T::default());
    assert_eq!(read(&ParamValues::defaults(&descriptors)), T::default());
    let mut all = ParamValues::default();
    let mut all_expected = T::default();
    for (d, (name, set)) in descriptors.iter().zip(&fields) {
        let value = other_value(d);
        let mut one = ParamValues::default();
        one.set(name, value);
        let mut expected = T::default();
        set(&mut expected, value);
        assert_ne!(expected, T::default(), "{name}: the setter changed nothing");
        let got = read(&one);
        assert_eq!(got, expected, "{name} = {value} read into the wrong field");
        assert_eq!(write(&got).0[*name], value, "{name}: to_params");
        all.set(name, value);
        set(&mut all_expected, value);
    }
    assert!(all.validate(&descriptors).is_ok());
    let got = read(&all);
    assert_eq!(got, all_expected, "every parameter set at once");
    assert_eq!(write(&got), all, "to_params of every parameter set at once");
    assert_eq!(read(&write(&got)), got);
}

/// The sampling parameters, set inside `T` through `of`.
fn sampling_fields<T: 'static>(
    of: fn(&mut T) -> &mut SamplingSettings,
) -> Vec<(&'static str, Setter<T>)> {
    let own = fields![SamplingSettings;
        "seed" => |s, x| s.seed = x as u64,
        "goal_radius" => |s, x| s.goal.radius = x,
        "goal_velocity_tolerance" => |s, x| s.goal.velocity_tolerance = x,
        "goal_attitude_tolerance" => |s, x| s.goal.attitude_tolerance = x,
        "goal_bias" => |s, x| s.goal_bias = x,
        "min_duration" => |s, x| s.min_duration = x,
        "max_duration" => |s, x| s.max_duration = x,
        "actuator_variation" => |s, x| s.actuator_variation = x,
        "tilt_variation" => |s, x| s.tilt_variation = x,
        "yaw_variation" => |s, x| s.yaw_variation = x,
        "controls_per_extension" => |s, x| s.controls_per_extension = x as usize,
        "goal_controls" => |s, x| s.goal_controls = x as usize,
        "clearance_margin" => |s, x| s.clearance_margin = x,
        "max_tilt" => |s, x| s.max_tilt = x,
        "sample_tilt" => |s, x| s.sample_tilt = x,
        "sample_speed" => |s, x| s.sample_speed = x,
        "sample_rate" => |s, x| s.sample_rate = x,
        "attitude_weight" => |s, x| s.attitude_weight = x,
        "velocity_weight" => |s, x| s.velocity_weight = x,
        "rate_weight" => |s, x| s.rate_weight = x,
        "wait_bias" => |s, x| s.wait_bias = x,
        "time_weight" => |s, x| s.time_weight = x,
        "nearest_checks" => |s, x| s.nearest_checks = x as usize,
        "max_nodes" => |s, x| s.max_nodes = x as usize,
        "progress_every" => |s, x| s.progress_every = x as usize,
    ];
    own.into_iter()
        .map(|(name, set)| {
            let inner: Setter<T> = Box::new(move |t: &mut T, x: f64| set(of(t), x));
            (name, inner)
        })
        .collect()
}

/// The local search's parameters, set inside `T` through `of`.
fn local_fields<T: 'static>(
    of: fn(&mut T) -> &mut LocalSettings,
) -> Vec<(&'static str, Setter<T>)> {
    let own = fields![LocalSettings;
        "tolerance" => |s, x| s.tolerance = x,
        "sqp_max_iterations" => |s, x| s.max_iterations = x as usize,
        "max_segment_duration" => |s, x| s.max_segment_duration = x,
        "duration_weight" => |s, x| s.duration_weight = x,
        "moving_duration_weight" => |s, x| s.moving_duration_weight = x,
        "polish_below" => |s, x| s.polish_below = x,
        "max_sensitivity" => |s, x| s.max_sensitivity = x,
        "max_segments" => |s, x| s.max_segments = x as usize,
        "sqp_min_duration" => |s, x| s.min_duration = x,
        "sqp_max_duration" => |s, x| s.max_duration = x,
        "sqp_max_tilt" => |s, x| s.max_tilt = x,
        "activation_distance" => |s, x| s.activation_distance = x,
        "quasi_newton" => |s, x| s.quasi_newton = x == 1.0,
        "samples_per_segment" => |s, x| s.samples_per_segment = x as usize,
    ];
    own.into_iter()
        .map(|(name, set)| {
            let inner: Setter<T> = Box::new(move |t: &mut T, x: f64| set(of(t), x));
            (name, inner)
        })
        .collect()
}

/// The generated `from_params` of a table whose values are valid.
fn read<T>(
    from_params: fn(&ParamValues) -> Result<T, Vec<quadplan_core::ParamError>>,
) -> impl Fn(&ParamValues) -> T {
    move |v| from_params(v).expect("valid values")
}

#[test]
fn local_parameters_round_trip() {
    type S = LocalSettings;
    check::<S>(
        S::parameters(),
        read(S::from_params),
        S::to_params,
        local_fields(|s| s),
    );
}

#[test]
fn sampling_parameters_round_trip() {
    type S = SamplingSettings;
    check::<S>(
        S::parameters(),
        read(S::from_params),
        S::to_params,
        sampling_fields(|s| s),
    );
}

#[test]
fn sst_parameters_round_trip() {
    type S = SstSettings;
    let mut fields = sampling_fields::<S>(|s| &mut s.sampling);
    fields.extend(fields![S;
        "selection_radius" => |s, x| s.selection_radius = x,
        "witness_radius" => |s, x| s.witness_radius = x,
        "max_iterations" => |s, x| s.max_iterations = x as usize,
    ]);
    check::<S>(S::parameters(), read(S::from_params), S::to_params, fields);
}

#[test]
fn rrt_sqp_parameters_round_trip() {
    type S = RrtSqpSettings;
    let mut fields = sampling_fields::<S>(|s| &mut s.rrt);
    fields.extend(fields![S;
        "rrt_time_limit" => |s, x| s.rrt_time_limit = x,
        "max_rounds" => |s, x| s.max_rounds = x as usize,
        "local_clearance_margin" => |s, x| s.local_clearance_margin = x,
    ]);
    fields.extend(local_fields::<S>(|s| &mut s.local));
    check::<S>(S::parameters(), read(S::from_params), S::to_params, fields);
}

#[test]
fn global_local_parameters_round_trip() {
    type S = GlobalLocalSettings;
    let mut fields = fields![S;
        "seed" => |s, x| s.seed = x as u64,
        "threads" => |s, x| s.threads = x as usize,
        "segment_duration" => |s, x| s.segment_duration = x,
        "segments_per_cubic_metre" => |s, x| s.segments_per_cubic_metre = x,
        "actuator_variation" => |s, x| s.actuator_variation = x,
        "max_rounds" => |s, x| s.max_rounds = x as usize,
        "local_time_limit" => |s, x| s.local_time_limit = x,
        "neighbours" => |s, x| s.neighbours = x as usize,
        "nominal_speed" => |s, x| s.nominal_speed = x,
        "clearance_margin" => |s, x| s.clearance_margin = x,
        "passage_analysis" => |s, x| s.passage_analysis = x == 1.0,
        "added_segments" => |s, x| s.added_segments = x as usize,
        "improve" => |s, x| s.improve = x == 1.0,
        "cost_threshold" => |s, x| s.cost_threshold = x,
    ];
    fields.extend(local_fields::<S>(|s| &mut s.local));
    check::<S>(S::parameters(), read(S::from_params), S::to_params, fields);
}

#[test]
fn rk45_parameters_round_trip() {
    type S = Rk45Settings;
    let fields = fields![S;
        "rel_tol" => |s, x| s.rel_tol = x,
        "abs_tol" => |s, x| s.abs_tol = x,
        "max_steps" => |s, x| s.max_steps = x as u64,
        "min_step_secs" => |s, x| s.min_step_secs = x,
        "max_step_secs" => |s, x| s.max_step_secs = x,
        "initial_step_secs" => |s, x| s.initial_step_secs = x,
        "safety" => |s, x| s.safety = x,
        "min_factor" => |s, x| s.min_factor = x,
        "max_factor" => |s, x| s.max_factor = x,
        "beta" => |s, x| s.beta = x,
        "sensitivity_error_control" => |s, x| s.sensitivity_error_control = x == 1.0,
        "dop853" => |s, x| s.method = if x == 1.0 { Method::Dop853 } else { Method::Dopri5 },
    ];
    check::<S>(S::parameters(), read(S::from_params), S::to_params, fields);
}

#[test]
fn rk4_parameters_round_trip() {
    type S = Rk4Settings;
    let fields = fields![S; "step" => |s, x| s.step_secs = x];
    check::<S>(S::parameters(), read(S::from_params), S::to_params, fields);
}
