//! The [`View`] trait: what a view shows of a problem and a plan, drawn
//! through a renderer-agnostic [`Canvas`] that front ends implement (the app
//! with wgpu and egui_plot; a test with a recorder).
//!
//! Two views are built in: [`Scene3dView`] (scene, poses, trajectory, gaps,
//! the quadrotor and the moving obstacles at the playback time) and
//! [`PlotView`] (state variables, actuators and the clearance to the
//! nearest obstacle against time).
//!
//! **Time.** The playback time is plan time (s from the plan's start), the
//! time [`MovingObstacle::position_at`] takes; without a plan's samples
//! (nothing shown yet) a view shows the moving obstacles at 0.

use crate::limits::Limited;
use crate::math::{Vec3, world_from_body};
use crate::moving::{MovingObstacle, MovingShape};
use crate::params::ParamDescriptor;
use crate::plan::{Plan, PlanSample};
use crate::problem::Problem;
use crate::quadrotor::Quadrotor;
use crate::scene::{Obstacle, ObstacleShape, box_triangles, octahedron};
use crate::state::{STATE_NAMES, State};

/// An RGBA colour, components in `0..=1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color(pub [f32; 4]);

impl Color {
    /// Obstacles: grey-blue.
    pub const OBSTACLE: Color = Color([0.55, 0.6, 0.7, 1.0]);
    /// The quadrotor model: dark orange.
    pub const QUADROTOR: Color = Color([0.95, 0.45, 0.1, 1.0]);
    /// The start pose: green.
    pub const START: Color = Color([0.2, 0.75, 0.3, 1.0]);
    /// The goal pose: blue.
    pub const GOAL: Color = Color([0.2, 0.45, 0.95, 1.0]);
    /// The trajectory: magenta, distinct from the quadrotor's orange.
    pub const TRAJECTORY: Color = Color([0.85, 0.15, 0.85, 1.0]);
    /// A start or goal the problem's validation refuses (outside the
    /// bounds, penetrating an obstacle, beyond a limit): red.
    pub const INVALID: Color = Color([0.9, 0.05, 0.05, 1.0]);
    /// Gaps between segments of a candidate: red.
    pub const GAP: Color = Color([0.95, 0.1, 0.1, 1.0]);
    /// Ground grid: light grey.
    pub const GRID: Color = Color([0.7, 0.7, 0.7, 1.0]);
    /// The collision body's edges: yellow.
    pub const COLLISION_BODY: Color = Color([1.0, 0.85, 0.1, 1.0]);
    /// Obstacles on known paths (`[[scene.moving]]`), where they are at
    /// the playback time: purple, told apart from the static obstacles'
    /// grey-blue, the goal's blue and the trajectory's magenta.
    pub const MOVING_OBSTACLE: Color = Color([0.55, 0.25, 0.75, 1.0]);
    /// A moving obstacle's path (its centre's polyline through the
    /// waypoints): pale purple, faint beside the obstacle itself.
    pub const MOVING_PATH: Color = Color([0.8, 0.7, 0.88, 1.0]);
}

/// What a part of a drawing depends on, so that a canvas can keep it between
/// frames instead of asking for it again (a scene of a million triangles
/// need not be re-emitted while a plan plays).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layer {
    /// Depends on the problem only (scene, grid, start and goal).
    Problem,
    /// Depends on the problem and the plan shown (trajectory, gaps).
    Plan,
    /// Depends on the playback time too (the quadrotor and the moving
    /// obstacles now). A drawing starts in this layer.
    Moment,
}

/// Where a view draws. Only [`Canvas::line`] is required.
pub trait Canvas {
    /// A straight line in world coordinates.
    fn line(&mut self, a: Vec3, b: Vec3, color: Color);

    /// A dashed line (default: ten dashes of [`Canvas::line`]).
    fn dashed_line(&mut self, a: Vec3, b: Vec3, color: Color) {
        for k in 0..10 {
            let t0 = f64::from(k) / 10.0;
            let t1 = t0 + 0.05;
            self.line(a + (b - a) * t0, a + (b - a) * t1, color);
        }
    }

    /// Filled triangles in world coordinates (default: their edges).
    fn triangles(&mut self, triangles: &[[[f64; 3]; 3]], color: Color) {
        for t in triangles {
            for k in 0..3 {
                self.line(Vec3::from(t[k]), Vec3::from(t[(k + 1) % 3]), color);
            }
        }
    }

    /// Points in world coordinates, `colors[i]` for `points[i]` (default:
    /// a line of zero length per point, which a canvas of thick lines
    /// shows as a dot). A 3D canvas may draw each as one pixel.
    fn points(&mut self, points: &[[f64; 3]], colors: &[Color]) {
        for (p, c) in points.iter().zip(colors) {
            let p = Vec3::from(*p);
            self.line(p, p, *c);
        }
    }

    /// A 2D series `(time, value)` in a named panel (default: ignored by
    /// 3D canvases).
    fn series(&mut self, _panel: &str, _name: &str, _points: &[[f64; 2]]) {}

    /// A vertical cursor at `time_secs` in every panel (default: ignored).
    fn cursor(&mut self, _time_secs: f64) {}

    /// Starts drawing `layer`: what follows, up to the next call, depends
    /// only on what `layer` says. Returns `false` when the canvas still
    /// holds that layer from an earlier frame; the view may then skip it
    /// (the canvas ignores what is drawn into a layer it holds). Default:
    /// `true`, every layer is drawn every time.
    fn layer(&mut self, _layer: Layer) -> bool {
        true
    }

    /// The quadrotor model at `state` (default: the lines of
    /// [`quadrotor_lines`]; a 3D canvas may draw it filled).
    fn quadrotor(&mut self, quad: &Quadrotor, state: &State, color: Color) {
        for (a, b) in quadrotor_lines(quad, state) {
            self.line(a, b, color);
        }
    }
}

/// What a view is given to draw.
#[derive(Clone, Copy)]
pub struct ViewInput<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// The plan being shown, if any.
    pub plan: Option<&'a Plan>,
    /// Samples of that plan with times from the plan's start, and each
    /// segment's simulated end state (for gaps), if computed.
    pub samples: &'a [PlanSample],
    /// Each segment's simulated end state.
    pub segment_ends: &'a [State],
    /// The playback time, s from the plan's start.
    pub time_secs: f64,
    /// How to draw the quadcopter and the trajectory.
    pub style: ViewStyle,
}

