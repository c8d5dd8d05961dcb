//! UI tests of the app with egui_kittest.
//!
//! Most tests drive the UI flow (buttons, tabs, the worker, files) and need
//! no pixels: they run on a harness without a renderer, so no GPU and no
//! graphics driver. The tests that look at pixels (the snapshot and the
//! colours of the 3D view) render with wgpu; on a machine without an
//! adapter they print one line saying what to install (Debian: `libvulkan1
//! mesa-vulkan-drivers`, Mesa's software Vulkan driver) and pass without
//! checking, unless `QUADPLAN_REQUIRE_RENDERER=1` (as CI sets it), which
//! makes a missing adapter a failure. The backend is pinned to Vulkan here
//! (override with `WGPU_BACKEND`), because GL and Vulkan differ by a few
//! anti-aliased pixels in snapshots.
//!
//! Snapshots live in `tests/snapshots`; `UPDATE_SNAPSHOTS=1 cargo test`
//! writes them again.

use eframe::egui;
use eframe::egui::accesskit::Role;
use eframe::egui_wgpu::{self, wgpu};
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::{Harness, HarnessBuilder, SnapshotOptions};
use quadplan_viewer::QuadplanApp;
use quadplan_viewer::app::{GEAR, PLAY, SHOW, START, Tab};
use quadplan_viewer::view3d::RESET_CAMERA;
use std::io::Write as _;
use std::sync::Once;
use std::time::{Duration, Instant};

const SIZE: egui::Vec2 = egui::vec2(1280.0, 800.0);

/// The environment variable under which a missing wgpu adapter fails the
/// tests that need pixels instead of skipping them.
const REQUIRE_RENDERER: &str = "QUADPLAN_REQUIRE_RENDERER";

fn build(builder: HarnessBuilder<QuadplanApp>) -> Harness<'static, QuadplanApp> {
    let mut h = builder
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .with_step_dt(1.0 / 30.0)
        // Plans are sampled off the UI thread; these flow tests step frames
        // faster than that and expect a plan shown the frame after it is
        // asked for, so each frame waits for pending samples here.
        // `a_large_plan_samples_off_the_ui_thread` runs without the wait.
        .build_eframe(|cc| QuadplanApp::new(cc).with_sample_wait(SAMPLE_WAIT));
    h.run_steps(3);
    h
}

/// How long a flow test's frame may wait for a plan's samples.
const SAMPLE_WAIT: Duration = Duration::from_secs(20);

/// The app on a harness without a renderer: the UI flow, no pixels, no GPU.
/// The app sees no wgpu render state and draws its 3D view as plain lines.
fn harness() -> Harness<'static, QuadplanApp> {
    build(Harness::builder())
}

/// A fresh wgpu render state made as egui_kittest's own `.wgpu()` makes it
/// (software adapters first), or why there is none.
fn render_state() -> Result<egui_wgpu::RenderState, String> {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    if let egui_wgpu::WgpuSetup::CreateNew(s) = &mut setup {
        s.instance_descriptor.backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN);
    }
    let instance = pollster::block_on(setup.new_instance());
    let config = egui_wgpu::WgpuConfiguration {
        wgpu_setup: setup,
        ..Default::default()
    };
    pollster::block_on(egui_wgpu::RenderState::create(
        &config,
        &instance,
        None,
        egui_wgpu::RendererOptions::PREDICTABLE,
    ))
    .map_err(|e| e.to_string())
}

/// The app on a harness that renders with wgpu, for the tests that look at
/// pixels; `None` (after one line on stderr saying what to install) when
/// wgpu finds no adapter, unless [`REQUIRE_RENDERER`] is `1`.
fn gpu_harness() -> Option<Harness<'static, QuadplanApp>> {
    match render_state() {
        Ok(rs) => Some(build(
            Harness::builder()
                .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs)),
        )),
        Err(e) => {
            let install =
                "install a Vulkan driver (Debian: apt-get install libvulkan1 mesa-vulkan-drivers)";
            if std::env::var(REQUIRE_RENDERER).as_deref() == Ok("1") {
                panic!("{REQUIRE_RENDERER}=1 and wgpu found no adapter ({e}): {install}");
            }
            static SKIP_NOTE: Once = Once::new();
            SKIP_NOTE.call_once(|| {
                // Straight to stderr: libtest captures only print!/eprint!.
                let _ = writeln!(
                    std::io::stderr(),
                    "quadplan-viewer UI tests: SKIPPING the tests that need pixels, wgpu found no adapter ({e}); to run them {install}; {REQUIRE_RENDERER}=1 makes this a failure"
                );
            });
            None
        }
    }
}

/// Steps the UI until `done` holds or `timeout` passes (the planner runs
/// on its own thread in real time).
fn step_until(
    h: &mut Harness<'_, QuadplanApp>,
    timeout: Duration,
    mut done: impl FnMut(&QuadplanApp) -> bool,
) -> bool {
    let t = Instant::now();
    while t.elapsed() < timeout {
        h.step();
        if done(h.state()) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

/// An RGBA8 frame: width, height, pixels row by row.
struct Frame(u32, u32, Vec<u8>);

fn render(h: &mut Harness<'_, QuadplanApp>) -> Frame {
    let image = h.render().expect("render");
    let (w, ht) = image.dimensions();
    Frame(w, ht, image.into_raw())
}

/// Pixels of `frame` inside `rect` for which `pred(r, g, b)` holds.
fn count_pixels(frame: &Frame, rect: egui::Rect, pred: impl Fn(i32, i32, i32) -> bool) -> usize {
    let Frame(w, ht, data) = frame;
    let mut n = 0;
    for y in rect.top() as u32..(rect.bottom() as u32).min(*ht) {
        for x in rect.left() as u32..(rect.right() as u32).min(*w) {
            let i = ((y * w + x) * 4) as usize;
            let p = &data[i..i + 4];
            if pred(i32::from(p[0]), i32::from(p[1]), i32::from(p[2])) {
                n += 1;
            }
        }
    }
    n
}

/// The 3D view's area: right of the left panel, above the timeline.
fn view_rect() -> egui::Rect {
    egui::Rect::from_min_max(egui::pos2(480.0, 40.0), egui::pos2(1270.0, 650.0))
}

fn is_green(r: i32, g: i32, b: i32) -> bool {
    g > r + 50 && g > b + 40
}
fn is_blue(r: i32, g: i32, b: i32) -> bool {
    b > r + 70 && b > g + 30
}
fn is_magenta(r: i32, g: i32, b: i32) -> bool {
    r > g + 80 && b > g + 80
}

/// Presses Start and steps until the planner has finished.
fn plan(h: &mut Harness<'_, QuadplanApp>) {
    h.get_by_role_and_label(Role::Button, START).click();
    let finished = step_until(h, Duration::from_secs(120), |a| {
        !a.is_running() && a.run_status().is_some()
    });
    assert!(finished, "the planner did not finish in 120 s");
}

fn planned() -> Harness<'static, QuadplanApp> {
    let mut h = harness();
    plan(&mut h);
    h
}

/// [`planned`] on the wgpu renderer, for the tests that count pixels;
/// `None` (skip) where wgpu finds no adapter, see [`gpu_harness`].
fn gpu_planned() -> Option<Harness<'static, QuadplanApp>> {
    let mut h = gpu_harness()?;
    plan(&mut h);
    Some(h)
}

