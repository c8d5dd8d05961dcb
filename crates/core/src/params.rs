//! Parameter descriptors and values, validated all at once.
//!
//! Every module (simulator, planner, view) declares its parameters once as
//! [`ParamDescriptor`]s; the CLI and the app list, edit and validate them
//! generically through [`ParamValues`].

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What kind of number a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamKind {
    /// A real number.
    Real,
    /// A whole number (stored as `f64`, must have no fractional part).
    Integer,
    /// A flag: `0` or `1` (also `true` / `false` when parsed).
    Bool,
}

/// One parameter of a module.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamDescriptor {
    /// Name, e.g. `"segment_duration"`.
    pub name: String,
    /// One sentence for the "?" button and `list`.
    pub description: String,
    /// Unit, e.g. `"s"`, or empty for dimensionless.
    pub unit: String,
    /// Kind of value.
    pub kind: ParamKind,
    /// Default value.
    pub default: f64,
    /// Smallest valid value (inclusive).
    pub min: f64,
    /// Largest valid value (inclusive).
    pub max: f64,
}

impl ParamDescriptor {
    /// A real parameter.
    pub fn real(
        name: &str,
        description: &str,
        unit: &str,
        default: f64,
        min: f64,
        max: f64,
    ) -> Self {
        Self {
            name: name.into(),
            description: description.into(),
            unit: unit.into(),
            kind: ParamKind::Real,
            default,
            min,
            max,
        }
    }

    /// An integer parameter.
    pub fn integer(name: &str, description: &str, default: u64, min: u64, max: u64) -> Self {
        Self {
            kind: ParamKind::Integer,
            ..Self::real(
                name,
                description,
                "",
                default as f64,
                min as f64,
                max as f64,
            )
        }
    }

    /// A flag.
    pub fn flag(name: &str, description: &str, default: bool) -> Self {
        Self {
            kind: ParamKind::Bool,
            ..Self::real(
                name,
                description,
                "",
                f64::from(u8::from(default)),
                0.0,
                1.0,
            )
        }
    }

    /// Checks one value against this descriptor.
    pub fn check(&self, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{} = {value} is not a finite number", self.name));
        }
        if value < self.min || value > self.max {
            return Err(format!(
                "{} = {value} is outside its range [{}, {}]",
                self.name, self.min, self.max
            ));
        }
        if matches!(self.kind, ParamKind::Integer | ParamKind::Bool) && value.fract() != 0.0 {
            return Err(format!("{} = {value} must be a whole number", self.name));
        }
        Ok(())
    }

    /// Parses a value written by a user (`"3"`, `"1e-6"`, `"true"`).
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        let v = match (self.kind, t) {
            (ParamKind::Bool, "true" | "yes" | "on") => 1.0,
            (ParamKind::Bool, "false" | "no" | "off") => 0.0,
            _ => t
                .parse::<f64>()
                .map_err(|_| format!("{} = {t:?} is not a number", self.name))?,
        };
        self.check(v).map(|()| v)
    }
}

/// One problem with a set of parameter values.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ParamError {
    /// The parameter's name.
    pub name: String,
    /// What is wrong, naming the parameter.
    pub message: String,
}

/// Values by parameter name. Missing names take their defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ParamValues(pub BTreeMap<String, f64>);

impl ParamValues {
    /// Every descriptor at its default.
    pub fn defaults(descriptors: &[ParamDescriptor]) -> Self {
        Self(
            descriptors
                .iter()
                .map(|d| (d.name.clone(), d.default))
                .collect(),
        )
    }

    /// Sets a value.
    pub fn set(&mut self, name: &str, value: f64) -> &mut Self {
        self.0.insert(name.to_string(), value);
        self
    }

    /// The value of `name`, or its default among `descriptors`.
    ///
    /// # Panics
    /// If `name` is not among `descriptors`: that is a bug in the module.
    pub fn get(&self, descriptors: &[ParamDescriptor], name: &str) -> f64 {
        self.0.get(name).copied().unwrap_or_else(|| {
            descriptors
                .iter()
                .find(|d| d.name == name)
                .unwrap_or_else(|| panic!("module asked for undeclared parameter {name:?}"))
                .default
        })
    }