/// Display choices a view may follow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewStyle {
    /// Drawing scale of the quadcopter models: 1 is true size; larger
    /// makes a small quadcopter visible in a large scene.
    pub quad_scale: f64,
    /// Draw the collision body (the box the planners keep clear of
    /// obstacles), at true size whatever the scale.
    pub collision_body: bool,
    /// Colour the trajectory by speed (blue slow to red fast) instead of
    /// one colour.
    pub speed_colours: bool,
    /// Opacity of the obstacles, 0 to 1: below 1 they are drawn
    /// translucent (the colour's alpha), so a plan inside a bugtrap or
    /// behind a wall shows through them.
    pub obstacle_opacity: f64,
}

impl Default for ViewStyle {
    /// True size, no collision body, one colour, opaque obstacles.
    fn default() -> Self {
        Self {
            quad_scale: 1.0,
            collision_body: false,
            speed_colours: false,
            obstacle_opacity: 1.0,
        }
    }
}

/// Relative deviation from hover at which a rotor's shading saturates.
pub const ROTOR_SHADE_RANGE: f64 = 0.1;

/// The shade of a rotor commanded `d` with hover at `hover`: white at
/// hover, towards blue below and red above, full at ±[`ROTOR_SHADE_RANGE`].
pub fn rotor_color(d: f64, hover: f64) -> Color {
    let t = ((d / hover - 1.0) / ROTOR_SHADE_RANGE).clamp(-1.0, 1.0) as f32;
    // Pale at the extremes, so the rotors are told apart from the pure red
    // of the gaps.
    if t >= 0.0 {
        Color([1.0, 1.0 - 0.65 * t, 1.0 - 0.7 * t, 1.0])
    } else {
        let t = -t;
        Color([1.0 - 0.7 * t, 1.0 - 0.45 * t, 1.0, 1.0])
    }
}

/// The colour of `speed` on a scale up to `max`: blue, cyan, green,
/// yellow, red.
pub fn speed_color(speed: f64, max: f64) -> Color {
    let t = if max > 0.0 {
        (speed / max).clamp(0.0, 1.0) as f32
    } else {
        0.0
    };
    let stops = [
        [0.2, 0.3, 1.0],
        [0.1, 0.85, 0.95],
        [0.2, 0.9, 0.2],
        [1.0, 0.9, 0.1],
        [1.0, 0.15, 0.1],
    ];
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    let c: [f32; 3] = std::array::from_fn(|k| stops[i][k] * (1.0 - f) + stops[i + 1][k] * f);
    Color([c[0], c[1], c[2], 1.0])
}

/// The colour of height `z` on the scale from `low` (blue) to `high`
/// (red), through cyan, green and yellow: how point clouds and OctoMap
/// leaves are shaded, as RViz's axis colouring and octovis do.
pub fn height_color(z: f64, low: f64, high: f64) -> Color {
    speed_color(z - low, high - low)
}

/// Clouds of more balls than this are drawn as points (one per ball,
/// coloured by height) instead of solid balls: a million balls would be
/// eight million triangles, seconds a frame on a software renderer.
pub const SOLID_BALLS_AT_MOST: usize = 20_000;

/// Number of height bands a cloud's balls or a map's leaves are shaded in
/// (each band one colour, so one mesh per band).
const HEIGHT_BANDS: usize = 32;

/// One obstacle in `color` (its alpha the obstacles' opacity): a box or a
/// mesh in that colour; a cloud's balls and an OctoMap's leaves coloured
/// by height over the obstacle's own height range, a large cloud as points
/// ([`SOLID_BALLS_AT_MOST`]).
fn draw_obstacle(o: &Obstacle, color: Color, canvas: &mut dyn Canvas) {
    let b = o.bounds();
    let (low, high) = (b.min[2], b.max[2]);
    match &o.shape {
        ObstacleShape::Balls { centres, .. } if centres.len() > SOLID_BALLS_AT_MOST => {
            let colors: Vec<Color> = centres
                .iter()
                .map(|c| height_color(c[2], low, high))
                .collect();
            canvas.points(centres, &colors);
        }
        ObstacleShape::Balls {
            centres, radius, ..
        } => draw_banded(
            centres.iter().map(|c| (c[2], octahedron(c, *radius))),
            (low, high),
            color.0[3],
            canvas,
        ),
        ObstacleShape::Leaves { boxes, transform } => draw_banded(
            boxes.iter().map(|b| {
                let centre = transform.apply(std::array::from_fn(|k| 0.5 * (b.min[k] + b.max[k])));
                let tris = box_triangles(b)
                    .into_iter()
                    .map(|t| t.map(|p| transform.apply(p)))
                    .collect();
                (centre[2], tris)
            }),
            (low, high),
            color.0[3],
            canvas,
        ),
        ObstacleShape::Box(_) | ObstacleShape::Mesh { .. } => {
            canvas.triangles(&o.triangles(), color);
        }
    }
}

/// Parts (each a height and its triangles) drawn in [`HEIGHT_BANDS`]
/// colours by height between `low` and `high`, at opacity `alpha`.
fn draw_banded(
    parts: impl Iterator<Item = (f64, Vec<[[f64; 3]; 3]>)>,
    (low, high): (f64, f64),
    alpha: f32,
    canvas: &mut dyn Canvas,
) {
    let span = (high - low).max(f64::MIN_POSITIVE);
    let mut bands: Vec<Vec<[[f64; 3]; 3]>> = vec![Vec::new(); HEIGHT_BANDS];
    for (z, tris) in parts {
        let k = (((z - low) / span) * HEIGHT_BANDS as f64).floor();
        bands[(k.max(0.0) as usize).min(HEIGHT_BANDS - 1)].extend(tris);
    }
    for (k, tris) in bands.iter().enumerate() {
        if tris.is_empty() {
            continue;
        }
        let mid = low + span * (k as f64 + 0.5) / HEIGHT_BANDS as f64;
        let mut c = height_color(mid, low, high);
        c.0[3] = alpha;
        canvas.triangles(tris, c);
    }
}

