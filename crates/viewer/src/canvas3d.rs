//! [`GeometryCanvas`]: the [`Canvas`] of the app. It collects what a
//! [`View`](quadplan_core::View) emits into per-[`Layer`] geometry (vertex
//! data ready for the GPU, and 2D series for plots), and keeps a layer
//! between frames while what it depends on is unchanged.

use bytemuck::{Pod, Zeroable};
use quadplan_core::math::{Vec3, world_from_body};
use quadplan_core::view::Layer;
use quadplan_core::{Canvas, Color, Quadrotor, State};
use std::collections::HashMap;
use std::sync::Arc;

/// Line width of the problem layer (grid, axes), points.
const PROBLEM_LINE_WIDTH: f32 = 1.2;
/// Line width of the plan and moment layers (trajectory, gaps), points.
const PLAN_LINE_WIDTH: f32 = 2.5;

/// A vertex of a filled triangle: world position and sRGB colour. Normals
/// are derived per face in the fragment shader (flat shading), so a
/// vertex takes 16 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct TriVertex {
    /// World position, m.
    pub pos: [f32; 3],
    /// sRGB colour, 8 bits per channel.
    pub color: [u8; 4],
}

/// One line, drawn as a screen-space quad of `width` points.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct LineInstance {
    /// One end, world, m.
    pub a: [f32; 3],
    /// Width, points.
    pub width: f32,
    /// The other end, world, m.
    pub b: [f32; 3],
    /// sRGB colour.
    pub color: [u8; 4],
}

/// A named 2D series in a named panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The panel (one plot per panel).
    pub panel: String,
    /// The series' name (legend).
    pub name: String,
    /// `(time, value)` points.
    pub points: Vec<[f64; 2]>,
}

/// What one layer holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayerGeometry {
    /// Vertices of the filled triangles (shared between the triangles of
    /// one mesh, so a large mesh costs the GPU a third of the vertices).
    pub triangles: Vec<TriVertex>,
    /// Three indices into `triangles` per opaque triangle.
    pub indices: Vec<u32>,
    /// Three indices into `triangles` per translucent triangle (a mesh
    /// whose colour's alpha is below 1, e.g. obstacles at an opacity below
    /// 1): drawn after everything opaque, blended, without writing depth,
    /// so what lies behind them shows through.
    pub translucent: Vec<u32>,
    /// Lines.
    pub lines: Vec<LineInstance>,
    /// Points, one pixel each (a large point cloud), with their colours.
    pub points: Vec<TriVertex>,
    /// 2D series.
    pub series: Vec<Series>,
    /// The playback cursor, s.
    pub cursor: Option<f64>,
}

impl LayerGeometry {
    /// Whether the layer emitted anything for a 3D canvas.
    pub fn has_3d(&self) -> bool {
        !self.triangles.is_empty() || !self.lines.is_empty() || !self.points.is_empty()
    }
}

/// Index of a layer in the arrays below.
pub fn layer_index(layer: Layer) -> usize {
    match layer {
        Layer::Problem => 0,
        Layer::Plan => 1,
        Layer::Moment => 2,
    }
}

/// The geometry of every layer, kept between frames, each with the key it
/// was drawn for and a version that changes whenever it is redrawn.
#[derive(Clone, Debug, Default)]
pub struct LayerCache {
    /// The layers, in [`layer_index`] order.
    pub layers: [Arc<LayerGeometry>; 3],
    /// Each layer's version (bumped on every redraw), for GPU uploads.
    pub versions: [u64; 3],
    keys: [Option<(u64, u64)>; 3],
    next_version: u64,
    /// Lines the app adds beside the view's layers (the planner's
    /// exploration), with the version they were set with.
    pub extra_lines: Arc<Vec<LineInstance>>,
    /// Version of [`Self::extra_lines`] (0: none yet).
    pub extra_version: u64,
}

