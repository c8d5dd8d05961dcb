//! Benchmark logs in the format of OMPL's `ompl::tools::Benchmark`, so that
//! OMPL's `ompl_benchmark_statistics.py` turns them into the SQLite
//! database that Planner Arena (plannerarena.org) reads.
//!
//! The grammar is the one in OMPL's `doc/markdown/benchmark.md` ("The
//! benchmark logfile format"), as `Benchmark::saveResultsToStream` writes
//! it: an optional version line, the experiment name, optional experiment
//! properties, host, date, the setup and optional CPU blocks (`<<<|` …
//! `|>>>`), seed, time and memory limits, optional run count, total time,
//! optional enum types, then per planner its name, its common properties
//! (`name = value`), its run properties (`name TYPE`), one line per run
//! (every value followed by `"; "`, empty for none), an optional progress
//! block, and a line `.`.
//!
//! [`Log::parse`] reads that grammar strictly (every count, keyword and
//! value type checked, errors with file and line); [`Log::to_text`] writes
//! it; [`Log::merge`] joins the logs of bench shards.

use std::fmt::Write as _;

/// OMPL's `ompl::base::PlannerStatus` values, in enum order (OMPL 1.5: the
/// `status` enum line of every log it writes).
pub const STATUS_VALUES: [&str; 9] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
];
/// `PlannerStatus::TIMEOUT`.
pub const STATUS_TIMEOUT: usize = 4;
/// `PlannerStatus::APPROXIMATE_SOLUTION`.
pub const STATUS_APPROXIMATE: usize = 5;
/// `PlannerStatus::EXACT_SOLUTION`.
pub const STATUS_EXACT: usize = 6;
/// `PlannerStatus::CRASH`.
pub const STATUS_CRASH: usize = 7;
/// `PlannerStatus::ABORT`.
pub const STATUS_ABORT: usize = 8;

/// One benchmark log: one experiment (for quadplan, one problem).
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    /// Library name and version (`quadplan version 0.1.0`), if the log has
    /// a version line.
    pub version: Option<(String, String)>,
    /// Experiment name (no whitespace).
    pub experiment: String,
    /// Experiment properties: name with type (`tolerance REAL`) and value.
    pub experiment_properties: Vec<(String, String)>,
    /// Host name (no whitespace).
    pub host: String,
    /// Start date and time, ISO 8601 extended.
    pub date: String,
    /// The setup block, every line ending in a newline.
    pub setup: String,
    /// The CPU block, if any.
    pub cpuinfo: Option<String>,
    /// The random seed.
    pub seed: u64,
    /// Seconds per run.
    pub time_limit: f64,
    /// MB per run (0: none).
    pub memory_limit: f64,
    /// Runs per planner, if given.
    pub runs_per_planner: Option<u64>,
    /// Seconds spent to collect the data.
    pub total_time: f64,
    /// Enum types: name and values in order.
    pub enums: Vec<(String, Vec<String>)>,
    /// Per planner configuration.
    pub planners: Vec<PlannerData>,
}

/// One planner configuration's results in a [`Log`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerData {
    /// Planner name.
    pub name: String,
    /// Common properties (`name = value`), sorted by name.
    pub common: Vec<(String, String)>,
    /// Run properties, each `name TYPE`, sorted.
    pub properties: Vec<String>,
    /// One row per run, a value per property (`None`: empty).
    pub runs: Vec<Vec<Option<String>>>,
    /// Progress properties and per run their samples, if any.
    pub progress: Option<Progress>,
}

/// The optional progress block of a planner.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// Progress properties, each `name TYPE`.
    pub properties: Vec<String>,
    /// Per run, per time point, a value per property.
    pub runs: Vec<Vec<Vec<Option<String>>>>,
}

/// The type word of a property `name TYPE`.
pub fn property_type(property: &str) -> &str {
    property.rsplit(' ').next().unwrap_or("")
}

/// The name part of a property `name TYPE`.
pub fn property_name(property: &str) -> &str {
    property.rsplit_once(' ').map_or(property, |(n, _)| n)
}

const TYPES: [&str; 5] = ["BOOLEAN", "INTEGER", "REAL", "ENUM", "STRING"];