#[test]
fn app_opens_on_the_demo_problem_with_a_3d_view_of_it() {
    let h = harness();
    h.get_by_label_contains("wall between start and goal");
    let planner = h.get_by_label("Planner");
    assert_eq!(
        planner.value().as_deref(),
        Some("global-local"),
        "{planner:?}"
    );
    let simulator = h.get_by_label("Simulator");
    assert_eq!(simulator.value().as_deref(), Some("rk45"), "{simulator:?}");
    h.get_by_label("Start & goal");
    h.get_by_label("Quadrotor");
    h.get_by_label("Steps (0)");
    assert!(
        !h.get_by_role_and_label(Role::Button, START)
            .accesskit_node()
            .is_disabled()
    );
    assert!(
        h.get_all_by_label("?").count() >= 3,
        "a help button per module"
    );
    assert!(h.get_all_by_label(GEAR).count() >= 3, "a gear per module");
    h.get_by_label(RESET_CAMERA);
}

#[test]
fn the_3d_view_draws_the_start_the_goal_and_the_obstacles() {
    let Some(mut h) = gpu_harness() else { return };
    h.snapshot_options(
        "demo_problem",
        &SnapshotOptions::new().threshold(1.0).max_failed_pixels(800),
    );
    let image = render(&mut h);
    let rect = view_rect();
    assert!(
        count_pixels(&image, rect, is_green) > 30,
        "start pose (green) drawn"
    );
    assert!(
        count_pixels(&image, rect, is_blue) > 30,
        "goal pose (blue) drawn"
    );
    let grey_blue = count_pixels(&image, rect, |r, g, b| {
        b > r + 5 && b < r + 60 && r > 60 && (g - r).abs() < 40
    });
    assert!(grey_blue > 5000, "obstacles drawn: {grey_blue}");
}

#[test]
fn start_runs_the_planner_on_a_worker_and_the_steps_tab_fills() {
    let mut h = harness();
    h.get_by_role_and_label(Role::Button, START).click();
    h.step();
    h.step();
    if h.state().is_running() {
        assert!(
            h.get_by_role_and_label(Role::Button, START)
                .accesskit_node()
                .is_disabled(),
            "Start disables itself while running"
        );
    }
    let finished = step_until(&mut h, Duration::from_secs(120), |a| {
        !a.is_running() && a.run_status().is_some()
    });
    assert!(finished);
    let app = h.state();
    assert!(app.steps().len() >= 3, "{} steps", app.steps().len());
    let status = app.run_status().unwrap_or_default().to_string();
    assert!(status.starts_with("Solved"), "{status}");
    h.run_steps(2);
    h.get_by_label("#1");
    h.get_by_label(&format!("Steps ({})", h.state().steps().len()));
    assert!(h.get_all_by_label(PLAY).count() >= 1);
    assert!(h.get_all_by_label(SHOW).count() >= 1);
    assert!(h.get_all_by_label_contains("within tolerance").count() >= 1);
    assert!(
        h.state().shown().is_some(),
        "the result is shown in the view"
    );
}

/// Plays the last step's plan for 30 frames; checks that it advanced and
/// the quadrotor moved.
fn play_last_plan(h: &mut Harness<'_, QuadplanApp>) {
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    h.get_all_by_label(PLAY)
        .last()
        .expect("a step with a plan")
        .click();
    h.run_steps(2);
    let t0 = h.state().playback().time_secs;
    assert!(h.state().playback().playing);
    let p0 = h
        .state()
        .shown()
        .and_then(|s| s.sample_at(t0))
        .map(|s| s.state.pos_in_world)
        .unwrap();
    h.run_steps(30);
    let app = h.state();
    let t1 = app.playback().time_secs;
    assert!(t1 > t0 + 0.2, "playback advanced: {t0} -> {t1}");
    let p1 = app
        .shown()
        .and_then(|s| s.sample_at(t1))
        .map(|s| s.state.pos_in_world)
        .unwrap();
    assert!((p1 - p0).norm() > 1e-3, "the quadrotor moved");
}

#[test]
fn play_animates_the_plan_and_the_timeline_scrubs() {
    let mut h = planned();
    play_last_plan(&mut h);
    h.get_by_label_contains("elapsed");
    h.get_by_label_contains("remaining");
}

#[test]
fn a_playing_plan_draws_its_trajectory_and_the_quadrotor() {
    let Some(mut h) = gpu_harness() else { return };
    plan(&mut h);
    play_last_plan(&mut h);
    let image = render(&mut h);
    assert!(
        count_pixels(&image, view_rect(), is_magenta) > 100,
        "the trajectory (magenta) is drawn"
    );
    let orange = count_pixels(&image, view_rect(), |r, g, b| {
        r > 180 && g > 70 && g < 160 && b < 80
    });
    assert!(
        orange > 30,
        "the animated quadrotor (orange) is drawn: {orange}"
    );
}

#[test]
fn show_opens_the_plan_as_a_table_grouped_by_segment() {
    let mut h = planned();
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    h.get_all_by_label(SHOW)
        .last()
        .expect("a step with a plan")
        .click();
    h.run_steps(3);
    h.get_by_label_contains("Plan table:");
    h.get_by_label_contains("Segment 1:");
    h.get_by_label("Export CSV…");
    let table = h.state().tables().next().expect("a table window");
    assert!(
        table.groups().len() >= 2,
        "{} segments",
        table.groups().len()
    );
    let csv = quadplan_viewer::table::to_csv(table.groups());
    assert!(csv.starts_with("segment,time_s,x,y,z"));
}

#[test]
fn an_invalid_parameter_shows_its_error_and_start_is_refused() {
    let mut h = harness();
    h.get_all_by_label(GEAR)
        .next()
        .expect("planner gear")
        .click();
    h.run_steps(2);
    h.get_by_label_contains("global-local: parameters");
    h.get_by_label("tolerance").focus();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_label("tolerance").type_text("abc");
    h.run_steps(2);
    h.get_by_label("tolerance = \"abc\" is not a number");
    h.get_by_label_contains("Start refused");
    let start = h.get_by_role_and_label(Role::Button, START);
    assert!(start.accesskit_node().is_disabled());
    start.click();
    h.run_steps(2);
    assert!(!h.state().is_running(), "Start is refused");
    let ctx = egui::Context::default();
    let err = h.state_mut().start(&ctx).unwrap_err();
    assert!(err.iter().any(|e| e.contains("tolerance")), "{err:?}");
}