impl LayerCache {
    /// Starts a frame: `keys[i]` says what layer `i` depends on (e.g. the
    /// problem's and the plan's revision numbers). Layers whose key changed
    /// are cleared and will be drawn again; the moment layer always is.
    pub fn begin(&mut self, keys: [(u64, u64); 2]) -> GeometryCanvas<'_> {
        let mut fresh = [false; 3];
        for (i, key) in keys.iter().enumerate() {
            if self.keys[i] != Some(*key) {
                self.keys[i] = Some(*key);
                self.clear(i);
                fresh[i] = true;
            }
        }
        self.clear(2);
        fresh[2] = true;
        GeometryCanvas {
            cache: self,
            fresh,
            current: 2,
        }
    }

    /// Sets the extra lines; `version` changes whenever they do, so the GPU
    /// buffer is uploaded only then.
    pub fn set_extra_lines(&mut self, lines: Arc<Vec<LineInstance>>, version: u64) {
        self.extra_lines = lines;
        self.extra_version = version;
    }

    /// Forgets everything (e.g. after a change of view).
    pub fn invalidate(&mut self) {
        self.keys = [None; 3];
    }

    /// Whether any layer emitted 3D geometry.
    pub fn has_3d(&self) -> bool {
        self.layers.iter().any(|l| l.has_3d())
    }

    /// Every series of every layer.
    pub fn series(&self) -> impl Iterator<Item = &Series> {
        self.layers.iter().flat_map(|l| l.series.iter())
    }

    /// The cursor, from the last layer that set one.
    pub fn cursor(&self) -> Option<f64> {
        self.layers.iter().rev().find_map(|l| l.cursor)
    }

    /// Triangles in all layers.
    pub fn triangle_count(&self) -> usize {
        self.layers
            .iter()
            .map(|l| (l.indices.len() + l.translucent.len()) / 3)
            .sum()
    }

    /// Points in all layers.
    pub fn point_count(&self) -> usize {
        self.layers.iter().map(|l| l.points.len()).sum()
    }

    fn clear(&mut self, i: usize) {
        self.layers[i] = Arc::new(LayerGeometry::default());
        self.next_version += 1;
        self.versions[i] = self.next_version;
    }
}

/// The canvas for one frame: it records into the layers that are fresh and
/// ignores what is drawn into layers the cache still holds.
pub struct GeometryCanvas<'a> {
    cache: &'a mut LayerCache,
    fresh: [bool; 3],
    current: usize,
}

impl GeometryCanvas<'_> {
    fn target(&mut self) -> Option<&mut LayerGeometry> {
        if self.fresh[self.current] {
            Some(Arc::make_mut(&mut self.cache.layers[self.current]))
        } else {
            None
        }
    }

    fn width(&self) -> f32 {
        if self.current == 0 {
            PROBLEM_LINE_WIDTH
        } else {
            PLAN_LINE_WIDTH
        }
    }
}

/// `Color` as 8-bit sRGB.
pub fn rgba8(color: Color) -> [u8; 4] {
    color.0.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
}

