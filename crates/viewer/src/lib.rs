//! The quadplan desktop app: the whole interface on eframe/egui, with a
//! wgpu 3D view drawn through an `egui_wgpu` paint callback and a plot
//! view on egui_plot.
//!
//! The app is this library; the `quadplan` binary is a thin `main` over
//! [`run`]. Views are modules ([`quadplan_core::View`]): the app asks the
//! selected view to draw on a [`canvas3d::GeometryCanvas`] and shows what
//! it emitted: 3D geometry in the wgpu view, 2D series as plots.
//!
//! The planner runs on a named worker thread ([`worker`]); its step events
//! stream into the steps tab as they happen, and the UI never waits on it.

#![warn(missing_docs)]

pub mod app;
pub mod camera;
pub mod canvas3d;
pub mod demo;
pub mod exploration;
pub mod files;
pub mod params_ui;
pub mod playback;
pub mod plot;
pub mod quadrotor_panel;
pub mod render3d;
pub mod sampling;
pub mod series_plots;
pub mod table;
pub mod view3d;
pub mod worker;

pub use app::QuadplanApp;

/// Window title.
pub const APP_NAME: &str = "quadplan";

/// How the app starts (the binary's command line).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaunchOptions {
    /// A problem file to open instead of the demo.
    pub problem: Option<std::path::PathBuf>,
    /// Start the planner at once.
    pub start: bool,
    /// When the run ends, show its plan paused at this time, s.
    pub show_result_at_secs: Option<f64>,
    /// Measure frame times: orbit the camera for this many frames, print
    /// the mean and median frame time to stdout, then quit.
    pub bench_frames: Option<usize>,
    /// Open with "Show exploration" ticked.
    pub exploration: bool,
    /// A step log (`quadplan-cli plan --log`) to open in the steps tab.
    pub steps: Option<std::path::PathBuf>,
    /// The view to select, by registry name.
    pub view: Option<String>,
    /// Open the plot view on the convergence plots.
    pub convergence: bool,
}

impl LaunchOptions {
    /// Parses the command line ([`USAGE`]).
    pub fn parse(args: impl IntoIterator<Item = std::ffi::OsString>) -> Result<Self, String> {
        let mut o = Self::default();
        let mut args = args.into_iter();
        while let Some(a) = args.next() {
            let mut value = |name: &str| {
                args.next()
                    .and_then(|v| v.into_string().ok())
                    .ok_or_else(|| format!("{name} needs a value"))
            };
            match a.to_str() {
                Some("--start") => o.start = true,
                Some("--at") => {
                    let v = value("--at")?;
                    o.show_result_at_secs = Some(
                        v.parse()
                            .map_err(|_| format!("--at: {v:?} is not a number"))?,
                    );
                }
                Some("--bench-frames") => {
                    let v = value("--bench-frames")?;
                    o.bench_frames = Some(
                        v.parse()
                            .map_err(|_| format!("--bench-frames: {v:?} is not a count"))?,
                    );
                }
                Some("--exploration") => o.exploration = true,
                Some("--convergence") => o.convergence = true,
                Some("--steps") => o.steps = Some(value("--steps")?.into()),
                Some("--view") => o.view = Some(value("--view")?),
                Some("-h" | "--help") => return Err(USAGE.to_string()),
                Some(s) if s.starts_with("--") => {
                    return Err(format!("unknown option {s}\n{USAGE}"));
                }
                _ if o.problem.is_none() => o.problem = Some(a.into()),
                _ => return Err(format!("more than one problem file given\n{USAGE}")),
            }
        }
        Ok(o)
    }
}

/// The binary's usage line.
pub const USAGE: &str = "usage: quadplan [PROBLEM.toml] [--start] [--at SECS] [--steps STEPS.jsonl]\n                [--view NAME] [--exploration] [--convergence] [--bench-frames N]";

/// Opens the app's window and runs until it closes.
pub fn run(options: LaunchOptions) -> eframe::Result {
    let mut native = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_title(APP_NAME)
            .with_inner_size([1280.0, 800.0]),
        renderer: eframe::Renderer::Wgpu,
        ..eframe::NativeOptions::default()
    };
    if options.bench_frames.is_some() {
        // Measure rendering, not the display's refresh rate.
        native.wgpu_options.surface.present_mode = eframe::wgpu::PresentMode::AutoNoVsync;
    }
    eframe::run_native(
        APP_NAME,
        native,
        Box::new(move |cc| Ok(Box::new(QuadplanApp::launch(cc, &options)))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<LaunchOptions, String> {
        LaunchOptions::parse(args.iter().map(std::ffi::OsString::from))
    }

    #[test]
    fn command_line_takes_a_problem_and_options_and_refuses_unknown_ones() {
        let o = parse(&["p.toml", "--start", "--at", "2.5", "--bench-frames", "30"]).unwrap();
        assert_eq!(o.problem.as_deref(), Some(std::path::Path::new("p.toml")));
        assert!(o.start);
        assert_eq!(o.show_result_at_secs, Some(2.5));
        assert_eq!(o.bench_frames, Some(30));
        let o = parse(&[
            "--steps",
            "s.jsonl",
            "--view",
            "plot",
            "--exploration",
            "--convergence",
        ])
        .unwrap();
        assert_eq!(o.steps.as_deref(), Some(std::path::Path::new("s.jsonl")));
        assert_eq!(o.view.as_deref(), Some("plot"));
        assert!(o.exploration && o.convergence);
        assert!(parse(&["--steps"]).unwrap_err().contains("needs a value"));
        assert_eq!(parse(&[]).unwrap(), LaunchOptions::default());
        assert!(parse(&["--at"]).unwrap_err().contains("needs a value"));
        assert!(parse(&["--at", "x"]).unwrap_err().contains("not a number"));
        assert!(
            parse(&["--frobnicate"])
                .unwrap_err()
                .contains("unknown option")
        );
        assert!(
            parse(&["a.toml", "b.toml"])
                .unwrap_err()
                .contains("more than one")
        );
    }
}