    /// Parses `NAME=VALUE` assignments (as the CLI's `--param` takes them)
    /// against `descriptors`; every error at once, each naming the
    /// assignment or the parameter. Unknown names get the nearest valid one
    /// as a hint; an error whose `name` is not among `descriptors` is such
    /// an unknown name (or an assignment without `=`, whose `name` is the
    /// whole text).
    pub fn parse_assignments<S: AsRef<str>>(
        pairs: &[S],
        descriptors: &[ParamDescriptor],
    ) -> Result<Self, Vec<ParamError>> {
        let mut values = Self::default();
        let mut errors = Vec::new();
        for pair in pairs {
            let pair = pair.as_ref();
            let Some((name, text)) = pair.split_once('=') else {
                errors.push(ParamError {
                    name: pair.to_string(),
                    message: format!("{pair:?}: expected NAME=VALUE"),
                });
                continue;
            };
            let name = name.trim();
            match descriptors.iter().find(|d| d.name == name) {
                Some(d) => match d.parse(text) {
                    Ok(v) => {
                        values.set(name, v);
                    }
                    Err(message) => errors.push(ParamError {
                        name: name.to_string(),
                        message,
                    }),
                },
                None => errors.push(unknown(name, descriptors)),
            }
        }
        if errors.is_empty() {
            Ok(values)
        } else {
            Err(errors)
        }
    }

