//! Property tests of every input loader (see `quadplan_tests::fuzz`): the
//! real files load; mutations of them (byte flips, truncations, inserted
//! keys, huge, NaN and negative numbers, splices) never panic and either
//! load consistently or fail with an error naming the file and the place;
//! every input the long-running driver once found breaking a loader
//! (`tests/fuzz/regressions/`) stays fixed.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quadplan_tests::fuzz::{self, Rng, Target, Verdict};

/// Cases per target: one to two seconds each in the test profile.
const CASES: u32 = 5000;

/// A fixed stream, so that a failure here fails every run alike; the
/// long-running driver (docs/fuzzing.md) is what explores.
fn config() -> Config {
    Config {
        cases: CASES,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5eed_f022),
        ..Config::default()
    }
}

/// A mutation of one of `target`'s seeds, from a random stream seed and a
/// number of rounds.
fn mutated(target: Target) -> impl Strategy<Value = Vec<u8>> {
    let seeds = target.seeds();
    let dictionary = target.dictionary();
    assert!(!seeds.is_empty(), "{} has no seeds", target.name());
    (0..seeds.len(), any::<u64>(), 1..10usize).prop_map(move |(i, stream, rounds)| {
        fuzz::mutate(
            &mut Rng::new(stream),
            &seeds[i],
            rounds,
            &seeds,
            &dictionary,
        )
    })
}

/// A mutation of a seed of one of the map targets.
fn mutated_maps() -> impl Strategy<Value = (Target, Vec<u8>)> {
    let arms: Vec<_> = Target::MAPS
        .iter()
        .map(|&t| mutated(t).prop_map(move |v| (t, v)).boxed())
        .collect();
    proptest::strategy::Union::new(arms)
}

fn holds(target: Target, input: &[u8]) -> Result<(), TestCaseError> {
    target.check(input).map_err(|m| {
        TestCaseError::fail(format!(
            "{}: {m}\ninput: {:?}",
            target.name(),
            String::from_utf8_lossy(input)
        ))
    })
}

#[test]
fn every_seed_is_accepted() {
    for target in Target::ALL {
        for (i, seed) in target.seeds().iter().enumerate() {
            match fuzz::run_caught(target, seed) {
                Verdict::Fine(s) if s.starts_with("ok") => {}
                other => panic!("{} seed {i}: {other:?}", target.name()),
            }
        }
    }
}

#[test]
fn every_committed_regression_holds() {
    let mut count = 0;
    for target in Target::ALL {
        for (path, input) in fuzz::regressions(target) {
            count += 1;
            if let Err(m) = target.check(&input) {
                panic!("{}: {m}", path.display());
            }
        }
    }
    // The committed files (tests/fuzz/regressions) are there to be read: none
    // found means the directory moved or the reader broke, not success.
    assert!(
        count > 0,
        "no regression inputs found under tests/fuzz/regressions"
    );
    eprintln!("{count} regression inputs");
}

/// Truncating a real problem at every byte never panics and every error
/// names a line of the text.
#[test]
fn every_truncation_of_a_real_problem_is_handled() {
    for seed in Target::Problem.seeds().iter().take(3) {
        for n in 0..seed.len() {
            if let Err(m) = Target::Problem.check(&seed[..n]) {
                panic!("truncated at {n}: {m}");
            }
        }
    }
}

/// Any number, including NaN, infinities, subnormals and huge ones, in
/// place of any number of a real problem.
fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_problem_files_load_or_name_the_place(input in mutated(Target::Problem)) {
        holds(Target::Problem, &input)?;
    }

    #[test]
    fn mutated_obj_scenes_load_or_name_the_file(input in mutated(Target::Obj)) {
        holds(Target::Obj, &input)?;
    }

    #[test]
    fn mutated_plan_files_load_or_name_the_place(input in mutated(Target::Plan)) {
        holds(Target::Plan, &input)?;
    }

    #[test]
    fn mutated_parameter_strings_parse_or_name_the_parameter(input in mutated(Target::Params)) {
        holds(Target::Params, &input)?;
    }

    #[test]
    fn mutated_map_files_load_or_name_the_file((target, input) in mutated_maps()) {
        holds(target, &input)?;
    }

    #[test]
    fn any_number_anywhere_in_a_real_problem(
        which in 0..14usize,
        k in any::<prop::sample::Index>(),
        v in any::<f64>(),
    ) {
        let seeds = Target::Problem.seeds();
        let text = String::from_utf8(seeds[which % seeds.len()].clone()).unwrap();
        // Replace the k-th number literal after the comments.
        let body_start = text.find("\n[").unwrap_or(0);
        let numbers: Vec<(usize, usize)> = text
            .char_indices()
            .filter(|&(i, c)| i >= body_start && (c.is_ascii_digit()) && !text[..i].ends_with(|p: char| p.is_ascii_digit() || p == '.' || p == '-' || p == 'e'))
            .map(|(i, _)| {
                let end = text[i..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(text.len(), |e| i + e);
                let start = if text[..i].ends_with('-') { i - 1 } else { i };
                (start, end)
            })
            .collect();
        prop_assume!(!numbers.is_empty());
        let (a, b) = numbers[k.index(numbers.len())];
        let changed = format!("{}{}{}", &text[..a], toml_number(v), &text[b..]);
        holds(Target::Problem, changed.as_bytes())?;
    }

    #[test]
    fn any_value_for_any_parameter_of_any_module(
        module in any::<prop::sample::Index>(),
        param in any::<prop::sample::Index>(),
        v in any::<f64>(),
        text in "[ -~]{0,12}",
    ) {
        let modules = fuzz::modules();
        let (name, descriptors) = &modules[module.index(modules.len())];
        prop_assume!(!descriptors.is_empty());
        let p = &descriptors[param.index(descriptors.len())];
        for value in [format!("{v:?}"), format!("{v:e}"), text.clone()] {
            let input = format!("{name}\n{}={value}\n", p.name);
            holds(Target::Params, input.as_bytes())?;
        }
    }
}