#[test]
fn the_camera_orbits_with_the_mouse_and_resets() {
    let mut h = harness();
    let home = h.state().scene3d().home;
    let c = view_rect().center();
    h.drag_at(c);
    h.step();
    h.hover_at(c + egui::vec2(80.0, 30.0));
    h.step();
    h.drop_at(c + egui::vec2(80.0, 30.0));
    h.run_steps(2);
    assert_ne!(h.state().scene3d().camera, home, "dragging orbits");
    h.get_by_label(RESET_CAMERA).click();
    h.run_steps(2);
    assert_eq!(h.state().scene3d().camera, home);
}

#[test]
fn the_views_drop_down_switches_to_the_plot_view() {
    let mut h = planned();
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("plot").click();
    h.run_steps(3);
    h.get_by_label("position (m)");
    h.get_by_label("actuators");
}

#[test]
fn unsaved_edits_are_confirmed_and_a_bad_problem_file_shows_the_cli_error() {
    let dir = std::env::temp_dir().join(format!("quadplan-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[start]\nposition = [1, 2, 3]\n[goal]\nposition = [0, 0, 0]\nspeed = 3\n",
    )
    .unwrap();
    let expected = quadplan_core::load_problem(&bad).unwrap_err().to_string();

    let mut h = harness();
    h.state_mut().edit_problem(|p| p.start.pos_in_world.z = 1.4);
    h.run_steps(2);
    h.get_by_label("(edited)");
    h.get_by_label("Open problem…").click();
    h.run_steps(2);
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert!(h.state().confirming().is_none());
    assert!(h.state().is_dirty(), "the edits are kept");

    h.state_mut().open_problem_file(&bad);
    h.run_steps(2);
    h.get_by_label("Discard changes").click();
    h.run_steps(2);
    h.get_by_label(&expected);
    assert!(
        expected.starts_with(&bad.display().to_string()),
        "{expected}"
    );
    assert_eq!(
        h.state().problem().start.pos_in_world.z,
        1.4,
        "a file that fails to load changes nothing"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Centre of the pixels for which `pred` holds, in `rect`.
fn centroid(
    frame: &Frame,
    rect: egui::Rect,
    pred: impl Fn(i32, i32, i32) -> bool,
) -> Option<egui::Pos2> {
    let Frame(w, ht, data) = frame;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for y in rect.top() as u32..(rect.bottom() as u32).min(*ht) {
        for x in rect.left() as u32..(rect.right() as u32).min(*w) {
            let i = ((y * w + x) * 4) as usize;
            if pred(
                i32::from(data[i]),
                i32::from(data[i + 1]),
                i32::from(data[i + 2]),
            ) {
                sx += f64::from(x);
                sy += f64::from(y);
                n += 1.0;
            }
        }
    }
    (n > 0.0).then(|| egui::pos2((sx / n) as f32, (sy / n) as f32))
}

#[test]
fn moving_the_start_shows_in_the_view_at_once() {
    let Some(mut h) = gpu_harness() else { return };
    let before = centroid(&render(&mut h), view_rect(), is_green).expect("start drawn");
    h.state_mut().edit_problem(|p| p.start.pos_in_world.y = 5.0);
    h.step();
    let after = centroid(&render(&mut h), view_rect(), is_green).expect("start drawn");
    assert!((after - before).length() > 30.0, "{before:?} -> {after:?}");
}

// ---- issue 11: SQP iterations as steps, exploration, convergence, the quadcopter ----

use quadplan_core::StepKind;
use quadplan_viewer::app::{CONVERGENCE, FOLLOW_LATEST, PLAY_ALL, SHOW_EXPLORATION};

fn is_red(r: i32, g: i32, b: i32) -> bool {
    r > 200 && g < 60 && b < 60
}
fn is_path_yellow(r: i32, g: i32, b: i32) -> bool {
    r > 200 && g > 180 && b < 100
}

/// Steps the UI until the step sequence ends; returns the steps it showed,
/// in order, each once.
fn play_through(h: &mut Harness<'_, QuadplanApp>) -> Vec<usize> {
    let mut shown = Vec::new();
    let t = Instant::now();
    while h.state().sequence().is_some() && t.elapsed() < Duration::from_secs(120) {
        if let Some(i) = h.state().sequence().and_then(|s| s.current())
            && shown.last() != Some(&i)
        {
            shown.push(i);
        }
        h.step();
    }
    assert!(h.state().sequence().is_none(), "the sequence ended");
    shown
}

#[test]
fn sqp_iterations_are_grouped_under_their_local_search_and_play_in_order() {
    let Some(mut h) = gpu_planned() else { return };
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    let steps = h.state().steps().to_vec();
    let local = steps
        .iter()
        .rposition(|e| e.kind == StepKind::LocalSearch)
        .expect("a local search");
    let iterations: Vec<usize> = (0..local)
        .rev()
        .take_while(|&i| steps[i].kind == StepKind::SqpIteration)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    // The candidate, its time steps and its Gauss–Newton steps.
    assert!(iterations.len() >= 4, "{} iterations", iterations.len());

    // Collapsed by default: a header, no line per iteration.
    let header = format!("{} SQP iterations", iterations.len());
    h.get_by_label(&header);
    assert_eq!(h.query_all_by_label_contains("· trust ").count(), 0);

    // Play on the local search: the graph's path, then every iterate in order.
    let with_play: Vec<usize> = steps
        .iter()
        .enumerate()
        .filter(|(_, e)| e.plan.is_some() && e.kind != StepKind::SqpIteration)
        .map(|(i, _)| i)
        .collect();
    let k = with_play.iter().position(|&i| i == local).unwrap();
    h.get_all_by_label(PLAY).nth(k).expect("its Play").click();
    h.run_steps(2);
    let first = h.state().shown_step().expect("a step shown");
    assert_eq!(
        steps[first].kind,
        StepKind::ShortestPath,
        "starts at the graph's path"
    );
    let red_before = count_pixels(&render(&mut h), view_rect(), is_red);
    let shown = play_through(&mut h);
    let mut expected = vec![first];
    expected.extend(&iterations);
    expected.push(local);
    assert_eq!(shown[1..], expected[1..], "every iteration, in order");
    let gap = |i: usize| steps[i].violations.as_ref().unwrap().max();
    assert!(gap(iterations[0]) > 1e-3 && gap(local) < 1e-6);
    assert_eq!(
        h.state().shown_step(),
        Some(local),
        "ends on the final plan"
    );
    let red_after = count_pixels(&render(&mut h), view_rect(), is_red);
    assert!(
        red_before > 40 && red_after * 4 < red_before,
        "the red gaps shrink: {red_before} -> {red_after} pixels"
    );

    // Opened: one line per iteration.
    h.get_by_label(&header).click();
    h.run_steps(3);
    assert_eq!(
        h.get_all_by_label_contains("· trust ").count(),
        iterations.len(),
        "one line per iteration when opened"
    );

    assert!(
        h.state().follows_latest(),
        "Play leaves \"{FOLLOW_LATEST}\" ticked"
    );
}

#[test]
fn play_all_steps_runs_through_the_whole_search_in_order() {
    let mut h = planned();
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    let n = h.state().steps().len();
    h.get_by_label(PLAY_ALL).click();
    h.run_steps(1);
    let shown = play_through(&mut h);
    assert_eq!(
        shown,
        (0..n).collect::<Vec<_>>(),
        "from generation to finish"
    );
}

#[test]
fn play_on_a_step_keeps_following_ticked() {
    let mut h = planned();
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    h.get_all_by_label(PLAY).last().expect("a Play").click();
    h.run_steps(2);
    assert!(h.state().playback().playing);
    assert!(h.state().follows_latest());
    let node = h.get_by_label(FOLLOW_LATEST);
    assert_eq!(
        node.accesskit_node().toggled(),
        Some(eframe::egui::accesskit::Toggled::True)
    );
}

#[test]
fn show_exploration_draws_the_pool_and_the_chosen_path() {
    let Some(mut h) = gpu_planned() else { return };
    let steps = h.state().steps().to_vec();
    let pool: usize = steps
        .iter()
        .filter_map(|e| e.exploration.as_ref())
        .filter(|x| x.layer == quadplan_core::ExplorationLayer::Pool)
        .map(|x| x.lines.len())
        .sum();
    assert!(pool > 500, "the pool is in the events: {pool} lines");
    let before = count_pixels(&render(&mut h), view_rect(), is_path_yellow);
    assert_eq!(h.state().exploration_line_count(), 0, "off by default");
    h.get_by_label(SHOW_EXPLORATION).click();
    h.run_steps(2);
    assert!(h.state().shows_exploration());
    let path = steps
        .iter()
        .rev()
        .find_map(|e| {
            e.exploration
                .as_ref()
                .filter(|x| x.layer == quadplan_core::ExplorationLayer::Path)
        })
        .expect("a path")
        .lines
        .len();
    assert_eq!(h.state().exploration_line_count(), pool + path);
    let after = count_pixels(&render(&mut h), view_rect(), is_path_yellow);
    assert!(
        after > before + 100,
        "the path is drawn: {before} -> {after}"
    );
    h.get_by_label_contains("exploration:");
    h.get_by_label(SHOW_EXPLORATION).click();
    h.run_steps(2);
    assert_eq!(h.state().exploration_line_count(), 0, "off again");
}

#[test]
fn the_plot_view_shows_the_convergence_of_the_sqp_iterations() {
    // With QUADPLAN_DOCS_IMAGES=1, on the renderer, writing
    // docs/convergence.png (the README's).
    let docs = std::env::var(DOCS_IMAGES).as_deref() == Ok("1");
    let mut h = if docs {
        gpu_planned().expect("a renderer for docs/convergence.png")
    } else {
        planned()
    };
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("plot").click();
    h.run_steps(3);
    h.get_by_label(CONVERGENCE).click();
    h.run_steps(3);
    assert_eq!(
        h.state().plot_tab(),
        quadplan_viewer::app::PlotTab::Convergence
    );
    for title in quadplan_viewer::plot::CONVERGENCE_PANELS {
        h.get_by_label(title);
    }
    assert!(
        h.get_all_by_label("local search 1").count() >= 3,
        "a legend per plot"
    );
    let rounds = quadplan_viewer::plot::convergence(h.state().steps());
    let last = rounds.last().unwrap();
    assert!(last.points.len() >= 4, "{} iterates", last.points.len());
    assert!(last.points[0].largest_gap > 1e-3);
    assert!(last.points.last().unwrap().largest_gap < 1e-6);
    // README's caption of docs/convergence.png quotes this run's figures.
    let (first, end) = (last.points[0], *last.points.last().unwrap());
    let caption = format!(
        "in {} iterations the largest gap falls from {:.1} to {:.0e} and the flight from {:.1} s to {:.1} s",
        end.iteration, first.largest_gap, end.largest_gap, first.duration, end.duration
    );
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    assert!(
        readme.contains(&caption),
        "README's convergence caption should say: {caption}"
    );
    if docs {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        h.render()
            .expect("render")
            .save(root.join("docs/convergence.png"))
            .expect("docs/ is writable");
    }
}

#[test]
fn escape_closes_the_plan_table() {
    let mut h = planned();
    h.state_mut().select_tab(Tab::Steps);
    h.run_steps(2);
    h.get_all_by_label(SHOW).last().expect("a Show").click();
    h.run_steps(3);
    assert_eq!(h.state().tables().count(), 1);
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert_eq!(h.state().tables().count(), 0, "Escape closed it");
}

#[test]
fn the_quadcopter_is_drawn_larger_by_default_and_its_collision_body_on_request() {
    let Some(mut h) = gpu_harness() else { return };
    h.get_by_label_contains("quadcopter drawn ×3");
    let big = count_pixels(&render(&mut h), view_rect(), is_green);
    let mut style = *h.state().style();
    style.quad_scale = 1.0;
    h.state_mut().set_style(style);
    h.run_steps(2);
    h.get_by_label_contains("quadcopter at true size");
    let small = count_pixels(&render(&mut h), view_rect(), is_green);
    assert!(
        big > 4 * small.max(1),
        "×3 covers more: {small} -> {big} pixels"
    );
    let yellow = |r: i32, g: i32, b: i32| r > 200 && g > 170 && b < 80;
    let without = count_pixels(&render(&mut h), view_rect(), yellow);
    h.get_by_label("Collision body").click();
    h.run_steps(2);
    assert!(h.state().style().collision_body);
    let with = count_pixels(&render(&mut h), view_rect(), yellow);
    assert!(
        with > without + 30,
        "collision body drawn: {without} -> {with}"
    );
}

/// Opening a plan that takes a long time to sample (a 1000 s hover: 200 001
/// samples at the check's 5 ms) does not block the frame: the frames after
/// it return while the samples are still being made on their own thread,
/// the UI keeps answering clicks, and the plan shows once sampled.
#[test]
fn a_large_plan_samples_off_the_ui_thread() {
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_pixels_per_point(1.0)
        .build_eframe(|cc| QuadplanApp::new(cc));
    h.run_steps(2);
    let start = h.state().problem().start;
    let hover = h.state().problem().quadrotor.hover_actuator();
    let plan = quadplan_core::Plan::from_segments(vec![quadplan_core::Segment {
        start,
        actuators: quadplan_core::Actuators::uniform(hover),
        duration: 1000.0,
    }]);
    let dir = std::env::temp_dir().join(format!("quadplan-large-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("large.json");
    std::fs::write(&path, plan.to_json()).unwrap();

    h.state_mut().open_plan_file(&path);
    assert!(h.state().is_sampling());
    h.step();
    h.step();
    assert!(
        h.state().is_sampling() && h.state().shown().is_none(),
        "two frames went by while the plan was still sampling"
    );
    // The UI still answers: a click switches tabs while it samples.
    h.get_by_label("Quadrotor").click();
    h.step();
    h.step();
    assert_eq!(h.state().tab(), Tab::Quadrotor);
    let shown = step_until(&mut h, Duration::from_secs(120), |a| a.shown().is_some());
    assert!(shown, "the plan never showed");
    let s = h.state().shown().unwrap();
    assert_eq!(s.plan.segments, plan.segments);
    assert!(s.samples.len() > 200_000, "{}", s.samples.len());
    assert!((s.duration_secs() - 1000.0).abs() < 1e-9);
    assert!(!h.state().is_sampling());
    std::fs::remove_dir_all(&dir).ok();
}

/// Obstacles drawn translucent: from some side the wall hides part of the
/// plan (the camera orbits round the scene in steps, the plan playing);
/// there, at opacity 0.2, the plan shows through the wall (on lavapipe,
/// 422 magenta pixels became 597-608 from two sides) and the wall itself
/// is seen less (a quarter fewer grey-blue pixels). The slider is in the
/// 3D view's display row; opacity 1 is the default.
#[test]
fn translucent_obstacles_show_the_plan_behind_them() {
    let Some(mut h) = gpu_harness() else { return };
    plan(&mut h);
    play_last_plan(&mut h);
    h.get_by_role_and_label(Role::Slider, "Obstacle opacity");
    assert_eq!(h.state().style().obstacle_opacity, 1.0, "opaque by default");
    let grey_blue =
        |r: i32, g: i32, b: i32| b > r + 5 && b < r + 60 && r > 60 && (g - r).abs() < 40;
    let mut seen = Vec::new();
    for _ in 0..8 {
        // Pause so the quadrotor stays where it is between the two frames.
        let mut counts = [(0, 0); 2];
        for (k, opacity) in [1.0, 0.2].into_iter().enumerate() {
            let mut style = *h.state().style();
            style.obstacle_opacity = opacity;
            h.state_mut().set_style(style);
            h.run_steps(2);
            let f = render(&mut h);
            counts[k] = (
                count_pixels(&f, view_rect(), is_magenta),
                count_pixels(&f, view_rect(), grey_blue),
            );
        }
        seen.push(counts);
        let c = view_rect().center();
        h.drag_at(c);
        h.step();
        h.hover_at(c + egui::vec2(90.0, 0.0));
        h.step();
        h.drop_at(c + egui::vec2(90.0, 0.0));
        h.run_steps(2);
    }
    assert!(
        seen.iter()
            .any(|[(m1, w1), (m2, w2)]| *m2 > m1 + 100 && *w2 < w1 * 9 / 10),
        "from some side the plan shows through a translucent wall: [(magenta, wall) at 1, at 0.2] {seen:?}"
    );
}

/// Where `QUADPLAN_DOCS_IMAGES=1` has the map tests and the convergence
/// test write their frames (the screenshots of docs/maps.md and README's
/// convergence plot).
const DOCS_IMAGES: &str = "QUADPLAN_DOCS_IMAGES";

#[test]
fn point_clouds_and_octomaps_are_drawn_coloured_by_height() {
    let Some(mut h) = gpu_harness() else { return };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Height colours once shaded: yellow (upper), cyan (lower).
    let yellow = |r: i32, g: i32, b: i32| r > 120 && g > 100 && b * 3 < r;
    let cyan = |r: i32, g: i32, b: i32| g > 100 && b > 100 && r * 3 < g;
    for name in ["scanned_room", "pillars_octomap"] {
        h.state_mut()
            .load_problem_file(&root.join(format!("assets/problems/{name}.toml")));
        h.run_steps(3);
        assert!(
            h.state()
                .problem()
                .scene
                .obstacles()
                .iter()
                .any(|o| matches!(
                    o.shape,
                    quadplan_core::ObstacleShape::Balls { .. }
                        | quadplan_core::ObstacleShape::Leaves { .. }
                )),
            "{name} opened"
        );
        let image = h.render().expect("render");
        if std::env::var(DOCS_IMAGES).as_deref() == Ok("1") {
            image
                .save(root.join(format!("docs/{name}.png")))
                .expect("docs/ is writable");
        }
        let (w, ht) = image.dimensions();
        let frame = Frame(w, ht, image.into_raw());
        let (upper, lower) = (
            count_pixels(&frame, view_rect(), yellow),
            count_pixels(&frame, view_rect(), cyan),
        );
        assert!(
            upper > 300 && lower > 300,
            "{name}: the map is drawn in height colours: {upper} yellow and {lower} cyan pixels"
        );
    }
}

#[test]
fn the_best_flight_tab_plots_an_improving_run_shortening_its_flight() {
    let mut h = harness();
    // global-local's gear: improve until the flight is 1.7 s or shorter
    // (the demo's first plan is about 2.2 s), so the run ends on its own.
    assert!(h.state_mut().planner_params_mut().set_text("improve", "1"));
    assert!(
        h.state_mut()
            .planner_params_mut()
            .set_text("cost_threshold", "1.7")
    );
    plan(&mut h);
    let points = quadplan_viewer::plot::best_flight(h.state().steps());
    assert!(
        points.len() >= 2,
        "a first plan and an improvement: {points:?}"
    );
    assert!(
        points
            .windows(2)
            .all(|w| w[1][1] < w[0][1] && w[1][0] >= w[0][0])
    );
    assert!(points.last().unwrap()[1] <= 1.7, "{points:?}");
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("plot").click();
    h.run_steps(3);
    h.get_by_label(quadplan_viewer::app::BEST_FLIGHT).click();
    h.run_steps(3);
    assert_eq!(
        h.state().plot_tab(),
        quadplan_viewer::app::PlotTab::BestFlight
    );
    h.get_by_label(quadplan_viewer::plot::BEST_FLIGHT_PANEL);
}

/// The plot view on dynobench's `recovery` (an upside-down start, limits on
/// the world velocity, the body rates and the diagonal rates), solved.
fn recovery_plots(mut h: Harness<'static, QuadplanApp>) -> Harness<'static, QuadplanApp> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    h.state_mut()
        .load_problem_file(&root.join("assets/problems/dynobench/recovery.toml"));
    h.run_steps(2);
    plan(&mut h);
    assert!(h.state().shown().is_some(), "{:?}", h.state().run_status());
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("plot").click();
    h.run_steps(3);
    h
}

/// Issue 31's readable plots. Before: six plots with 42-point data areas
/// in the 800-point window, y axes labelled "0" and "1" or only "0", and
/// the body-rate legend's 15 entries ("p limit", "-p limit", …) in two
/// rows. Now each data area is at least 120 points high (the panel
/// scrolls, to the wheel over a plot too), each y axis labels three ticks
/// or more, a limit is one band with one legend entry, and every legend is
/// one row within its plot's width. Read from the app's record of what it
/// drew, checked against the accessibility tree; no renderer needed. On a
/// renderer the view is written to `CARGO_TARGET_TMPDIR/plot_view.png`.
#[test]
fn the_state_plots_are_tall_with_labelled_axes_and_one_row_legends() {
    let gpu = gpu_harness();
    let renders = gpu.is_some();
    let mut h = recovery_plots(gpu.unwrap_or_else(harness));
    let drawn = h.state().drawn_plots().to_vec();
    let panels: Vec<&str> = drawn.iter().map(|d| d.panel.as_str()).collect();
    assert_eq!(
        panels,
        [
            "position (m)",
            "attitude (rad)",
            "body velocity (m/s)",
            "body rate (rad/s)",
            "actuators",
            "world velocity (m/s)"
        ]
    );
    for d in &drawn {
        let rect = d.rect.expect("every plot shown");
        assert!(
            rect.height() >= quadplan_viewer::plot::MIN_PLOT_HEIGHT,
            "{}: {rect:?}",
            d.panel
        );
        let label = format!("{} plot", d.panel);
        let node = h.get_by_label(&label);
        assert!((node.rect().min - rect.min).length() < 1.0, "{}", d.panel);
        assert!(d.y_ticks.len() >= 3, "{}: {:?}", d.panel, d.y_ticks);
        let names: Vec<&str> = d.legend.iter().map(|(n, _)| n.as_str()).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{}: {names:?}", d.panel);
        assert!(!names.iter().any(|n| n.starts_with('-')), "{names:?}");
        for (name, r) in &d.legend {
            assert_eq!(r.top(), d.legend[0].1.top(), "{}: one row", d.panel);
            assert!(r.right() <= rect.right() + 0.5, "{}: {name} fits", d.panel);
            assert!(
                h.query_all_by_label(name)
                    .any(|n| (n.rect().min - r.min).length() < 1.0),
                "{name} in the accessibility tree"
            );
        }
    }
    let legend = |panel: &str| -> Vec<String> {
        let d = drawn.iter().find(|d| d.panel == panel).unwrap();
        d.legend.iter().map(|(n, _)| n.clone()).collect()
    };
    let rates = ["p", "q", "r", "(p+q)/sqrt2", "(p-q)/sqrt2"];
    let mut expected: Vec<String> = rates.iter().map(|r| r.to_string()).collect();
    expected.extend(rates.iter().map(|r| format!("{r} limit")));
    assert_eq!(legend("body rate (rad/s)"), expected);
    assert_eq!(
        legend("world velocity (m/s)"),
        ["vx", "vy", "vz", "vx limit", "vy limit", "vz limit"]
    );
    assert_eq!(legend("position (m)"), ["x", "y", "z"]);

    // Unticking a plot's title hides it; the others stay.
    h.get_by_label("position (m)").click();
    h.run_steps(3);
    let hidden = h.state().drawn_plots();
    assert!(hidden[0].rect.is_none() && hidden[0].legend.is_empty());
    assert!(hidden[1..].iter().all(|d| d.rect.is_some()));
    h.get_by_label("position (m)").click();
    h.run_steps(3);
    assert!(h.state().drawn_plots()[0].rect.is_some());

    // Six plots do not fit: the panel scrolls, the wheel over a plot
    // scrolling it (not panning or zooming the plot).
    let drawn = h.state().drawn_plots().to_vec();
    let last = drawn.last().unwrap().rect.unwrap();
    assert!(last.bottom() > SIZE.y, "{last:?}");
    let before = drawn[2].clone();
    h.hover_at(before.rect.unwrap().center());
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, -300.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(10);
    let after = h.state().drawn_plots()[2].clone();
    let (r0, r1) = (before.rect.unwrap(), after.rect.unwrap());
    assert!(r1.top() < r0.top() - 100.0, "{r0:?} -> {r1:?}");
    assert_eq!(
        (r1.height(), &after.y_ticks),
        (r0.height(), &before.y_ticks)
    );
    if renders {
        let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plot_view.png");
        h.render().expect("render").save(&path).unwrap();
        let _ = writeln!(std::io::stderr(), "plot view: {}", path.display());
    }
}

// ---- the editor: a problem built around a scene ----

use quadplan_core::math::Vec3;
use quadplan_viewer::app::{ADD_BOX, Item, NEW_FROM_SCENE};
use quadplan_viewer::files::FileRequest;

/// A fresh folder holding a copy of the building (glTF: a floor 6 × 4 m at
/// z = 0, inner walls at x = 2 and x = 4), so a problem saved beside it
/// names it by its bare file name.
fn folder_with_building(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-editor-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
    std::fs::copy(assets.join("building.glb"), dir.join("building.glb")).unwrap();
    dir
}

/// A click (press and release, no drag) where the 3D view drew `world`.
fn click_on(h: &mut Harness<'_, QuadplanApp>, world: Vec3) {
    let pos = h
        .state()
        .screen_pos_of(&world)
        .unwrap_or_else(|| panic!("{world:?} is not in view"));
    let rect = h.state().scene3d().rect.expect("the 3D view was drawn");
    assert!(
        rect.shrink(10.0).contains(pos),
        "{world:?} drawn at {pos:?}, out of {rect:?}"
    );
    h.hover_at(pos);
    h.step();
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run_steps(2);
}

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() < 2e-3
}

/// Whether box `b` has these corners (to 1e-6 m: the file's floor is f32).
fn box_is(b: &quadplan_core::Bounds, min: [f64; 3], max: [f64; 3]) -> bool {
    (0..3).all(|k| (b.min[k] - min[k]).abs() < 1e-6 && (b.max[k] - max[k]).abs() < 1e-6)
}

/// The editor's flow up to a start inside the box: the building opened
/// with "New problem from a scene" (the file as a dialog gives it), the
/// start placed on the floor and the goal on a wall by clicks, a box added
/// and moved with the keys, then the start moved into it.
fn start_moved_into_a_box(h: &mut Harness<'_, QuadplanApp>, dir: &std::path::Path) {
    h.state_mut()
        .file_chosen(FileRequest::NewFromScene, &dir.join("building.glb"));
    h.run_steps(3);
    assert_eq!(h.state().tab(), Tab::Editor);
    assert!(h.state().is_dirty(), "a new problem is not saved yet");
    let p = h.state().problem();
    assert_eq!(p.scene.obstacles().len(), 3, "floor and two walls");
    // The floor's box and the walls' top (f32 in the file).
    let (min, max) = (Vec3::from(p.bounds.min), Vec3::from(p.bounds.max));
    assert!((min - Vec3::new(0.0, 0.0, -0.1)).norm() < 1e-6, "{min:?}");
    assert!((max - Vec3::new(6.0, 4.0, 2.5)).norm() < 1e-6, "{max:?}");
    assert!(
        p.source.bounds.is_some(),
        "the bounds are written, editable"
    );

    h.state_mut().select_item(Item::Start);
    click_on(h, Vec3::new(5.0, 0.8, 0.0));
    let start = h.state().problem().start.pos_in_world;
    assert!(
        near(start, Vec3::new(5.0, 0.8, 0.5)),
        "0.5 m over the floor: {start:?}"
    );
    // On the east face of the wall at x = 4 (3.95 to 4.05): off it along its
    // normal, at the chosen height.
    h.state_mut().select_item(Item::Goal);
    h.state_mut().set_place_height(0.6);
    click_on(h, Vec3::new(4.05, 2.5, 1.5));
    let goal = h.state().problem().goal.pos_in_world;
    assert!(
        near(goal, Vec3::new(4.65, 2.5, 1.5)),
        "0.6 m off the wall: {goal:?}"
    );
    h.state_mut().set_place_height(0.5);
    click_on(h, Vec3::new(5.0, 3.2, 0.0));
    let goal = h.state().problem().goal.pos_in_world;
    assert!(near(goal, Vec3::new(5.0, 3.2, 0.5)), "{goal:?}");
    assert!(h.state().problem().validate().is_empty());

    // A box stands on the floor below the bounds' centre; the arrow keys
    // move it by the step, Shift+Page Up makes it taller.
    h.get_by_label(ADD_BOX).click();
    h.run_steps(2);
    assert_eq!(h.state().editor_selection(), Item::Box(0));
    let b = h.state().problem().source.boxes[0];
    assert!(box_is(&b, [2.5, 1.5, 0.0], [3.5, 2.5, 1.0]), "{b:?}");
    h.state_mut().set_key_step(0.5);
    for _ in 0..4 {
        h.key_press(egui::Key::ArrowRight);
        h.step();
    }
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::PageUp);
    h.run_steps(2);
    let b = h.state().problem().source.boxes[0];
    assert!(box_is(&b, [4.5, 1.5, 0.0], [5.5, 2.5, 1.5]), "{b:?}");
    assert!(h.state().problem().validate().is_empty());

    // The start up into the box: refused, in red beside it.
    h.state_mut().select_item(Item::Start);
    for _ in 0..2 {
        h.key_press(egui::Key::ArrowUp);
        h.step();
    }
    h.run_steps(2);
    assert!(near(
        h.state().problem().start.pos_in_world,
        Vec3::new(5.0, 1.8, 0.5)
    ));
}

#[test]
fn a_problem_is_built_around_a_scene_by_clicks_and_keys_then_saved_and_planned() {
    let dir = folder_with_building("flow");
    let mut h = harness();
    // Unsaved edits are asked about first, as opening a problem does.
    h.state_mut().edit_problem(|p| p.start.pos_in_world.z = 1.4);
    h.run_steps(2);
    h.get_by_label(NEW_FROM_SCENE).click();
    h.run_steps(2);
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(h.state().problem().start.pos_in_world.z, 1.4, "kept");

    start_moved_into_a_box(&mut h, &dir);
    let message = "start at [5, 1.8, 0.5]: the body penetrates an obstacle (touching is allowed)";
    h.get_by_label(message);
    assert_eq!(h.state().problem().validate(), vec![message.to_string()]);
    assert!(!h.state().start_blockers().is_empty(), "Start is refused");
    // The planners refuse it with the same words (outcome::start).
    let registry = quadplan_builtin::builtin_registry();
    let planner = registry.planner("global-local").unwrap();
    let sim = registry
        .simulator("rk45", &quadplan_core::ParamValues::default())
        .unwrap();
    let stop = quadplan_core::Termination::with_time_limit(quadplan_core::CancelToken::new(), 30.0);
    let mut params = quadplan_core::ParamValues::default();
    params.set("seed", 0.0);
    let refused = planner
        .solve(
            h.state().problem(),
            sim.as_ref(),
            &params,
            &stop,
            &mut Vec::new(),
        )
        .unwrap_err();
    assert!(refused.to_string().contains(message), "{refused}");

    // Back down, the box moved aside: valid again.
    for _ in 0..2 {
        h.key_press(egui::Key::ArrowDown);
        h.step();
    }
    h.state_mut().select_item(Item::Box(0));
    for _ in 0..4 {
        h.key_press(egui::Key::ArrowLeft);
        h.step();
    }
    h.run_steps(2);
    assert!(h.query_by_label(message).is_none(), "the message is gone");
    assert!(h.state().problem().validate().is_empty());

    // Saved beside the scene, the TOML names it by its bare name and the
    // CLI's loader reads back what the app built.
    let toml = dir.join("built.toml");
    h.state_mut().file_chosen(FileRequest::SaveProblemAs, &toml);
    h.run_steps(2);
    assert!(!h.state().is_dirty());
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("file = \"building.glb\""), "{text}");
    let back = quadplan_core::load_problem(&toml).unwrap_or_else(|e| panic!("{e}"));
    let built = h.state().problem();
    assert_eq!(back.start, built.start);
    assert_eq!(back.goal, built.goal);
    assert_eq!(back.bounds, built.bounds);
    assert_eq!(back.source.boxes, built.source.boxes);
    assert_eq!(back.scene.obstacles().len(), 4);
    let outcome = planner
        .solve(&back, sim.as_ref(), &params, &stop, &mut Vec::new())
        .unwrap();
    assert!(outcome.status.is_solved(), "{:?}", outcome.status);
    let check =
        quadplan_core::check::check_plan(&back, sim.as_ref(), &outcome.plan.unwrap()).unwrap();
    assert!(check.passes(1e-6), "{:?}", check.violations);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_editor_draws_a_start_inside_a_box_red() {
    // With QUADPLAN_DOCS_IMAGES=1, on the renderer, writing docs/editor.png
    // (the README's).
    let docs = std::env::var(DOCS_IMAGES).as_deref() == Ok("1");
    let Some(mut h) = gpu_harness() else {
        assert!(!docs, "a renderer for docs/editor.png");
        return;
    };
    let dir = folder_with_building("red");
    start_moved_into_a_box(&mut h, &dir);
    let start = h.state().problem().start.pos_in_world;
    let at = h.state().screen_pos_of(&start).unwrap();
    let around = egui::Rect::from_center_size(at, egui::vec2(160.0, 160.0));
    // Red as the shaded model shows it (no other red near it).
    let red_shaded = |r: i32, g: i32, b: i32| r > 120 && g * 3 < r && b * 3 < r;
    let message = "start at [5, 1.8, 0.5]: the body penetrates an obstacle (touching is allowed)";
    h.get_by_label(message);
    // README's caption of docs/editor.png quotes the message it shows.
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    assert!(
        readme.contains(&format!(
            "drawn red with its message, {message}](docs/editor.png)"
        )),
        "README's editor caption should quote: {message}"
    );
    h.remove_cursor();
    h.run_steps(2);
    let image = h.render().expect("render");
    if docs {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        image
            .save(root.join("docs/editor.png"))
            .expect("docs/ is writable");
    }
    let (w, ht) = image.dimensions();
    let frame = Frame(w, ht, image.into_raw());
    let red = count_pixels(&frame, around, red_shaded);
    // Valid again one step down: green, no red.
    h.key_press(egui::Key::ArrowDown);
    h.run_steps(3);
    let at = h
        .state()
        .screen_pos_of(&h.state().problem().start.pos_in_world)
        .unwrap();
    let around = egui::Rect::from_center_size(at, egui::vec2(160.0, 160.0));
    let frame = render(&mut h);
    let (red_after, green_after) = (
        count_pixels(&frame, around, red_shaded),
        count_pixels(&frame, around, is_green),
    );
    assert!(
        red > 100 && red_after < red / 10 && green_after > 100,
        "the start inside the box is red ({red} pixels), then green ({green_after} green, {red_after} red)"
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---- issue 30: obstacles that move on known paths ----

use quadplan_core::view::{CLEARANCE_PANEL, Layer};
use quadplan_core::{Actuators, Color, Plan, Segment};
use quadplan_viewer::canvas3d::{layer_index, rgba8};

/// The sliding door (`tests/data/door.toml`: a panel closing the wall's
/// door until t = 2 s, open by t = 3 s) opened in the app, with a plan that
/// hovers at the start for 4 s opened beside it (from a file, as a user
/// opens one); the folder holding the plan.
fn door_with_a_plan(
    mut h: Harness<'static, QuadplanApp>,
) -> (Harness<'static, QuadplanApp>, std::path::PathBuf) {
    let door = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/door.toml");
    h.state_mut().load_problem_file(&door);
    h.run_steps(3);
    assert_eq!(
        h.state().problem().scene.moving().len(),
        1,
        "the door opened"
    );
    let problem = h.state().problem().clone();
    let plan = Plan {
        segments: vec![Segment {
            start: problem.start,
            actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
            duration: 4.0,
        }],
        ..Plan::default()
    };
    let dir = std::env::temp_dir().join(format!("quadplan-ui-door-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("hover.json");
    std::fs::write(&file, plan.to_json()).unwrap();
    (h, dir)
}

/// The centre of the moving obstacles' vertices the last frame drew (in
/// the moment layer, in their purple), or `None` when none was drawn.
fn drawn_moving_centre(app: &QuadplanApp) -> Option<Vec3> {
    let purple = rgba8(Color::MOVING_OBSTACLE);
    let moment = &app.drawn_layers().layers[layer_index(Layer::Moment)];
    let points: Vec<Vec3> = moment
        .triangles
        .iter()
        .filter(|v| v.color[..3] == purple[..3])
        .map(|v| Vec3::new(v.pos[0].into(), v.pos[1].into(), v.pos[2].into()))
        .collect();
    (!points.is_empty()).then(|| points.iter().sum::<Vec3>() / points.len() as f64)
}

/// Drags the timeline's slider to `t` (an accessibility set-value, as a
/// screen reader or a drag would) and steps two frames.
fn scrub_to(h: &mut Harness<'_, QuadplanApp>, t: f64) {
    h.get_by_role_and_label(Role::Slider, "time")
        .set_value_accesskit(t);
    h.run_steps(2);
}

/// The door is drawn at t = 0 until a plan is shown, then where it is at
/// the timeline's time: scrubbing moves it with the quadrotor's clock, and
/// Play animates it. The plot view has the clearance plot.
#[test]
fn a_moving_obstacle_is_drawn_where_the_timeline_says() {
    let (mut h, dir) = door_with_a_plan(harness());
    let door = h.state().problem().scene.moving()[0].clone();
    let at = |h: &Harness<'_, QuadplanApp>| drawn_moving_centre(h.state()).expect("the door drawn");
    let close = |a: Vec3, b: Vec3| (a - b).norm() < 1e-5;
    assert!(close(at(&h), door.position_at(0.0)), "before a plan: at 0");
    h.state_mut().open_plan_file(&dir.join("hover.json"));
    h.run_steps(3);
    assert!(h.state().shown().is_some(), "{:?}", h.state().message());
    for t in [2.5, 4.0, 1.0, 3.0] {
        scrub_to(&mut h, t);
        let now = h.state().playback().time_secs;
        assert!((now - t).abs() < 1e-9, "the clock at {now}, asked {t}");
        assert!(
            close(at(&h), door.position_at(t)),
            "at {t} s: drawn {:?}, there {:?}",
            at(&h),
            door.position_at(t)
        );
    }
    assert!((at(&h).y - 1.3).abs() < 1e-5, "open at 3 s");
    scrub_to(&mut h, 0.0);
    assert!(close(at(&h), door.position_at(0.0)), "closed again at 0");
    h.get_by_label("Play plan").click();
    h.run_steps(75);
    let now = h.state().playback().time_secs;
    assert!(now > 2.0, "playing: {now}");
    assert!(
        close(at(&h), door.position_at(now)),
        "at {now} s while playing"
    );
    assert!(at(&h).y > 0.0, "it slid while the plan played");

    assert!(h.state_mut().select_view("plot"));
    h.run_steps(3);
    let panels: Vec<String> = h
        .state()
        .drawn_plots()
        .iter()
        .map(|d| d.panel.clone())
        .collect();
    assert!(panels.iter().any(|p| p == CLEARANCE_PANEL), "{panels:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Pixels of the moving obstacles' purple, shaded (and not their paths'
/// pale purple, the trajectory's magenta or the goal's blue).
fn is_purple(r: i32, g: i32, b: i32) -> bool {
    g < 110 && b > g + 40 && r > g + 20 && b > r + 10
}

/// On a renderer: the door's purple pixels move when the timeline is
/// scrubbed from 1 s (closed) to 4 s (open). Writes the two frames, and
/// the plot view after, to `CARGO_TARGET_TMPDIR/door-{closed,open,plot}.png`.
#[test]
fn a_moving_obstacle_is_seen_to_slide_when_the_timeline_is_scrubbed() {
    let Some(h) = gpu_harness() else { return };
    let (mut h, dir) = door_with_a_plan(h);
    h.state_mut().open_plan_file(&dir.join("hover.json"));
    h.run_steps(3);
    let mut seen = Vec::new();
    for (t, name) in [(1.0, "door-closed"), (4.0, "door-open")] {
        scrub_to(&mut h, t);
        let image = h.render().expect("render");
        let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.png"));
        image.save(&path).unwrap();
        let (w, ht) = image.dimensions();
        let frame = Frame(w, ht, image.into_raw());
        let n = count_pixels(&frame, view_rect(), is_purple);
        assert!(n > 200, "{name}: the door drawn purple ({n} pixels)");
        seen.push(centroid(&frame, view_rect(), is_purple).unwrap());
    }
    let moved = (seen[1] - seen[0]).length();
    assert!(moved > 20.0, "the door slid on screen: {seen:?}");
    // The plot view, its clearance plot among the state plots.
    assert!(h.state_mut().select_view("plot"));
    h.run_steps(3);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("door-plot.png");
    h.render().expect("render").save(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}