    /// Checks every value: unknown names (with the nearest valid one),
    /// non-finite numbers, values out of range. Returns every error.
    pub fn validate(&self, descriptors: &[ParamDescriptor]) -> Result<(), Vec<ParamError>> {
        let mut errors = Vec::new();
        for (name, &value) in &self.0 {
            match descriptors.iter().find(|d| &d.name == name) {
                Some(d) => {
                    if let Err(message) = d.check(value) {
                        errors.push(ParamError {
                            name: name.clone(),
                            message,
                        });
                    }
                }
                None => errors.push(unknown(name, descriptors)),
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}

/// "unknown parameter", with the nearest valid name as a hint.
fn unknown(name: &str, descriptors: &[ParamDescriptor]) -> ParamError {
    let names: Vec<&str> = descriptors.iter().map(|d| d.name.as_str()).collect();
    let hint = nearest(name, &names)
        .map(|n| format!("; did you mean {n:?}?"))
        .unwrap_or_default();
    ParamError {
        name: name.to_string(),
        message: format!("unknown parameter {name:?}{hint}"),
    }
}

/// The candidate closest to `word` by edit distance, if it is close enough
/// to be a plausible typo.
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

// ---------------------------------------------------------------------------
// Settings tables: each settings struct declared once, by `settings_table!`.

/// The Rust type of a parameter's value in a settings struct, and its
/// conversion from and to the `f64` that [`ParamValues`] holds.
pub trait ParamValue: Copy {
    /// The kind of the parameter's descriptor.
    const KIND: ParamKind;
    /// The range of a parameter declared without one: `[0, 1]` for a flag,
    /// the type's own range otherwise.
    const FULL_RANGE: (f64, f64);
    /// The value of a validated number: integers are truncated (a
    /// validated whole number converts exactly), a flag is on unless `0`.
    fn from_param(value: f64) -> Self;
    /// The number that stands for this value.
    fn to_param(self) -> f64;
}

impl ParamValue for f64 {
    const KIND: ParamKind = ParamKind::Real;
    const FULL_RANGE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);
    fn from_param(value: f64) -> Self {
        value
    }
    fn to_param(self) -> f64 {
        self
    }
}

impl ParamValue for bool {
    const KIND: ParamKind = ParamKind::Bool;
    const FULL_RANGE: (f64, f64) = (0.0, 1.0);
    fn from_param(value: f64) -> Self {
        value != 0.0
    }
    fn to_param(self) -> f64 {
        f64::from(u8::from(self))
    }
}

macro_rules! integer_param_value {
    ($($t:ty),*) => {$(
        impl ParamValue for $t {
            const KIND: ParamKind = ParamKind::Integer;
            const FULL_RANGE: (f64, f64) = (0.0, <$t>::MAX as f64);
            fn from_param(value: f64) -> Self {
                value as $t
            }
            fn to_param(self) -> f64 {
                self as f64
            }
        }
    )*};
}
integer_param_value!(u32, u64, usize);

/// A settings struct declared by [`settings_table!`](crate::settings_table):
/// its parameters described, read and written under their names, each name
/// after a `prefix` (empty but for a table nested in another under a
/// prefix).
pub trait ParamTable: Sized {
    /// Appends the descriptors of the parameters, in declared order.
    fn describe_params(prefix: &str, out: &mut Vec<ParamDescriptor>);
    /// The settings from `values`, which are assumed valid (see
    /// [`ParamValues::validate`]); missing names take their defaults.
    fn read_params(values: &ParamValues, prefix: &str) -> Self;
    /// Sets the value of every parameter to these settings' own.
    fn write_params(&self, prefix: &str, out: &mut ParamValues);
}

/// One parameter row of a [`settings_table!`](crate::settings_table): the
/// descriptor's text and numbers in the parameter's raw type `R`, and the
/// conversion between `R` and the field's type `T` (the identity unless the
/// row says `via`).
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec<R, T> {
    /// The parameter's name (the field's, unless the row says `name`).
    pub name: &'static str,
    /// One sentence for the "?" button and `list`.
    pub description: &'static str,
    /// Unit, or empty for dimensionless.
    pub unit: &'static str,
    /// Default value.
    pub default: R,
    /// Smallest and largest valid value; `None` for [`ParamValue::FULL_RANGE`].
    pub range: Option<(R, R)>,
    /// The field's value of a raw value.
    pub from: fn(R) -> T,
    /// The raw value of a field's value.
    pub to: fn(T) -> R,
}

impl<R: ParamValue, T: Copy> ParamSpec<R, T> {
    fn full_name(&self, prefix: &str) -> String {
        format!("{prefix}{}", self.name)
    }

    /// Appends the descriptor.
    pub fn describe(&self, prefix: &str, out: &mut Vec<ParamDescriptor>) {
        let (min, max) = self
            .range
            .map_or(R::FULL_RANGE, |(lo, hi)| (lo.to_param(), hi.to_param()));
        out.push(ParamDescriptor {
            name: self.full_name(prefix),
            description: self.description.into(),
            unit: self.unit.into(),
            kind: R::KIND,
            default: self.default.to_param(),
            min,
            max,
        });
    }

    /// The field's value from `values`, or the default.
    pub fn read(&self, values: &ParamValues, prefix: &str) -> T {
        let raw = values
            .0
            .get(&self.full_name(prefix))
            .copied()
            .unwrap_or_else(|| self.default.to_param());
        (self.from)(R::from_param(raw))
    }

    /// Sets the parameter to the field's `value`.
    pub fn write(&self, value: &T, prefix: &str, out: &mut ParamValues) {
        out.set(&self.full_name(prefix), (self.to)(*value).to_param());
    }

    /// The field's default.
    pub fn default_value(&self) -> T {
        (self.from)(self.default)
    }
}

/// A field of a [`settings_table!`](crate::settings_table) that is itself a
/// settings table: its parameters join the outer table's at the field's
/// place, each name after `prefix`.
#[derive(Clone, Copy, Debug)]
pub struct Nested<T> {
    /// Put before each of the inner table's names (often empty).
    pub prefix: &'static str,
    table: std::marker::PhantomData<fn() -> T>,
}

impl<T: ParamTable + Default> Nested<T> {
    /// The inner table under `prefix`.
    pub const fn new(prefix: &'static str) -> Self {
        Self {
            prefix,
            table: std::marker::PhantomData,
        }
    }

    /// Appends the inner table's descriptors.
    pub fn describe(&self, prefix: &str, out: &mut Vec<ParamDescriptor>) {
        T::describe_params(&format!("{prefix}{}", self.prefix), out);
    }

    /// The inner settings from `values`.
    pub fn read(&self, values: &ParamValues, prefix: &str) -> T {
        T::read_params(values, &format!("{prefix}{}", self.prefix))
    }

    /// Sets the inner table's parameters to `value`'s.
    pub fn write(&self, value: &T, prefix: &str, out: &mut ParamValues) {
        value.write_params(&format!("{prefix}{}", self.prefix), out);
    }

    /// The inner table's defaults.
    pub fn default_value(&self) -> T {
        T::default()
    }
}

/// Declares a field-less enum and its `ALL` constant (every variant, in
/// the order of declaration) from one list, so that no variant can be left
/// out of `ALL`. [`Limited`](crate::Limited) and quadplan-export's `Format`
/// are declared so.
///
/// ```
/// quadplan_core::enum_with_all! {
///     /// Colours.
///     #[derive(Clone, Copy, Debug, PartialEq)]
///     pub enum Colour {
///         /// Red.
///         Red,
///         /// Green.
///         Green,
///     }
/// }
/// assert_eq!(Colour::ALL, [Colour::Red, Colour::Green]);
/// ```
#[macro_export]
macro_rules! enum_with_all {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $($(#[$doc:meta])* $variant:ident,)+
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $($(#[$doc])* $variant,)+
        }

        impl $name {
            /// Every variant, in the order of declaration.
            pub const ALL: [$name; [$($name::$variant),+].len()] = [$($name::$variant),+];
        }
    };
}

/// Declares a settings struct and its parameters in one table: each field
/// once, with its default, range, unit and description.
///
/// From the table it generates
///
/// * the struct, each field documented by its description, any doc lines
///   written above it, and its default, range and unit;
/// * `Default`, the declared defaults;
/// * `parameters() -> Vec<ParamDescriptor>`, in the declared order, each
///   name the field's identifier (`stringify!`), each kind the field
///   type's ([`ParamValue`]: `f64` real; `u32`, `u64`, `usize` integer;
///   `bool` a flag);
/// * `from_params(&ParamValues) -> Result<Self, Vec<ParamError>>`: every
///   value checked against its descriptor first ([`ParamValues::validate`]:
///   a value outside its declared range is an error naming the parameter,
///   the value and the range; an unknown name gets the nearest valid one),
///   every error at once; then each field read under its name, missing
///   values taking their defaults (write `omit from_params;` after the
///   struct to write one by hand beside it);
/// * `to_params(&self) -> ParamValues` and `described(&self)` (the
///   descriptors with these settings as defaults, for display);
/// * [`ParamTable`], so that the struct can be nested in another table.
///
/// There is no string to mistype: a parameter's name is its field's, so a
/// wrong name is a compile error wherever the field is used. Checks that
/// span fields (`min ≤ max`) stay hand-written beside the table.
///
/// A row is `FIELD: TYPE { ... }` with, in this order:
///
/// * `name: IDENT,` (optional): the parameter's name when it is not the
///   field's;
/// * `via: RAW, from: FN, to: FN,` (optional): the parameter holds a `RAW`
///   (e.g. `bool`) that `from` turns into the field's `TYPE` and `to` back;
/// * `default: EXPR,` of the raw type;
/// * `range: [MIN, MAX],` (optional for flags), inclusive;
/// * `unit: "s",` (optional);
/// * `about: "One sentence."`, the descriptor's description.
///
/// A row `FIELD: TYPE { nested }` or `{ nested, prefix: "goal_" }` holds
/// another table, whose parameters join this one's at that place.
///
/// ```
/// use quadplan_core::params::{ParamKind, ParamValues};
///
/// #[derive(Clone, Copy, Debug, PartialEq)]
/// pub enum Pair { Exact, Fast }
///
/// quadplan_core::settings_table! {
///     /// Settings of a demo planner.
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct DemoSettings {
///         /// The same seed gives the same plan.
///         pub seed: u64 {
///             default: 0, range: [0, u64::from(u32::MAX)],
///             about: "Seed of the random stream.",
///         },
///         pub horizon: f64 {
///             default: 10.0, range: [0.001, 1e6], unit: "s",
///             about: "How far ahead to plan.",
///         },
///         pub step_secs: f64 {
///             name: step, default: 0.01, range: [1e-5, 0.5], unit: "s",
///             about: "Integration step.",
///         },
///         pub pair: Pair {
///             name: fast,
///             via: bool, from: |on| if on { Pair::Fast } else { Pair::Exact },
///             to: |p| p == Pair::Fast,
///             default: true,
///             about: "Whether to use the fast pair.",
///         },
///     }
/// }
///
/// quadplan_core::settings_table! {
///     /// A demo table holding another.
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct OuterSettings {
///         /// The inner settings, names prefixed `inner_`.
///         pub inner: DemoSettings { nested, prefix: "inner_" },
///         pub verbose: bool { default: false, about: "Whether to talk." },
///     }
/// }
///
/// let d = DemoSettings::parameters();
/// let names: Vec<&str> = d.iter().map(|d| d.name.as_str()).collect();
/// assert_eq!(names, ["seed", "horizon", "step", "fast"]);
/// assert_eq!((d[1].unit.as_str(), d[1].default, d[1].max), ("s", 10.0, 1e6));
/// assert_eq!((d[3].kind, d[3].min, d[3].max), (ParamKind::Bool, 0.0, 1.0));
///
/// let mut v = ParamValues::default();
/// v.set("seed", 7.0).set("step", 0.02).set("fast", 0.0);
/// let s = DemoSettings::from_params(&v).unwrap();
/// assert_eq!((s.seed, s.step_secs, s.pair), (7, 0.02, Pair::Exact));
/// assert_eq!(s.horizon, DemoSettings::default().horizon);
/// assert_eq!(DemoSettings::from_params(&s.to_params()).unwrap(), s);
///
/// v.set("step", 2.0).set("sede", 1.0);
/// let errors = DemoSettings::from_params(&v).unwrap_err();
/// assert_eq!(errors[0].message, "unknown parameter \"sede\"; did you mean \"seed\"?");
/// assert_eq!(errors[1].message, "step = 2 is outside its range [0.00001, 0.5]");
///
/// let o = OuterSettings::parameters();
/// assert_eq!(o[0].name, "inner_seed");
/// assert_eq!(o.last().unwrap().name, "verbose");
/// let mut v = ParamValues::default();
/// v.set("inner_seed", 3.0).set("verbose", 1.0);
/// let s = OuterSettings::from_params(&v).unwrap();
/// assert_eq!((s.inner.seed, s.verbose), (3, true));
/// ```
///
/// A use of a name the table does not declare does not compile:
///
/// ```compile_fail
/// quadplan_core::settings_table! {
///     /// Settings.
///     pub struct S {
///         pub seed: u64 { default: 0, range: [0, 9], about: "Seed." },
///     }
/// }
/// let _ = S::default().sede;
/// ```
#[macro_export]
macro_rules! settings_table {
    // How it works: the entry (last arm) hands the rows to `@rows`, which
    // takes one row at a time off the front and appends it, in one shape
    // (`{ attrs, vis, field, ty, row }`, `row` an expression of a
    // `ParamSpec` or `Nested`), to the list in the third bracket; with no
    // rows left, the struct and its impls are written from that list.

    // A row holding another table.
    (@rows $head:tt $omit:tt [$($done:tt)*]
        $(#[$fmeta:meta])*
        $fvis:vis $field:ident : $ty:ty { nested $(, prefix: $prefix:literal)? $(,)? }
        $(, $($rest:tt)*)?
    ) => {
        $crate::settings_table!(@rows $head $omit [$($done)* {
            attrs: [$(#[$fmeta])*],
            vis: $fvis, field: $field, ty: $ty,
            row: ($crate::params::Nested::<$ty>::new($crate::settings_table!(@last "" $(, $prefix)?))),
        }] $($($rest)*)?);
    };
    // A parameter row.
    (@rows $head:tt $omit:tt [$($done:tt)*]
        $(#[$fmeta:meta])*
        $fvis:vis $field:ident : $ty:ty {
            $(name: $pname:ident,)?
            $(via: $raw:ty, from: $from:expr, to: $to:expr,)?
            default: $default:expr,
            $(range: [$min:expr, $max:expr],)?
            $(unit: $unit:literal,)?
            about: $about:literal $(,)?
        }
        $(, $($rest:tt)*)?
    ) => {
        $crate::settings_table!(@rows $head $omit [$($done)* {
            attrs: [
                #[doc = $about]
                #[doc = ""]
                $(#[$fmeta])*
                #[doc = ""]
                #[doc = concat!(
                    $("Parameter `", stringify!($pname), "`. ",)?
                    "Default: `", stringify!($default), "`",
                    $("; range: `[", stringify!($min), ", ", stringify!($max), "]`",)?
                    $("; unit: ", $unit,)?
                    "."
                )]
            ],
            vis: $fvis, field: $field, ty: $ty,
            row: ($crate::params::ParamSpec::<$crate::settings_table!(@last_ty $ty $(, $raw)?), $ty> {
                name: $crate::settings_table!(@last stringify!($field) $(, stringify!($pname))?),
                description: $about,
                unit: $crate::settings_table!(@last "" $(, $unit)?),
                default: $default,
                range: $crate::settings_table!(@range $([$min, $max])?),
                from: $crate::settings_table!(@last ::core::convert::identity $(, $from)?),
                to: $crate::settings_table!(@last ::core::convert::identity $(, $to)?),
            }),
        }] $($($rest)*)?);
    };
    // Every row read: the struct and its impls.
    (@rows
        [$(#[$meta:meta])* $vis:vis struct $name:ident]
        [$($omitted:ident)?]
        [$({
            attrs: [$($attr:tt)*],
            vis: $fvis:vis, field: $field:ident, ty: $ty:ty,
            row: ($($row:tt)*),
        })*]
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($($attr)* $fvis $field: $ty,)*
        }

        impl ::core::default::Default for $name {
            fn default() -> Self {
                Self { $($field: ($($row)*).default_value(),)* }
            }
        }

        impl $crate::params::ParamTable for $name {
            fn describe_params(
                prefix: &str,
                out: &mut ::std::vec::Vec<$crate::params::ParamDescriptor>,
            ) {
                $(($($row)*).describe(prefix, out);)*
            }

            fn read_params(values: &$crate::params::ParamValues, prefix: &str) -> Self {
                Self { $($field: ($($row)*).read(values, prefix),)* }
            }

            fn write_params(&self, prefix: &str, out: &mut $crate::params::ParamValues) {
                $(($($row)*).write(&self.$field, prefix, out);)*
            }
        }

        // Every table gets the whole interface; a private one need not use
        // all of it.
        #[allow(dead_code)]
        impl $name {
            /// The parameter descriptors, in the declared order.
            pub fn parameters() -> ::std::vec::Vec<$crate::params::ParamDescriptor> {
                let mut out = ::std::vec::Vec::new();
                <Self as $crate::params::ParamTable>::describe_params("", &mut out);
                out
            }

            /// These settings as parameter values, one for every parameter.
            pub fn to_params(&self) -> $crate::params::ParamValues {
                let mut out = $crate::params::ParamValues::default();
                $crate::params::ParamTable::write_params(self, "", &mut out);
                out
            }

            /// The parameter descriptors with these settings as their
            /// defaults (for display).
            pub fn described(&self) -> ::std::vec::Vec<$crate::params::ParamDescriptor> {
                let values = self.to_params();
                let mut out = Self::parameters();
                for d in &mut out {
                    d.default = values.0[&d.name];
                }
                out
            }
        }

        $crate::settings_table!(@from_params $name $($omitted)?);
    };
    (@from_params $name:ident) => {
        #[allow(dead_code)] // As above: the interface of every table.
        impl $name {
            /// Settings from parameter values, each checked against its
            /// descriptor first (range, kind, known name): every error at
            /// once, each naming the parameter, its value and its range.
            /// Missing values take their defaults.
            pub fn from_params(
                values: &$crate::params::ParamValues,
            ) -> ::core::result::Result<Self, ::std::vec::Vec<$crate::params::ParamError>> {
                values.validate(&Self::parameters())?;
                ::core::result::Result::Ok(
                    <Self as $crate::params::ParamTable>::read_params(values, ""),
                )
            }
        }
    };
    (@from_params $name:ident from_params) => {};
    // The second of two, where an optional key was given; else the first.
    (@last $first:expr) => { $first };
    (@last $first:expr, $second:expr) => { $second };
    (@last_ty $first:ty) => { $first };
    (@last_ty $first:ty, $second:ty) => { $second };
    (@range) => { ::core::option::Option::None };
    (@range [$min:expr, $max:expr]) => { ::core::option::Option::Some(($min, $max)) };
    // The entry: a struct whose fields are rows.
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident { $($rows:tt)* }
        $(omit $omitted:ident;)?
    ) => {
        $crate::settings_table!(@rows
            [$(#[$meta])* $vis struct $name] [$($omitted)?] [] $($rows)*
        );
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn descriptors() -> Vec<ParamDescriptor> {
        vec![
            ParamDescriptor::real("tolerance", "Gap tolerance.", "", 1e-6, 1e-12, 1.0),
            ParamDescriptor::integer("max_rounds", "Rounds.", 30, 1, 10_000),
            ParamDescriptor::flag("verbose", "Talk.", false),
        ]
    }

    #[test]
    fn every_error_is_returned_not_just_the_first() {
        let mut v = ParamValues::default();
        v.set("tolerance", 5.0)
            .set("max_rounds", 2.5)
            .set("tolerence", 1.0);
        let errors = v.validate(&descriptors()).unwrap_err();
        assert_eq!(errors.len(), 3, "{errors:?}");
        let unknown = errors.iter().find(|e| e.name == "tolerence").unwrap();
        assert!(
            unknown.message.contains("did you mean \"tolerance\""),
            "{}",
            unknown.message
        );
    }

    #[test]
    fn assignments_are_parsed_with_every_error_at_once() {
        let d = descriptors();
        let v = ParamValues::parse_assignments(&["tolerance=1e-3", " verbose = on"], &d).unwrap();
        assert_eq!(v.get(&d, "tolerance"), 1e-3);
        assert_eq!(v.get(&d, "verbose"), 1.0);
        let e = ParamValues::parse_assignments(&["tolerence=1", "max_rounds=x", "nothing"], &d)
            .unwrap_err();
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(e[0].message.contains("did you mean \"tolerance\""), "{e:?}");
        assert!(
            e[1].message.contains("max_rounds = \"x\" is not a number"),
            "{e:?}"
        );
        assert!(
            e[2].message.contains("\"nothing\": expected NAME=VALUE"),
            "{e:?}"
        );
    }

    #[test]
    fn defaults_fill_missing_values() {
        let d = descriptors();
        let v = ParamValues::default();
        assert_eq!(v.get(&d, "max_rounds"), 30.0);
        assert!(ParamValues::defaults(&d).validate(&d).is_ok());
    }

    crate::settings_table! {
        /// A table for the tests below.
        #[derive(Clone, Debug, PartialEq)]
        struct Inner {
            count: usize { default: 4, range: [1, 9], about: "Count." },
            on: bool { default: true, about: "Flag." },
        }
    }

    crate::settings_table! {
        /// A table holding `Inner` under a prefix.
        #[derive(Clone, Debug, PartialEq)]
        struct Outer {
            gain: f64 { default: 0.5, range: [0.0, 1.0], unit: "1/s", about: "Gain." },
            inner: Inner { nested, prefix: "in_" },
        }
        omit from_params;
    }

    #[test]
    fn a_table_describes_reads_and_writes_its_rows_in_order() {
        let d = Outer::parameters();
        let rows: Vec<_> = d
            .iter()
            .map(|d| {
                (
                    d.name.as_str(),
                    d.kind,
                    d.unit.as_str(),
                    d.default,
                    d.min,
                    d.max,
                )
            })
            .collect();
        assert_eq!(
            rows,
            [
                ("gain", ParamKind::Real, "1/s", 0.5, 0.0, 1.0),
                ("in_count", ParamKind::Integer, "", 4.0, 1.0, 9.0),
                ("in_on", ParamKind::Bool, "", 1.0, 0.0, 1.0),
            ]
        );
        let mut v = ParamValues::default();
        v.set("in_count", 7.0).set("in_on", 0.0);
        let s = <Outer as ParamTable>::read_params(&v, "");
        assert_eq!(
            s.inner,
            Inner {
                count: 7,
                on: false
            }
        );
        assert_eq!(s.gain, 0.5);
        let shown: Vec<f64> = s.described().iter().map(|d| d.default).collect();
        assert_eq!(shown, [0.5, 7.0, 0.0]);
        assert_eq!(Outer::parameters()[1].default, 4.0);
        assert_eq!(s.to_params().0.len(), 3);
        assert_eq!(<Outer as ParamTable>::read_params(&s.to_params(), ""), s);
        assert_eq!(
            Inner::from_params(&ParamValues::default()),
            Ok(Inner::default())
        );
    }

    #[test]
    fn generated_from_params_rejects_a_value_outside_its_range_naming_it() {
        let mut v = ParamValues::default();
        v.set("count", 10.0);
        let errors = Inner::from_params(&v).unwrap_err();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert_eq!(errors[0].name, "count");
        assert_eq!(errors[0].message, "count = 10 is outside its range [1, 9]");
        v.set("count", 0.0).set("on", 2.0).set("cuont", 1.0);
        let errors = Inner::from_params(&v).unwrap_err();
        let names: Vec<&str> = errors.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["count", "cuont", "on"], "every error at once");
        assert!(
            errors[1].message.contains("did you mean \"count\""),
            "{errors:?}"
        );
        v.set("count", 9.0).set("on", 0.0);
        v.0.remove("cuont");
        assert_eq!(
            Inner::from_params(&v),
            Ok(Inner {
                count: 9,
                on: false
            })
        );
    }

    #[test]
    fn parse_accepts_flags_and_rejects_nan() {
        let d = descriptors();
        assert_eq!(d[2].parse("true"), Ok(1.0));
        assert!(d[0].parse("NaN").is_err());
        assert!(d[1].parse("abc").unwrap_err().contains("not a number"));
    }
}