/// `quad` with its drawn dimensions multiplied by `scale` (for display).
pub fn scaled_for_display(quad: &Quadrotor, scale: f64) -> Quadrotor {
    Quadrotor {
        arm_length: quad.arm_length * scale,
        height: quad.height * scale,
        center_radius: quad.center_radius * scale,
        ..*quad
    }
}

/// The collision body at `state` ([`Quadrotor::collision_shape`]), true
/// size, as lines: a box's twelve edges, or a sphere's three great circles
/// (in the body's xy, xz and yz planes).
pub fn collision_body_lines(quad: &Quadrotor, state: &State) -> Vec<(Vec3, Vec3)> {
    let r = world_from_body(&state.rotation);
    match quad.collision_shape() {
        crate::quadrotor::CollisionShape::Box(sides) => {
            let h = Vec3::from(sides) / 2.0;
            let corner = |i: usize| {
                let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
                state.pos_in_world + r * Vec3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
            };
            let mut out = Vec::with_capacity(12);
            for i in 0..8 {
                for bit in [1, 2, 4] {
                    if i & bit == 0 {
                        out.push((corner(i), corner(i | bit)));
                    }
                }
            }
            out
        }
        crate::quadrotor::CollisionShape::Sphere(radius) => {
            let n = 32;
            let mut out = Vec::with_capacity(3 * n);
            for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                let p = |j: usize| {
                    let t = j as f64 / n as f64 * std::f64::consts::TAU;
                    let mut v = Vec3::zeros();
                    v[a] = radius * t.cos();
                    v[b] = radius * t.sin();
                    state.pos_in_world + r * v
                };
                out.extend((0..n).map(|j| (p(j), p(j + 1))));
            }
            out
        }
    }
}

/// Flat discs over the four rotors of `quad` (drawn at `scale`) at
/// `state`, each shaded by its actuator value ([`rotor_color`]).
fn shaded_rotors(
    canvas: &mut dyn Canvas,
    quad: &Quadrotor,
    scale: f64,
    state: &State,
    actuators: &[f64; 4],
) {
    let shown = scaled_for_display(quad, scale);
    let l = shown.arm_length;
    let r = world_from_body(&state.rotation);
    let hover = quad.hover_actuator();
    let hubs = [Vec3::x(), -Vec3::y(), -Vec3::x(), Vec3::y()];
    let n = 16;
    for (k, dir) in hubs.iter().enumerate() {
        let centre = dir * l + Vec3::z() * (0.15 * l);
        let p = |j: usize| {
            let a = j as f64 / n as f64 * std::f64::consts::TAU;
            centre + Vec3::new(a.cos(), a.sin(), 0.0) * (0.42 * l)
        };
        let w = |b: Vec3| -> [f64; 3] { (state.pos_in_world + r * b).into() };
        let tris: Vec<[[f64; 3]; 3]> = (0..n)
            .map(|j| [w(centre), w(p(j)), w(p((j + 1) % n))])
            .collect();
        canvas.triangles(&tris, rotor_color(actuators[k], hover));
    }
}

/// A view module. Object-safe.
pub trait View: Send + Sync {
    /// Registry name.
    fn name(&self) -> &str;
    /// A paragraph for the "?" button.
    fn description(&self) -> &str;
    /// Its parameters.
    fn parameters(&self) -> Vec<ParamDescriptor> {
        Vec::new()
    }
    /// Draws `input` on `canvas`.
    fn draw(&self, input: &ViewInput<'_>, canvas: &mut dyn Canvas);
}

/// The sample at or just before `time_secs` (the last one after the end).
pub fn sample_at(samples: &[PlanSample], time_secs: f64) -> Option<&PlanSample> {
    let i = samples.partition_point(|s| s.time_secs <= time_secs);
    samples.get(i.saturating_sub(1))
}

/// Lines of a quadrotor model at `state`: four arms, a ring per rotor, and a
/// mark on the front arm.
pub fn quadrotor_lines(quad: &Quadrotor, state: &State) -> Vec<(Vec3, Vec3)> {
    let r = world_from_body(&state.rotation);
    let c = state.pos_in_world;
    let l = quad.arm_length;
    let to_world = |b: Vec3| c + r * b;
    let mut lines = Vec::new();
    let rotors = [Vec3::x(), -Vec3::y(), -Vec3::x(), Vec3::y()];
    for dir in rotors {
        let hub = dir * l;
        lines.push((c, to_world(hub)));
        let ring = 0.45 * l;
        let n = 12;
        for k in 0..n {
            let a0 = f64::from(k) / f64::from(n) * std::f64::consts::TAU;
            let a1 = f64::from(k + 1) / f64::from(n) * std::f64::consts::TAU;
            let p = |a: f64| to_world(hub + Vec3::new(a.cos(), a.sin(), 0.0) * ring);
            lines.push((p(a0), p(a1)));
        }
    }
    // Front mark: a small upright tick on rotor 1, and the thrust axis.
    lines.push((
        to_world(Vec3::x() * l),
        to_world(Vec3::new(l, 0.0, 0.5 * l)),
    ));
    lines.push((c, to_world(Vec3::new(0.0, 0.0, 0.5 * l))));
    lines
}

/// The 3D view: obstacles, a ground grid and axes, start and goal poses,
/// the trajectory, red dashed gaps between segments, and the quadrotor and
/// the moving obstacles at the playback time ([`moving_time`]), each moving
/// obstacle's path a faint polyline.
#[derive(Clone, Copy, Debug, Default)]
pub struct Scene3dView;

impl View for Scene3dView {
    fn name(&self) -> &str {
        "scene-3d"
    }

    fn description(&self) -> &str {
        "The scene in 3D: obstacles (those on known paths purple, where they are at the playback time, their paths faint), start (green) and goal (blue) poses (red where the problem's validation refuses them), the plan's trajectory (magenta, or coloured by speed), gaps between its segments (red dashes) and the quadrotor (orange, drawn at the chosen scale) at the playback time, its rotors shaded by their actuator values (white at hover, blue below, red above), and the collision body (yellow) on request."
    }

