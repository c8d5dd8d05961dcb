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
    if let Some(message) = no_display() {
        eprintln!("{message}");
        return ExitCode::FAILURE;
    }
    match quadplan_viewer::run(options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("quadplan: {e}");
            ExitCode::FAILURE
        }
    }
}

/// On Linux and the BSDs, a window needs an X11 or Wayland display; without
/// one, what to do instead (winit's own error names only the variables).
fn no_display() -> Option<String> {
    if cfg!(not(all(unix, not(target_os = "macos")))) {
        return None;
    }
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    if set("DISPLAY") || set("WAYLAND_DISPLAY") || set("WAYLAND_SOCKET") {
        return None;
    }
    Some(
        "quadplan: no display to open a window on (neither DISPLAY nor WAYLAND_DISPLAY is set).\n\
         Run the app in a desktop session, under `xvfb-run -a quadplan`, or use the command line \
         without one:\n  quadplan-cli plan assets/problems/wall.toml --out wall-plan.json\n  \
         quadplan-cli check wall-plan.json assets/problems/wall.toml"
            .to_string(),
    )
}