fn opt_cell(v: &Option<String>) -> &str {
    v.as_deref().unwrap_or("")
}

fn block(out: &mut String, text: &str) {
    out.push_str("<<<|\n");
    for line in text.lines() {
        // A line starting with the end marker would end the block early.
        if line.starts_with("|>>>") {
            out.push(' ');
        }
        out.push_str(line);
        out.push('\n');
    }
    out.push_str("|>>>\n");
}

impl Log {
    /// The log as text, in OMPL's format.
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        if let Some((lib, version)) = &self.version {
            let _ = writeln!(o, "{lib} version {version}");
        }
        let _ = writeln!(o, "Experiment {}", self.experiment);
        if !self.experiment_properties.is_empty() {
            let _ = writeln!(
                o,
                "{} experiment properties",
                self.experiment_properties.len()
            );
            for (k, v) in &self.experiment_properties {
                let _ = writeln!(o, "{k} = {v}");
            }
        }
        let _ = writeln!(o, "Running on {}", self.host);
        let _ = writeln!(o, "Starting at {}", self.date);
        block(&mut o, &self.setup);
        if let Some(cpu) = &self.cpuinfo {
            block(&mut o, cpu);
        }
        let _ = writeln!(o, "{} is the random seed", self.seed);
        let _ = writeln!(o, "{} seconds per run", self.time_limit);
        let _ = writeln!(o, "{} MB per run", self.memory_limit);
        if let Some(n) = self.runs_per_planner {
            let _ = writeln!(o, "{n} runs per planner");
        }
        let _ = writeln!(o, "{} seconds spent to collect the data", self.total_time);
        if !self.enums.is_empty() {
            let _ = writeln!(o, "{} enum type", self.enums.len());
            for (name, values) in &self.enums {
                let _ = writeln!(o, "{name}|{}", values.join("|"));
            }
        }
        let _ = writeln!(o, "{} planners", self.planners.len());
        for p in &self.planners {
            let _ = writeln!(o, "{}", p.name);
            let _ = writeln!(o, "{} common properties", p.common.len());
            for (k, v) in &p.common {
                let _ = writeln!(o, "{k} = {v}");
            }
            let _ = writeln!(o, "{} properties for each run", p.properties.len());
            for prop in &p.properties {
                let _ = writeln!(o, "{prop}");
            }
            let _ = writeln!(o, "{} runs", p.runs.len());
            for run in &p.runs {
                for v in run {
                    o.push_str(opt_cell(v));
                    o.push_str("; ");
                }
                o.push('\n');
            }
            if let Some(progress) = &p.progress {
                let _ = writeln!(
                    o,
                    "{} progress properties for each run",
                    progress.properties.len()
                );
                for prop in &progress.properties {
                    let _ = writeln!(o, "{prop}");
                }
                let _ = writeln!(o, "{} runs", progress.runs.len());
                for run in &progress.runs {
                    for sample in run {
                        for v in sample {
                            o.push_str(opt_cell(v));
                            o.push(',');
                        }
                        o.push(';');
                    }
                    o.push('\n');
                }
            }
            o.push_str(".\n");
        }
        o
    }

    /// Reads a log; `origin` names it in errors (`origin:line: ...`).
    pub fn parse(text: &str, origin: &str) -> Result<Log, String> {
        Parser {
            lines: text.split('\n').collect(),
            at: 0,
            origin,
        }
        .log()
    }

    /// Joins the logs of one problem from several bench shards: the same
    /// experiment, limits, properties and enums are required; runs of the
    /// same planner configuration (name and common properties) are joined
    /// (sorted by their `seed` where they have one), hosts, setups and CPU
    /// blocks that differ are all kept, the total times add up.
    pub fn merge(logs: &[(String, Log)]) -> Result<Log, String> {
        let Some(((first_origin, first), rest)) = logs.split_first() else {
            return Err("no logs to merge".into());
        };
        let mut out = first.clone();
        let mut hosts = vec![first.host.clone()];
        let mut setups = vec![first.setup.clone()];
        let mut cpus: Vec<String> = first.cpuinfo.iter().cloned().collect();
        for (origin, log) in rest {
            let differ = |what: &str, a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
                format!(
                    "{origin}: {what} {b:?} differs from {a:?} in {first_origin}; one OMPL experiment has one {what}"
                )
            };
            if log.experiment != first.experiment {
                return Err(differ("experiment", &first.experiment, &log.experiment));
            }
            if log.time_limit != first.time_limit {
                return Err(differ("time limit", &first.time_limit, &log.time_limit));
            }
            if log.memory_limit != first.memory_limit {
                return Err(differ(
                    "memory limit",
                    &first.memory_limit,
                    &log.memory_limit,
                ));
            }
            if log.experiment_properties != first.experiment_properties {
                return Err(differ(
                    "set of experiment properties",
                    &first.experiment_properties,
                    &log.experiment_properties,
                ));
            }
            if log.enums != first.enums {
                return Err(differ("set of enum types", &first.enums, &log.enums));
            }
            if !hosts.contains(&log.host) {
                hosts.push(log.host.clone());
            }
            if !setups.contains(&log.setup) {
                setups.push(log.setup.clone());
            }
            if let Some(c) = &log.cpuinfo
                && !cpus.contains(c)
            {
                cpus.push(c.clone());
            }
            if log.date < out.date {
                out.date = log.date.clone();
            }
            out.total_time += log.total_time;
            for p in &log.planners {
                match out
                    .planners
                    .iter_mut()
                    .find(|q| q.name == p.name && q.common == p.common)
                {
                    Some(q) => q.absorb(p),
                    None => out.planners.push(p.clone()),
                }
            }
        }
        out.host = hosts.join(",");
        out.setup = setups.concat();
        out.cpuinfo = if cpus.is_empty() {
            None
        } else {
            Some(cpus.concat())
        };
        for p in &mut out.planners {
            p.sort_by_seed();
        }
        if out.runs_per_planner.is_some() {
            out.runs_per_planner = out.planners.iter().map(|p| p.runs.len() as u64).max();
        }
        Ok(out)
    }
}