    fn draw(&self, input: &ViewInput<'_>, canvas: &mut dyn Canvas) {
        let p = input.problem;
        let style = input.style;
        let shown = scaled_for_display(&p.quadrotor, style.quad_scale);
        if canvas.layer(Layer::Problem) {
            draw_problem(p, &style, canvas);
        }
        if canvas.layer(Layer::Plan) {
            let max_speed = input
                .samples
                .iter()
                .map(|s| s.state.vel_in_body.norm())
                .fold(0.0, f64::max);
            for w in input.samples.windows(2) {
                if w[0].segment == w[1].segment {
                    let color = if style.speed_colours {
                        let v =
                            0.5 * (w[0].state.vel_in_body.norm() + w[1].state.vel_in_body.norm());
                        speed_color(v, max_speed)
                    } else {
                        Color::TRAJECTORY
                    };
                    canvas.line(w[0].state.pos_in_world, w[1].state.pos_in_world, color);
                }
            }
            if let Some(plan) = input.plan {
                for (a, b) in gaps(p, plan, input.segment_ends) {
                    canvas.dashed_line(a, b, Color::GAP);
                }
            }
        }
        canvas.layer(Layer::Moment);
        draw_moving(p.scene.moving(), moving_time(input), &style, canvas);
        if let Some(s) = sample_at(input.samples, input.time_secs) {
            canvas.quadrotor(&shown, &s.state, Color::QUADROTOR);
            shaded_rotors(
                canvas,
                &p.quadrotor,
                style.quad_scale,
                &s.state,
                &s.actuators.0,
            );
            if style.collision_body {
                for (a, b) in collision_body_lines(&p.quadrotor, &s.state) {
                    canvas.line(a, b, Color::COLLISION_BODY);
                }
            }
        }
    }
}

/// The plan time at which a view shows the moving obstacles: the playback
/// time while a plan's samples are shown (clamped to the samples' span, as
/// the quadrotor is), 0 (the plan's start) without any.
pub fn moving_time(input: &ViewInput<'_>) -> f64 {
    match (input.samples.first(), input.samples.last()) {
        (Some(first), Some(last)) if input.time_secs.is_finite() => input
            .time_secs
            .clamp(first.time_secs.min(0.0), last.time_secs.max(0.0)),
        _ => 0.0,
    }
}

/// Rings (pole to pole) and segments (around) of a drawn sphere.
const SPHERE_RINGS: usize = 12;
const SPHERE_SEGMENTS: usize = 24;

/// The triangles of a sphere of `radius` at `centre` (a UV sphere of
/// [`SPHERE_RINGS`] × [`SPHERE_SEGMENTS`], every vertex on the sphere).
fn sphere_triangles(centre: Vec3, radius: f64) -> Vec<[[f64; 3]; 3]> {
    let p = |i: usize, j: usize| -> [f64; 3] {
        let theta = std::f64::consts::PI * i as f64 / SPHERE_RINGS as f64;
        let phi = std::f64::consts::TAU * j as f64 / SPHERE_SEGMENTS as f64;
        let v = centre
            + Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ) * radius;
        v.into()
    };
    let mut out = Vec::with_capacity(2 * SPHERE_RINGS * SPHERE_SEGMENTS);
    for i in 0..SPHERE_RINGS {
        for j in 0..SPHERE_SEGMENTS {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if i > 0 {
                out.push([a, b, d]);
            }
            if i + 1 < SPHERE_RINGS {
                out.push([b, c, d]);
            }
        }
    }
    out
}

/// The triangles of moving obstacle `o` where it is at plan time `t`: its
/// box ([`MovingObstacle::bounds_at`]) or its sphere around
/// [`MovingObstacle::position_at`].
pub fn moving_triangles(o: &MovingObstacle, t: f64) -> Vec<[[f64; 3]; 3]> {
    match o.shape {
        MovingShape::Box { .. } => box_triangles(&o.bounds_at(t)),
        MovingShape::Sphere { radius } => sphere_triangles(o.position_at(t), radius),
    }
}

/// The path of `o`'s centre: the polyline through its waypoints (a loop's
/// or a reverse's repetitions run along the same one).
pub fn moving_path_lines(o: &MovingObstacle) -> Vec<(Vec3, Vec3)> {
    o.path
        .windows(2)
        .map(|w| (Vec3::from(w[0].position), Vec3::from(w[1].position)))
        .collect()
}

/// Each moving obstacle where it is at plan time `t`, in
/// [`Color::MOVING_OBSTACLE`] at the obstacles' opacity.
fn draw_moving(moving: &[MovingObstacle], t: f64, style: &ViewStyle, canvas: &mut dyn Canvas) {
    let mut color = Color::MOVING_OBSTACLE;
    color.0[3] = style.obstacle_opacity.clamp(0.0, 1.0) as f32;
    for o in moving {
        canvas.triangles(&moving_triangles(o, t), color);
    }
}

/// Ground grid (1 m spacing, at the bounds' floor), axes at the origin,
/// obstacles (a moving one's path as a faint polyline), and the start and
/// goal poses.
fn draw_problem(p: &Problem, style: &ViewStyle, canvas: &mut dyn Canvas) {
    let b = &p.bounds;
    let z = b.min[2];
    let (x0, x1) = (b.min[0].floor(), b.max[0].ceil());
    let (y0, y1) = (b.min[1].floor(), b.max[1].ceil());
    let mut x = x0;
    while x <= x1 {
        canvas.line(Vec3::new(x, y0, z), Vec3::new(x, y1, z), Color::GRID);
        x += 1.0;
    }
    let mut y = y0;
    while y <= y1 {
        canvas.line(Vec3::new(x0, y, z), Vec3::new(x1, y, z), Color::GRID);
        y += 1.0;
    }
    let axes = [
        (Vec3::x(), Color([0.9, 0.1, 0.1, 1.0])),
        (Vec3::y(), Color([0.1, 0.8, 0.1, 1.0])),
        (Vec3::z(), Color([0.1, 0.2, 0.9, 1.0])),
    ];
    for (axis, color) in axes {
        canvas.line(Vec3::new(0.0, 0.0, z), Vec3::new(0.0, 0.0, z) + axis, color);
    }
    let mut obstacle = Color::OBSTACLE;
    obstacle.0[3] = style.obstacle_opacity.clamp(0.0, 1.0) as f32;
    for o in p.scene.obstacles() {
        draw_obstacle(o, obstacle, canvas);
    }
    for o in p.scene.moving() {
        for (a, b) in moving_path_lines(o) {
            canvas.line(a, b, Color::MOVING_PATH);
        }
    }
    let shown = scaled_for_display(&p.quadrotor, style.quad_scale);
    let valid_or_red = |errors: Vec<String>, color| {
        if errors.is_empty() {
            color
        } else {
            Color::INVALID
        }
    };
    canvas.quadrotor(
        &shown,
        &p.start,
        valid_or_red(p.start_errors(), Color::START),
    );
    canvas.quadrotor(&shown, &p.goal, valid_or_red(p.goal_errors(), Color::GOAL));
    if style.collision_body {
        for state in [&p.start, &p.goal] {
            for (a, b) in collision_body_lines(&p.quadrotor, state) {
                canvas.line(a, b, Color::COLLISION_BODY);
            }
        }
    }
}