fn f32x3(v: Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Canvas for GeometryCanvas<'_> {
    fn line(&mut self, a: Vec3, b: Vec3, color: Color) {
        let width = self.width();
        if let Some(t) = self.target() {
            t.lines.push(LineInstance {
                a: f32x3(a),
                width,
                b: f32x3(b),
                color: rgba8(color),
            });
        }
    }

    fn dashed_line(&mut self, a: Vec3, b: Vec3, color: Color) {
        // Dashes of about 6 cm, half on, half off.
        let n = ((b - a).norm() / 0.06).ceil().clamp(2.0, 400.0) as usize;
        for k in 0..n {
            let t0 = k as f64 / n as f64;
            let t1 = t0 + 0.5 / n as f64;
            self.line(a + (b - a) * t0, a + (b - a) * t1, color);
        }
    }

    fn triangles(&mut self, triangles: &[[[f64; 3]; 3]], color: Color) {
        let color = rgba8(color);
        if let Some(t) = self.target() {
            // Share vertices between the triangles of this mesh.
            let mut index_of: HashMap<[u32; 3], u32> = HashMap::with_capacity(triangles.len());
            let indices = if color[3] < 255 {
                &mut t.translucent
            } else {
                &mut t.indices
            };
            indices.reserve(triangles.len() * 3);
            for tri in triangles {
                for p in tri {
                    let pos = [p[0] as f32, p[1] as f32, p[2] as f32];
                    let next = t.triangles.len() as u32;
                    let i = *index_of.entry(pos.map(f32::to_bits)).or_insert_with(|| {
                        t.triangles.push(TriVertex { pos, color });
                        next
                    });
                    indices.push(i);
                }
            }
        }
    }

    fn points(&mut self, points: &[[f64; 3]], colors: &[Color]) {
        if let Some(t) = self.target() {
            t.points.reserve(points.len());
            t.points
                .extend(points.iter().zip(colors).map(|(p, c)| TriVertex {
                    pos: [p[0] as f32, p[1] as f32, p[2] as f32],
                    color: rgba8(*c),
                }));
        }
    }

    fn series(&mut self, panel: &str, name: &str, points: &[[f64; 2]]) {
        if let Some(t) = self.target() {
            t.series.push(Series {
                panel: panel.to_string(),
                name: name.to_string(),
                points: points.to_vec(),
            });
        }
    }

    fn cursor(&mut self, time_secs: f64) {
        if let Some(t) = self.target() {
            t.cursor = Some(time_secs);
        }
    }

    fn layer(&mut self, layer: Layer) -> bool {
        self.current = layer_index(layer);
        self.fresh[self.current]
    }

    fn quadrotor(&mut self, quad: &Quadrotor, state: &State, color: Color) {
        let tris = quadrotor_triangles(quad, state, color);
        if let Some(t) = self.target() {
            let base = t.triangles.len() as u32;
            t.indices.extend(base..base + tris.len() as u32);
            t.triangles.extend(tris);
        }
    }
}

/// A filled quadrotor model at `state`: a body, four arms, four rotor
/// discs, the front rotor lighter and a nose on the front arm.
pub fn quadrotor_triangles(quad: &Quadrotor, state: &State, color: Color) -> Vec<TriVertex> {
    let r = world_from_body(&state.rotation);
    let c = state.pos_in_world;
    let l = quad.arm_length;
    let to_world = |b: Vec3| c + r * b;
    let base = rgba8(color);
    let light = rgba8(Color(
        [0, 1, 2, 3].map(|i| if i == 3 { 1.0 } else { color.0[i] * 0.4 + 0.6 }),
    ));
    let dark = rgba8(Color(
        [0, 1, 2, 3].map(|i| if i == 3 { 1.0 } else { color.0[i] * 0.55 }),
    ));
    let mut out = Vec::with_capacity(600);
    let mut push = |ps: [Vec3; 3], color: [u8; 4]| {
        for p in ps {
            out.push(TriVertex {
                pos: f32x3(to_world(p)),
                color,
            });
        }
    };
    // Body: a flattened octagonal prism.
    let body_r = 0.35 * l;
    let body_h = 0.25 * l;
    prism(Vec3::zeros(), body_r, body_h, 8, |ps| push(ps, dark));
    // Arms: thin boxes from the centre to each hub.
    let hubs = [Vec3::x(), -Vec3::y(), -Vec3::x(), Vec3::y()];
    let arm_w = 0.08 * l;
    for (i, dir) in hubs.iter().enumerate() {
        let side = Vec3::z().cross(dir);
        let centre = dir * (l * 0.5);
        cuboid(
            centre,
            [dir * (l * 0.5), side * arm_w, Vec3::z() * arm_w * 0.6],
            |ps| push(ps, if i == 0 { light } else { base }),
        );
    }
    // Rotor discs above the hubs.
    for (i, dir) in hubs.iter().enumerate() {
        prism(
            dir * l + Vec3::z() * (0.12 * l),
            0.45 * l,
            0.04 * l,
            20,
            |ps| push(ps, if i == 0 { light } else { base }),
        );
    }
    // Nose: a small wedge pointing forward beyond the front rotor.
    let tip = Vec3::x() * (1.6 * l);
    let w = 0.15 * l;
    let back = Vec3::x() * (1.2 * l);
    push([back + Vec3::y() * w, back - Vec3::y() * w, tip], light);
    push([back + Vec3::z() * w, back - Vec3::z() * w, tip], light);
    out
}