impl PlannerData {
    /// The value of `property` (`name TYPE`) in run `run`.
    #[cfg_attr(not(test), allow(dead_code))] // read by the tests
    pub fn value(&self, run: usize, property: &str) -> Option<&str> {
        let i = self.properties.iter().position(|p| p == property)?;
        self.runs.get(run)?.get(i)?.as_deref()
    }

    /// Appends `other`'s runs, over the union of both property lists.
    fn absorb(&mut self, other: &PlannerData) {
        let mut all: Vec<String> = self.properties.clone();
        for p in &other.properties {
            if !all.contains(p) {
                all.push(p.clone());
            }
        }
        all.sort();
        let remap = |props: &[String], runs: &[Vec<Option<String>>]| -> Vec<Vec<Option<String>>> {
            runs.iter()
                .map(|run| {
                    all.iter()
                        .map(|p| {
                            props
                                .iter()
                                .position(|q| q == p)
                                .and_then(|i| run[i].clone())
                        })
                        .collect()
                })
                .collect()
        };
        let mut runs = remap(&self.properties, &self.runs);
        runs.extend(remap(&other.properties, &other.runs));
        self.runs = runs;
        self.properties = all;
        match (&mut self.progress, &other.progress) {
            (Some(a), Some(b)) if a.properties == b.properties => a.runs.extend(b.runs.clone()),
            (None, None) => {}
            // Progress rows are matched to runs by position: keep them only
            // when every joined log has them with the same properties.
            _ => self.progress = None,
        }
    }

    fn sort_by_seed(&mut self) {
        let Some(i) = self.properties.iter().position(|p| p == "seed INTEGER") else {
            return;
        };
        if self.progress.is_some() {
            return; // keep runs and progress rows aligned
        }
        let key = |r: &Vec<Option<String>>| r[i].as_deref().and_then(|s| s.parse::<u64>().ok());
        self.runs.sort_by_key(key);
    }
}

struct Parser<'a> {
    lines: Vec<&'a str>,
    at: usize,
    origin: &'a str,
}