/// The gaps of a candidate, as position pairs: problem start to the first
/// segment's start, each segment's simulated end to the next start, the
/// last end to the goal; only those longer than 1 mm.
pub fn gaps(p: &Problem, plan: &Plan, segment_ends: &[State]) -> Vec<(Vec3, Vec3)> {
    let mut gaps = Vec::new();
    if let Some(first) = plan.segments.first() {
        gaps.push((p.start.pos_in_world, first.start.pos_in_world));
    }
    for (end, next) in segment_ends.iter().zip(plan.segments.iter().skip(1)) {
        gaps.push((end.pos_in_world, next.start.pos_in_world));
    }
    if let (Some(end), true) = (
        segment_ends.last(),
        segment_ends.len() == plan.segments.len(),
    ) {
        gaps.push((end.pos_in_world, p.goal.pos_in_world));
    }
    gaps.retain(|(a, b)| (a - b).norm() > 1e-3);
    gaps
}

/// The plot view: the 12 state variables, the 4 actuators and the
/// clearance to the nearest obstacle ([`clearance_series`]) against time,
/// with the playback cursor.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlotView;

impl View for PlotView {
    fn name(&self) -> &str {
        "plot"
    }

    fn description(&self) -> &str {
        "Plots of the plan being played: position, attitude, body velocity, body rates, the four actuators and the clearance to the nearest obstacle (moving ones where they are at each time; up to 5 m) against time, with the playback cursor."
    }

    fn draw(&self, input: &ViewInput<'_>, canvas: &mut dyn Canvas) {
        const PANELS: [&str; 4] = [
            "position (m)",
            "attitude (rad)",
            "body velocity (m/s)",
            "body rate (rad/s)",
        ];
        if canvas.layer(Layer::Plan) {
            for (i, name) in STATE_NAMES.iter().enumerate() {
                let points: Vec<[f64; 2]> = input
                    .samples
                    .iter()
                    .map(|s| [s.time_secs, s.state.to_array()[i]])
                    .collect();
                canvas.series(PANELS[i / 3], name, &points);
            }
            for k in 0..4 {
                let points: Vec<[f64; 2]> = input
                    .samples
                    .iter()
                    .map(|s| [s.time_secs, s.actuators.0[k]])
                    .collect();
                canvas.series("actuators", &format!("d{}", k + 1), &points);
            }
            draw_limits(input, canvas);
            draw_clearance(input, canvas);
        }
        canvas.layer(Layer::Moment);
        canvas.cursor(input.time_secs);
    }
}

/// The plot view's panel of the clearance against time.
pub const CLEARANCE_PANEL: &str = "clearance (m)";

/// The clearance series' name in [`CLEARANCE_PANEL`].
pub const CLEARANCE_SERIES: &str = "nearest obstacle";

/// Clearances beyond this are plotted as this, m: the plot is about
/// coming close, and a far cap would make each query look at every
/// obstacle of a large map.
pub const CLEARANCE_CAP: f64 = 5.0;

/// The clearance of each sample, `(time, m)`: the signed distance from the
/// collision body to the nearest obstacle, static or moving, each moving
/// one where it is at the sample's time ([`Scene::clearance_at`](crate::Scene::clearance_at),
/// negative where they overlap), at most [`CLEARANCE_CAP`]; a sample with
/// a coordinate that is not finite is left out. Empty for a scene without
/// obstacles.
pub fn clearance_series(problem: &Problem, samples: &[PlanSample]) -> Vec<[f64; 2]> {
    let scene = &problem.scene;
    if scene.obstacles().is_empty() && scene.moving().is_empty() {
        return Vec::new();
    }
    samples
        .iter()
        .filter(|s| s.time_secs.is_finite() && s.state.to_array().iter().all(|v| v.is_finite()))
        .map(|s| {
            let c = scene
                .clearance_at(
                    &problem.quadrotor,
                    &s.state,
                    0.0,
                    CLEARANCE_CAP,
                    s.time_secs,
                )
                .map_or(CLEARANCE_CAP, |c| c.distance.min(CLEARANCE_CAP));
            [s.time_secs, c]
        })
        .collect()
}

/// The clearance against time in a panel of its own, when the scene has
/// obstacles.
fn draw_clearance(input: &ViewInput<'_>, canvas: &mut dyn Canvas) {
    let points = clearance_series(input.problem, input.samples);
    if !points.is_empty() {
        canvas.series(CLEARANCE_PANEL, CLEARANCE_SERIES, &points);
    }
}

/// The panel a limited quantity is plotted in, and its series' name.
fn limit_panel(q: Limited) -> (&'static str, &'static str) {
    match q {
        Limited::VelocityX => ("world velocity (m/s)", "vx"),
        Limited::VelocityY => ("world velocity (m/s)", "vy"),
        Limited::VelocityZ => ("world velocity (m/s)", "vz"),
        Limited::Speed => ("speed (m/s)", "speed"),
        Limited::RollRate => ("body rate (rad/s)", "p"),
        Limited::PitchRate => ("body rate (rad/s)", "q"),
        Limited::YawRate => ("body rate (rad/s)", "r"),
        Limited::Tilt => ("tilt (rad)", "tilt"),
        Limited::DiagonalRatePlus => ("body rate (rad/s)", "(p+q)/sqrt2"),
        Limited::DiagonalRateMinus => ("body rate (rad/s)", "(p-q)/sqrt2"),
    }
}