/// Triangles of a box centred at `c` with half-axes `axes`.
fn cuboid(c: Vec3, axes: [Vec3; 3], mut emit: impl FnMut([Vec3; 3])) {
    let [a, b, d] = axes;
    let corner = |i: usize| {
        let sx = if i & 1 == 0 { -1.0 } else { 1.0 };
        let sy = if i & 2 == 0 { -1.0 } else { 1.0 };
        let sz = if i & 4 == 0 { -1.0 } else { 1.0 };
        c + a * sx + b * sy + d * sz
    };
    const FACES: [[usize; 4]; 6] = [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ];
    for f in FACES {
        emit([corner(f[0]), corner(f[1]), corner(f[2])]);
        emit([corner(f[0]), corner(f[2]), corner(f[3])]);
    }
}

/// Triangles of an upright `n`-sided prism of `radius` and `height`
/// centred at `c` (body frame).
fn prism(c: Vec3, radius: f64, height: f64, n: usize, mut emit: impl FnMut([Vec3; 3])) {
    let h = Vec3::z() * (height * 0.5);
    let p = |k: usize| {
        let a = k as f64 / n as f64 * std::f64::consts::TAU;
        c + Vec3::new(a.cos(), a.sin(), 0.0) * radius
    };
    for k in 0..n {
        let (p0, p1) = (p(k), p((k + 1) % n));
        emit([c + h, p0 + h, p1 + h]);
        emit([c - h, p1 - h, p0 - h]);
        emit([p0 - h, p1 - h, p1 + h]);
        emit([p0 - h, p1 + h, p0 + h]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::View;
    use quadplan_core::view::{Scene3dView, ViewInput};

    fn demo() -> quadplan_core::Problem {
        crate::demo::demo_problem()
    }

    #[test]
    fn problem_layer_is_kept_while_its_key_is_unchanged() {
        let p = demo();
        let input = ViewInput {
            problem: &p,
            plan: None,
            samples: &[],
            segment_ends: &[],
            time_secs: 0.0,
            style: Default::default(),
        };
        let mut cache = LayerCache::default();
        Scene3dView.draw(&input, &mut cache.begin([(1, 0), (1, 0)]));
        let v = cache.versions;
        let tris = cache.triangle_count();
        // 4 boxes of 12 triangles and two quadrotor models.
        assert!(tris > 48, "{tris}");
        Scene3dView.draw(&input, &mut cache.begin([(1, 0), (1, 0)]));
        assert_eq!(cache.versions[0], v[0], "problem layer redrawn");
        assert_eq!(cache.triangle_count(), tris);
        Scene3dView.draw(&input, &mut cache.begin([(2, 0), (1, 0)]));
        assert_ne!(
            cache.versions[0], v[0],
            "problem layer not redrawn after a change"
        );
    }

    #[test]
    fn a_view_that_ignores_layers_draws_into_the_moment_layer() {
        struct Plain;
        impl View for Plain {
            fn name(&self) -> &str {
                "plain"
            }
            fn description(&self) -> &str {
                ""
            }
            fn draw(&self, _: &ViewInput<'_>, canvas: &mut dyn Canvas) {
                canvas.line(Vec3::zeros(), Vec3::x(), Color::GRID);
            }
        }
        let p = demo();
        let input = ViewInput {
            problem: &p,
            plan: None,
            samples: &[],
            segment_ends: &[],
            time_secs: 0.0,
            style: Default::default(),
        };
        let mut cache = LayerCache::default();
        for _ in 0..3 {
            Plain.draw(&input, &mut cache.begin([(1, 0), (1, 0)]));
            assert_eq!(cache.layers[2].lines.len(), 1);
        }
    }
}
