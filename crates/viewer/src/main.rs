//! `quadplan`: the desktop app. Opens on the built-in demo problem, or on
//! the problem file given; see [`quadplan_viewer::USAGE`].

use std::process::ExitCode;

fn main() -> ExitCode {
    let options = match quadplan_viewer::LaunchOptions::parse(std::env::args_os().skip(1)) {
        Ok(o) => o,
        Err(message) => {
            eprintln!("{message}");
            return ExitCode::from(2);
        }
    };
    match quadplan_viewer::run(options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("quadplan: {e}");
            ExitCode::FAILURE
        }
    }
}