impl<'a> Parser<'a> {
    fn err(&self, what: &str) -> String {
        let found = self.lines.get(self.at).copied();
        match found {
            Some(line) if self.at + 1 < self.lines.len() || !line.is_empty() => {
                format!(
                    "{}:{}: expected {what}, found {line:?}",
                    self.origin,
                    self.at + 1
                )
            }
            _ => format!(
                "{}:{}: expected {what}, found the end of the file",
                self.origin,
                self.at + 1
            ),
        }
    }

    fn peek(&self) -> Option<&'a str> {
        // The text ends with a newline: the last split piece is empty.
        if self.at + 1 >= self.lines.len() && self.lines.get(self.at).is_none_or(|l| l.is_empty()) {
            None
        } else {
            self.lines.get(self.at).copied()
        }
    }

    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        match self.peek() {
            Some(l) => {
                self.at += 1;
                Ok(l)
            }
            None => Err(self.err(what)),
        }
    }

    /// A line `N suffix`, with N a whole number.
    fn count_line(&mut self, suffix: &str) -> Result<u64, String> {
        let what = format!("\"N{suffix}\"");
        let line = self.peek().ok_or_else(|| self.err(&what))?;
        let n = line
            .strip_suffix(suffix)
            .and_then(|n| n.parse::<u64>().ok())
            .ok_or_else(|| self.err(&what))?;
        self.at += 1;
        Ok(n)
    }

    fn optional_count_line(&mut self, suffix: &str) -> Option<u64> {
        let n = self
            .peek()?
            .strip_suffix(suffix)
            .and_then(|n| n.parse::<u64>().ok())?;
        self.at += 1;
        Some(n)
    }

    fn float_line(&mut self, suffix: &str) -> Result<f64, String> {
        let what = format!("\"X{suffix}\" with X a number");
        let line = self.peek().ok_or_else(|| self.err(&what))?;
        let x = line
            .strip_suffix(suffix)
            .and_then(|n| n.parse::<f64>().ok())
            .ok_or_else(|| self.err(&what))?;
        self.at += 1;
        Ok(x)
    }

    fn word_after(&mut self, prefix: &str, what: &str) -> Result<String, String> {
        let line = self.peek().ok_or_else(|| self.err(what))?;
        match line.strip_prefix(prefix) {
            Some(w) if !w.is_empty() && !w.contains(char::is_whitespace) => {
                self.at += 1;
                Ok(w.to_string())
            }
            _ => Err(self.err(what)),
        }
    }

    fn multiline(&mut self, what: &str) -> Result<String, String> {
        if self.peek() != Some("<<<|") {
            return Err(self.err(&format!("\"<<<|\" opening the {what} block")));
        }
        self.at += 1;
        let mut text = String::new();
        loop {
            let line = self.next(&format!("\"|>>>\" closing the {what} block"))?;
            if line.starts_with("|>>>") {
                return Ok(text);
            }
            text.push_str(line);
            text.push('\n');
        }
    }

    fn property(&mut self, what: &str) -> Result<String, String> {
        let line = self.next(what)?;
        match line.rsplit_once(' ') {
            Some((name, ty)) if !name.trim().is_empty() && TYPES.contains(&ty) => {
                Ok(line.to_string())
            }
            _ => {
                self.at -= 1;
                Err(self.err(&format!(
                    "{what}: \"name TYPE\" with TYPE one of {}",
                    TYPES.join(", ")
                )))
            }
        }
    }

    fn check_value(
        &self,
        property: &str,
        value: &str,
        enums: &[(String, Vec<String>)],
    ) -> Result<(), String> {
        if value.is_empty() {
            return Ok(());
        }
        let ty = property_type(property);
        let ok = match ty {
            "BOOLEAN" => value == "0" || value == "1",
            "INTEGER" => value.parse::<i64>().is_ok(),
            "REAL" => value.parse::<f64>().is_ok(),
            "ENUM" => match enums.iter().find(|(n, _)| n == property_name(property)) {
                Some((_, values)) => value.parse::<usize>().is_ok_and(|i| i < values.len()),
                None => value.parse::<i64>().is_ok(),
            },
            _ => true,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{}:{}: {property:?} = {value:?} is not a valid {ty}",
                self.origin, self.at
            ))
        }
    }

    /// The whole log: the header, the enums, each planner, then nothing.
    fn log(mut self) -> Result<Log, String> {
        let version = self.version_line();
        let experiment =
            self.word_after("Experiment ", "\"Experiment NAME\" (NAME without spaces)")?;
        let experiment_properties = self.experiment_properties()?;
        let host = self.word_after("Running on ", "\"Running on HOST\" (HOST without spaces)")?;
        let date = self.date_line()?;
        let setup = self.multiline("setup")?;
        let cpuinfo = if self.peek() == Some("<<<|") {
            Some(self.multiline("CPU")?)
        } else {
            None
        };
        let seed = self.count_line(" is the random seed")?;
        let time_limit = self.float_line(" seconds per run")?;
        let memory_limit = self.float_line(" MB per run")?;
        let runs_per_planner = self.optional_count_line(" runs per planner");
        let total_time = self.float_line(" seconds spent to collect the data")?;
        let enums = self.enums()?;
        let n_planners = self.count_line(" planners")?;
        let mut planners = Vec::new();
        for _ in 0..n_planners {
            planners.push(self.planner(&enums)?);
        }
        if self.peek().is_some() {
            return Err(self.err(&format!("the end of the file after {n_planners} planners")));
        }
        Ok(Log {
            version,
            experiment,
            experiment_properties,
            host,
            date,
            setup,
            cpuinfo,
            seed,
            time_limit,
            memory_limit,
            runs_per_planner,
            total_time,
            enums,
            planners,
        })
    }

    /// The optional first line `LIBRARY version VERSION`.
    fn version_line(&mut self) -> Option<(String, String)> {
        let line = self.peek()?;
        let tokens: Vec<&str> = line.split(' ').collect();
        if tokens.len() == 3 && tokens[1] == "version" && !line.starts_with("Experiment ") {
            self.at += 1;
            Some((tokens[0].to_string(), tokens[2].to_string()))
        } else {
            None
        }
    }

    /// The optional `N experiment properties` block, each
    /// `name TYPE = value`.
    fn experiment_properties(&mut self) -> Result<Vec<(String, String)>, String> {
        let mut out = Vec::new();
        if let Some(n) = self.optional_count_line(" experiment properties") {
            for _ in 0..n {
                let line = self.next("an experiment property \"name TYPE = value\"")?;
                match line.split_once(" = ") {
                    Some((k, v)) if TYPES.contains(&property_type(k)) && k.contains(' ') => {
                        out.push((k.to_string(), v.to_string()))
                    }
                    _ => {
                        self.at -= 1;
                        return Err(self.err("an experiment property \"name TYPE = value\""));
                    }
                }
            }
        }
        Ok(out)
    }

    /// `Starting at DATE`.
    fn date_line(&mut self) -> Result<String, String> {
        let date_line = self.next("\"Starting at DATE\"")?;
        match date_line.strip_prefix("Starting at ") {
            Some(d) if !d.trim().is_empty() => Ok(d.to_string()),
            _ => {
                self.at -= 1;
                Err(self.err("\"Starting at DATE\""))
            }
        }
    }

    /// The optional `N enum types` block, each `name|value|value...`.
    fn enums(&mut self) -> Result<Vec<(String, Vec<String>)>, String> {
        let mut enums = Vec::new();
        if let Some(n) = self.optional_count_line(" enum type") {
            for _ in 0..n {
                let line = self.next("an enum \"name|value|value...\"")?;
                let mut parts = line.split('|');
                let name = parts.next().unwrap_or_default();
                let values: Vec<String> = parts.map(str::to_string).collect();
                if name.is_empty() || values.is_empty() {
                    self.at -= 1;
                    return Err(self.err("an enum \"name|value|value...\""));
                }
                enums.push((name.to_string(), values));
            }
        }
        Ok(enums)
    }

    /// One planner: its name, common properties, run properties, runs,
    /// the optional progress block and the closing `.`.
    fn planner(&mut self, enums: &[(String, Vec<String>)]) -> Result<PlannerData, String> {
        let name = self.next("a planner name")?;
        if name.is_empty() {
            self.at -= 1;
            return Err(self.err("a planner name"));
        }
        let common = self.common_properties()?;
        let n_props = self.count_line(" properties for each run")?;
        let properties = self.properties(n_props, "a run property")?;
        let n_runs = self.count_line(" runs")?;
        let mut runs = Vec::new();
        for _ in 0..n_runs {
            runs.push(self.run(&properties, enums)?);
        }
        let progress = if self.peek() != Some(".") {
            Some(self.progress(enums)?)
        } else {
            None
        };
        if self.next("\".\" ending the planner")? != "." {
            self.at -= 1;
            return Err(self.err("\".\" ending the planner"));
        }
        Ok(PlannerData {
            name: name.to_string(),
            common,
            properties,
            runs,
            progress,
        })
    }

    /// `n` properties, each `name TYPE`.
    fn properties(&mut self, n: u64, what: &str) -> Result<Vec<String>, String> {
        (0..n).map(|_| self.property(what)).collect()
    }

    /// `N common properties`, each `name = value`.
    fn common_properties(&mut self) -> Result<Vec<(String, String)>, String> {
        let n_common = self.count_line(" common properties")?;
        let mut common = Vec::new();
        for _ in 0..n_common {
            let line = self.next("a common property \"name = value\"")?;
            let Some((k, v)) = line.split_once(" = ") else {
                self.at -= 1;
                return Err(self.err("a common property \"name = value\""));
            };
            common.push((k.to_string(), v.to_string()));
        }
        Ok(common)
    }

    /// One run: a value per property, each followed by `; `.
    fn run(
        &mut self,
        properties: &[String],
        enums: &[(String, Vec<String>)],
    ) -> Result<Vec<Option<String>>, String> {
        let what = format!(
            "a run: {} values, each followed by \"; \"",
            properties.len()
        );
        let line = self.next(&what)?;
        let cells: Vec<&str> = line.split("; ").collect();
        // `a; b; ` splits into a, b and a last empty piece.
        if cells.len() != properties.len() + 1 || !cells[cells.len() - 1].is_empty() {
            self.at -= 1;
            return Err(self.err(&what));
        }
        let mut run = Vec::new();
        for (p, v) in properties.iter().zip(&cells) {
            self.check_value(p, v, enums)?;
            run.push((!v.is_empty()).then(|| v.to_string()));
        }
        Ok(run)
    }

    /// The progress block: `N progress properties for each run`, the
    /// properties, `N runs` and a line of samples per run.
    fn progress(&mut self, enums: &[(String, Vec<String>)]) -> Result<Progress, String> {
        let n = self
            .count_line(" progress properties for each run")
            .map_err(|_| {
                self.err("\".\" ending the planner, or \"N progress properties for each run\"")
            })?;
        let props = self.properties(n, "a progress property")?;
        let n_prog_runs = self.count_line(" runs")?;
        let mut prog_runs = Vec::new();
        for _ in 0..n_prog_runs {
            prog_runs.push(self.progress_run(&props, enums)?);
        }
        Ok(Progress {
            properties: props,
            runs: prog_runs,
        })
    }

    /// One progress run: samples `v,v,...,;`, a value per property.
    fn progress_run(
        &mut self,
        props: &[String],
        enums: &[(String, Vec<String>)],
    ) -> Result<Vec<Vec<Option<String>>>, String> {
        let what = "a progress run: samples \"v,v,...,;\"";
        let line = self.next(what)?;
        let mut samples = Vec::new();
        let pieces: Vec<&str> = line.split(';').collect();
        if !pieces[pieces.len() - 1].is_empty() {
            self.at -= 1;
            return Err(self.err(what));
        }
        for sample in &pieces[..pieces.len() - 1] {
            let cells: Vec<&str> = sample.split(',').collect();
            if cells.len() != props.len() + 1 || !cells[cells.len() - 1].is_empty() {
                self.at -= 1;
                return Err(self.err(&format!("{what}, {} values per sample", props.len())));
            }
            let mut values = Vec::new();
            for (p, v) in props.iter().zip(&cells) {
                self.check_value(p, v, enums)?;
                values.push((!v.is_empty()).then(|| v.to_string()));
            }
            samples.push(values);
        }
        Ok(samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log in the form OMPL 1.5's `Benchmark::saveResultsToStream`
    /// writes, with the optional parts (version, experiment properties,
    /// CPU block, progress block) present. Hand-written from OMPL's
    /// grammar and writer, not copied from an OMPL run.
    const OMPL_STYLE: &str = "OMPL version 1.5.2
Experiment cubicles
2 experiment properties
num_dofs INTEGER = 6
obstacle density REAL = 0.25
Running on node-17
Starting at 2021-02-02T14:22:01.503921
<<<|
Properties of the state space 'SE3'
  - signature: 6 3 1 2
|>>>
<<<|
Architecture: x86_64
|>>>
3870141 is the random seed
10 seconds per run
1000 MB per run
2 runs per planner
12.5 seconds spent to collect the data
1 enum type
status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|Approximate solution|Exact solution|Crash|Abort
2 planners
geometric_RRTstar
2 common properties
goal_bias = 0.05
range = 0
4 properties for each run
graph states INTEGER
solved BOOLEAN
status ENUM
time REAL
2 runs
812; 1; 6; 10.0012; 
; 0; 4; inf; 
2 progress properties for each run
best cost REAL
time REAL
2 runs
12.5,0.1,;11.75,0.2,;
nan,0.1,;
.
geometric_RRTConnect
0 common properties
1 properties for each run
time REAL
1 runs
0.0314; 
.
";

    #[test]
    fn parses_every_part_of_an_ompl_style_log_and_writes_it_back_the_same() {
        let log = Log::parse(OMPL_STYLE, "ompl.log").unwrap();
        assert_eq!(log.version, Some(("OMPL".into(), "1.5.2".into())));
        assert_eq!(log.experiment, "cubicles");
        assert_eq!(log.experiment_properties.len(), 2);
        assert_eq!(log.host, "node-17");
        assert_eq!(log.setup.lines().count(), 2);
        assert_eq!(log.cpuinfo.as_deref(), Some("Architecture: x86_64\n"));
        assert_eq!(log.seed, 3_870_141);
        assert_eq!((log.time_limit, log.memory_limit), (10.0, 1000.0));
        assert_eq!(log.runs_per_planner, Some(2));
        assert_eq!(log.enums[0].1.len(), 9);
        assert_eq!(log.enums[0].1[STATUS_EXACT], "Exact solution");
        let rrt = &log.planners[0];
        assert_eq!(rrt.value(0, "graph states INTEGER"), Some("812"));
        assert_eq!(rrt.value(1, "graph states INTEGER"), None);
        assert_eq!(rrt.value(1, "time REAL"), Some("inf"));
        let progress = rrt.progress.as_ref().unwrap();
        assert_eq!(progress.runs[0].len(), 2);
        assert_eq!(progress.runs[1][0][0].as_deref(), Some("nan"));
        assert_eq!(log.planners[1].runs.len(), 1);
        assert_eq!(log.to_text(), OMPL_STYLE);
    }

    #[test]
    fn a_broken_log_is_refused_with_its_line() {
        let cases = [
            ("Experiment two words\n", ":1: expected \"Experiment NAME\""),
            (
                &OMPL_STYLE.replace("812; 1; 6; 10.0012; ", "812; 1; 6; 10.0012"),
                ":33: expected a run: 4 values",
            ),
            (
                &OMPL_STYLE.replace("812; 1; 6;", "812; 2; 6;"),
                "\"solved BOOLEAN\" = \"2\" is not a valid BOOLEAN",
            ),
            (
                &OMPL_STYLE.replace("812; 1; 6;", "812; 1; 9;"),
                "\"status ENUM\" = \"9\" is not a valid ENUM",
            ),
            (
                &OMPL_STYLE.replace("2 planners", "3 planners"),
                "expected a planner name, found the end of the file",
            ),
            (
                &OMPL_STYLE.replace("time REAL\n2 runs\n812", "time SECONDS\n2 runs\n812"),
                "expected a run property: \"name TYPE\"",
            ),
            (&OMPL_STYLE.replace("|>>>\n", ""), "closing the setup block"),
            (
                &format!("{OMPL_STYLE}extra\n"),
                "expected the end of the file",
            ),
        ];
        for (text, expected) in cases {
            let err = Log::parse(text, "x.log").unwrap_err();
            assert!(err.starts_with("x.log:"), "{err}");
            assert!(err.contains(expected), "{err} should contain {expected}");
        }
    }
}