/// How the plot view names a limit's line: `"{quantity} limit"`, and
/// `"-{quantity} limit"` for the negative side of a signed quantity (the
/// app draws each pair as one band).
pub const LIMIT_SUFFIX: &str = " limit";

/// For a problem with limits: the limited quantities that are not state
/// variables (world velocity, speed, tilt) as series of their own, and
/// each limit as a horizontal line (both signs for a signed quantity) on
/// the plot of the quantity it bounds.
fn draw_limits(input: &ViewInput<'_>, canvas: &mut dyn Canvas) {
    let limits = &input.problem.limits;
    if limits.is_empty() || input.samples.is_empty() {
        return;
    }
    let (t0, t1) = (
        input.samples[0].time_secs,
        input.samples[input.samples.len() - 1].time_secs,
    );
    let active: Vec<(Limited, f64)> = limits.active().collect();
    type Quantity = fn(&State) -> f64;
    let derived: [(Limited, Quantity); 7] = [
        (Limited::VelocityX, |s| crate::limits::world_velocity(s).x),
        (Limited::VelocityY, |s| crate::limits::world_velocity(s).y),
        (Limited::VelocityZ, |s| crate::limits::world_velocity(s).z),
        (Limited::Speed, |s| Limited::Speed.value(s)),
        (Limited::Tilt, |s| Limited::Tilt.value(s)),
        (Limited::DiagonalRatePlus, |s| {
            crate::limits::diagonal_rate(Limited::DiagonalRatePlus, s)
        }),
        (Limited::DiagonalRateMinus, |s| {
            crate::limits::diagonal_rate(Limited::DiagonalRateMinus, s)
        }),
    ];
    for (q, f) in derived {
        if active.iter().any(|(a, _)| *a == q) {
            let (panel, name) = limit_panel(q);
            let points: Vec<[f64; 2]> = input
                .samples
                .iter()
                .map(|s| [s.time_secs, f(&s.state)])
                .collect();
            canvas.series(panel, name, &points);
        }
    }
    for (q, limit) in active {
        let (panel, name) = limit_panel(q);
        let signed = !matches!(q, Limited::Speed | Limited::Tilt);
        let mut line = |v: f64, label: String| canvas.series(panel, &label, &[[t0, v], [t1, v]]);
        line(limit, format!("{name}{LIMIT_SUFFIX}"));
        if signed {
            line(-limit, format!("-{name}{LIMIT_SUFFIX}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Bounds;

    /// A canvas that keeps the series it is given.
    #[derive(Default)]
    struct Series(Vec<(String, String, Vec<[f64; 2]>)>);

    impl Canvas for Series {
        fn line(&mut self, _: Vec3, _: Vec3, _: Color) {}
        fn series(&mut self, panel: &str, name: &str, points: &[[f64; 2]]) {
            self.0.push((panel.into(), name.into(), points.to_vec()));
        }
    }

    /// A canvas that keeps the colour of each quadrotor it is given.
    #[derive(Default)]
    struct Quads(Vec<Color>);

    impl Canvas for Quads {
        fn line(&mut self, _: Vec3, _: Vec3, _: Color) {}
        fn quadrotor(&mut self, _: &Quadrotor, _: &State, color: Color) {
            self.0.push(color);
        }
    }

    #[test]
    fn a_start_or_goal_the_validation_refuses_is_drawn_red() {
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [3.0, 0.0, 1.0]\n\
                    [scene]\nboxes = [ { min = [1.0, -1.0, 0.0], max = [2.0, 1.0, 2.0] } ]\n";
        let mut problem =
            crate::Problem::from_toml_str(text, std::path::Path::new("p.toml")).unwrap();
        let colours = |p: &crate::Problem| {
            let input = ViewInput {
                problem: p,
                plan: None,
                samples: &[],
                segment_ends: &[],
                time_secs: 0.0,
                style: ViewStyle::default(),
            };
            let mut quads = Quads::default();
            Scene3dView.draw(&input, &mut quads);
            quads.0
        };
        assert_eq!(colours(&problem), vec![Color::START, Color::GOAL]);
        problem.start.pos_in_world.x = 1.5;
        assert_eq!(colours(&problem), vec![Color::INVALID, Color::GOAL]);
        problem.goal.pos_in_world.z = 50.0;
        assert_eq!(colours(&problem), vec![Color::INVALID, Color::INVALID]);
    }

    #[test]
    fn the_plot_view_draws_each_limit_on_the_plot_of_its_quantity() {
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n\
                    [limits]\nangular_velocity = [3.0, 3.0, 2.0]\ntilt = 0.5\n";
        let problem = crate::Problem::from_toml_str(text, std::path::Path::new("l.toml")).unwrap();
        let sample = |t: f64, roll: f64| PlanSample {
            time_secs: t,
            state: State::from_array([0.0, 0.0, 1.0, roll, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
            actuators: crate::Actuators([1.0; 4]),
            segment: 0,
        };
        let samples = [sample(0.0, 0.0), sample(2.0, 0.3)];
        let input = ViewInput {
            problem: &problem,
            plan: None,
            samples: &samples,
            segment_ends: &[],
            time_secs: 0.0,
            style: ViewStyle::default(),
        };
        let mut canvas = Series::default();
        PlotView.draw(&input, &mut canvas);
        let find = |panel: &str, name: &str| {
            canvas
                .0
                .iter()
                .find(|(p, n, _)| p == panel && n == name)
                .map(|(_, _, pts)| pts.clone())
        };
        assert_eq!(
            find("body rate (rad/s)", "r limit"),
            Some(vec![[0.0, 2.0], [2.0, 2.0]])
        );
        assert_eq!(
            find("body rate (rad/s)", "-p limit"),
            Some(vec![[0.0, -3.0], [2.0, -3.0]])
        );
        assert_eq!(
            find("tilt (rad)", "tilt limit"),
            Some(vec![[0.0, 0.5], [2.0, 0.5]])
        );
        let tilt = find("tilt (rad)", "tilt").expect("the tilt is plotted");
        assert!((tilt[1][1] - 0.3).abs() < 1e-12);
        assert!(find("world velocity (m/s)", "vx").is_none(), "not limited");
    }

    /// A canvas that keeps the triangles' and the points' colours.
    #[derive(Default)]
    struct Shades {
        /// (lowest vertex z, colour) per `triangles` call.
        meshes: Vec<(f64, Color)>,
        /// (z, colour) per point.
        points: Vec<(f64, Color)>,
    }

    impl Canvas for Shades {
        fn line(&mut self, _: Vec3, _: Vec3, _: Color) {}
        fn triangles(&mut self, triangles: &[[[f64; 3]; 3]], color: Color) {
            let z = triangles
                .iter()
                .flatten()
                .map(|p| p[2])
                .fold(f64::INFINITY, f64::min);
            self.meshes.push((z, color));
        }
        fn points(&mut self, points: &[[f64; 3]], colors: &[Color]) {
            assert_eq!(points.len(), colors.len());
            self.points
                .extend(points.iter().zip(colors).map(|(p, c)| (p[2], *c)));
        }
    }

    fn blue_low_red_high(shades: &[(f64, Color)]) {
        let low = shades.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap().1;
        let high = shades.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap().1;
        assert!(
            low.0[2] > 0.9 && low.0[0] < 0.3,
            "the lowest is blue: {low:?}"
        );
        assert!(
            high.0[0] > 0.9 && high.0[2] < 0.2,
            "the highest is red: {high:?}"
        );
    }

    #[test]
    fn clouds_and_leaves_are_coloured_by_height_and_large_clouds_drawn_as_points() {
        let column = |n: usize| -> Vec<[f64; 3]> {
            (0..n)
                .map(|i| [(i % 7) as f64 * 0.1, 0.0, 3.0 * i as f64 / n as f64])
                .collect()
        };
        let mut small = Shades::default();
        let cloud = Obstacle::new_balls("small", column(500), 0.05, 0).unwrap();
        draw_obstacle(&cloud, Color::OBSTACLE, &mut small);
        assert!(small.points.is_empty(), "a small cloud is drawn solid");
        assert!(small.meshes.len() > 10, "in bands: {}", small.meshes.len());
        blue_low_red_high(&small.meshes);

        let mut large = Shades::default();
        let n = SOLID_BALLS_AT_MOST + 1;
        let cloud = Obstacle::new_balls("large", column(n), 0.01, 0).unwrap();
        draw_obstacle(&cloud, Color::OBSTACLE, &mut large);
        assert!(large.meshes.is_empty(), "a large cloud is not drawn solid");
        assert_eq!(large.points.len(), n, "one point per ball");
        blue_low_red_high(&large.points);

        let boxes: Vec<Bounds> = (0..8)
            .map(|k| Bounds {
                min: [0.0, 0.0, f64::from(k)],
                max: [1.0, 1.0, f64::from(k + 1)],
            })
            .collect();
        let lifted = crate::scene::Transform {
            translation: [0.0, 0.0, 10.0],
            ..Default::default()
        };
        let leaves = Obstacle::new_leaves("map.bt", boxes, lifted).unwrap();
        let mut shades = Shades::default();
        draw_obstacle(&leaves, Color::OBSTACLE, &mut shades);
        assert_eq!(shades.meshes.len(), 8, "one band per leaf here");
        assert!(
            shades.meshes.iter().all(|(z, _)| *z >= 10.0),
            "leaves drawn where the transform puts them"
        );
        blue_low_red_high(&shades.meshes);

        let mut opaque = Shades::default();
        let boxed = Obstacle::new_box(
            "boxes[0]",
            Bounds {
                min: [0.0; 3],
                max: [1.0; 3],
            },
        )
        .unwrap();
        draw_obstacle(&boxed, Color::OBSTACLE, &mut opaque);
        assert_eq!(
            opaque.meshes,
            vec![(0.0, Color::OBSTACLE)],
            "a box keeps its colour"
        );
    }

    /// A sphere of radius 0.3 passing the hovering quadrotor 1 m to its
    /// side at t = 2 s (x from -3 to 3 between t = 0 and 4), and samples
    /// of that hover every 0.1 s for 4 s.
    fn passing_sphere() -> (crate::Problem, Vec<PlanSample>) {
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [0.0, 0.0, 1.0]\n\
                    [[scene.moving]]\nsphere = 0.3\nrepeat = \"reverse\"\n\
                    path = [ { t = 0.0, position = [-3.0, 1.0, 1.0] }, { t = 4.0, position = [3.0, 1.0, 1.0] } ]\n";
        let problem = crate::Problem::from_toml_str(text, std::path::Path::new("m.toml")).unwrap();
        let samples = (0..=40)
            .map(|k| PlanSample {
                time_secs: f64::from(k) * 0.1,
                state: problem.start,
                actuators: crate::Actuators([1.0; 4]),
                segment: 0,
            })
            .collect();
        (problem, samples)
    }

    fn input<'a>(problem: &'a crate::Problem, samples: &'a [PlanSample], t: f64) -> ViewInput<'a> {
        ViewInput {
            problem,
            plan: None,
            samples,
            segment_ends: &[],
            time_secs: t,
            style: ViewStyle::default(),
        }
    }

    #[test]
    fn the_plot_clearance_dips_where_the_moving_obstacle_passes() {
        let (problem, samples) = passing_sphere();
        let mut canvas = Series::default();
        PlotView.draw(&input(&problem, &samples, 0.0), &mut canvas);
        let series: Vec<_> = canvas
            .0
            .iter()
            .filter(|(panel, _, _)| panel == CLEARANCE_PANEL)
            .collect();
        assert_eq!(series.len(), 1, "one clearance series");
        let (_, name, points) = series[0];
        assert_eq!(name, CLEARANCE_SERIES);
        assert_eq!(points.len(), samples.len());
        let lowest = points.iter().min_by(|a, b| a[1].total_cmp(&b[1])).unwrap();
        // Lowest while the ball passes the body's side (x within ±l of 0,
        // t within 2 ± l/1.5 s), and at t = 2 s.
        let l = problem.quadrotor.arm_length;
        assert!(
            (lowest[0] - 2.0).abs() <= l / 1.5 + 1e-9,
            "lowest when it passes: {lowest:?}"
        );
        assert_eq!(points[20][1], lowest[1]);
        // The body's side (y = l) to the sphere's surface (y = 1 - 0.3).
        assert!((lowest[1] - (0.7 - l)).abs() < 1e-6, "{lowest:?}");
        // At the start it is 3 m along x (2.85 from the body's face).
        let far = (2.85f64.hypot(1.0 - l) - 0.3).min(CLEARANCE_CAP);
        assert!(
            (points[0][1] - far).abs() < 1e-6,
            "{:?} vs {far}",
            points[0]
        );
        assert!(
            (points[40][1] - far).abs() < 1e-6,
            "as far at the other end"
        );
        assert!(points[10][1] < points[0][1] && points[10][1] > lowest[1]);

        // A static scene gets the series too; an empty one none.
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n\
                    [scene]\nboxes = [ { min = [0.0, 0.5, 0.0], max = [1.0, 1.0, 2.0] } ]\n";
        let boxed = crate::Problem::from_toml_str(text, std::path::Path::new("b.toml")).unwrap();
        let points = clearance_series(&boxed, &samples);
        assert!(
            points.iter().all(|p| (p[1] - (0.5 - l)).abs() < 1e-6),
            "{points:?}"
        );
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n";
        let empty = crate::Problem::from_toml_str(text, std::path::Path::new("e.toml")).unwrap();
        let mut canvas = Series::default();
        PlotView.draw(&input(&empty, &samples, 0.0), &mut canvas);
        assert!(
            canvas
                .0
                .iter()
                .all(|(panel, _, _)| panel != CLEARANCE_PANEL)
        );
        let mut wild = samples.clone();
        wild[3].state.pos_in_world.x = f64::NAN;
        assert_eq!(clearance_series(&boxed, &wild).len(), samples.len() - 1);
    }

    /// Triangles in world coordinates.
    type Triangles = Vec<[[f64; 3]; 3]>;

    /// A canvas that keeps, per layer, the triangles' and the lines'
    /// colours and points.
    #[derive(Default)]
    struct Layers {
        current: Option<Layer>,
        triangles: Vec<(Layer, Color, Triangles)>,
        lines: Vec<(Layer, Color, Vec3, Vec3)>,
    }

    impl Canvas for Layers {
        fn line(&mut self, a: Vec3, b: Vec3, color: Color) {
            let layer = self.current.unwrap_or(Layer::Moment);
            self.lines.push((layer, color, a, b));
        }
        fn triangles(&mut self, triangles: &[[[f64; 3]; 3]], color: Color) {
            let layer = self.current.unwrap_or(Layer::Moment);
            self.triangles.push((layer, color, triangles.to_vec()));
        }
        fn layer(&mut self, layer: Layer) -> bool {
            self.current = Some(layer);
            true
        }
    }

    /// The centre of the vertices of the moving obstacles drawn, and in
    /// which layers they were.
    fn moving_drawn(input: &ViewInput<'_>) -> (Vec3, Vec<Layer>, Layers) {
        let mut canvas = Layers::default();
        Scene3dView.draw(input, &mut canvas);
        let drawn: Vec<_> = canvas
            .triangles
            .iter()
            .filter(|(_, c, _)| c.0[..3] == Color::MOVING_OBSTACLE.0[..3])
            .collect();
        let points: Vec<Vec3> = drawn
            .iter()
            .flat_map(|(_, _, t)| t.iter().flatten().map(|p| Vec3::from(*p)))
            .collect();
        let centre = points.iter().sum::<Vec3>() / points.len().max(1) as f64;
        let layers = drawn.iter().map(|(l, _, _)| *l).collect();
        (centre, layers, canvas)
    }

    #[test]
    fn the_3d_view_draws_a_moving_obstacle_where_it_is_at_the_playback_time() {
        let (problem, samples) = passing_sphere();
        let o = &problem.scene.moving()[0];
        for t in [0.0, 1.0, 2.5, 4.0] {
            let (centre, layers, _) = moving_drawn(&input(&problem, &samples, t));
            assert_eq!(
                layers,
                vec![Layer::Moment],
                "drawn once, in the moment layer"
            );
            assert!(
                (centre - o.position_at(t)).norm() < 1e-9,
                "at {t} s: {centre:?} vs {:?}",
                o.position_at(t)
            );
        }
        // Without a plan's samples it stands where it is at 0.
        let (centre, _, canvas) = moving_drawn(&input(&problem, &[], 3.0));
        assert!((centre - o.position_at(0.0)).norm() < 1e-9, "{centre:?}");
        // Its path, faint, with the problem.
        let path: Vec<_> = canvas
            .lines
            .iter()
            .filter(|(_, c, _, _)| *c == Color::MOVING_PATH)
            .collect();
        assert_eq!(path.len(), 1);
        assert_eq!(path[0].0, Layer::Problem);
        assert_eq!(
            (path[0].2, path[0].3),
            (Vec3::new(-3.0, 1.0, 1.0), Vec3::new(3.0, 1.0, 1.0))
        );
        // Every vertex of the sphere on it; a box's corners are its bounds.
        for tri in moving_triangles(o, 1.0) {
            for p in tri {
                let r = (Vec3::from(p) - o.position_at(1.0)).norm();
                assert!((r - 0.3).abs() < 1e-12, "{r}");
            }
        }
        let mut boxed = o.clone();
        boxed.shape = MovingShape::Box {
            size: [0.4, 0.6, 2.0],
        };
        let b = boxed.bounds_at(1.0);
        let tris = moving_triangles(&boxed, 1.0);
        assert_eq!(tris.len(), 12);
        assert!(
            tris.iter()
                .flatten()
                .all(|p| (0..3).all(|k| p[k] == b.min[k] || p[k] == b.max[k]))
        );
    }

    #[test]
    fn the_collision_body_drawn_is_the_problems_shape() {
        let state = State::at_rest(Vec3::new(1.0, 2.0, 3.0));
        let boxed = collision_body_lines(&Quadrotor::default(), &state);
        assert_eq!(boxed.len(), 12);
        let ball = Quadrotor {
            collision: Some(crate::quadrotor::CollisionShape::Sphere(0.25)),
            ..Quadrotor::default()
        };
        let lines = collision_body_lines(&ball, &state);
        assert_eq!(lines.len(), 96);
        for (a, b) in lines {
            assert!(((a - state.pos_in_world).norm() - 0.25).abs() < 1e-12);
            assert!(((b - state.pos_in_world).norm() - 0.25).abs() < 1e-12);
        }
    }
}
