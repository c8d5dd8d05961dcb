//! Collada (`.dae`, COLLADA 1.4 and 1.5), read on `roxmltree`.
//!
//! The scene `<scene><instance_visual_scene url="#…">` names (or, without
//! it, the first `<visual_scene>`) is walked: each `<node>` applies its
//! `<matrix>`, `<translate>`, `<rotate>` and `<scale>` elements in the
//! order written (the first outermost), holds further `<node>`s and
//! `<instance_node>`s (a node of `<library_nodes>` or anywhere else), and
//! places geometry with `<instance_geometry>` (and `<instance_controller>`:
//! the skin's or morph's source geometry at its bind shape). Each placed
//! geometry becomes one mesh of its `<triangles>`, `<polylist>` and
//! `<polygons>` (fan-triangulated, as exporters write convex polygons; a
//! `<ph>`'s holes are filled), `<trifans>` and `<tristrips>`; lines carry
//! nothing solid.
//!
//! `<asset><unit meter="…">` (default 1; a `name` alone is taken when it
//! is a known unit such as `inch`) scales the file to metres, and
//! `<up_axis>` (default `Y_UP`, as the specification says) is turned to
//! quadplan's Z up by the specification's axes: `Y_UP` (x, y, z) → (x, −z,
//! y), `X_UP` (x, y, z) → (−y, −z, x). A scene's `transform` comes after
//! both.
//!
//! Every error names the file, the line and column of the element, the
//! element, and what is wrong: `office.dae:12:5: <instance_geometry
//! url="#wall">: no <geometry id="wall"> in the file`.

use super::{MeshData, file_name};
use nalgebra::{Matrix3, Matrix4, Point3, Rotation3, Unit, Vector3};
use roxmltree::{Document, Node, ParsingOptions};
use std::collections::HashMap;
use std::path::Path;

/// How deep nodes may nest (`<node>` in `<node>`, `<instance_node>`
/// included): deeper is taken for an `<instance_node>` cycle.
const MAX_DEPTH: usize = 64;

/// The most triangles all instances together may place (and three times
/// as many vertices).
const MAX_TRIANGLES: usize = 20_000_000;

/// The most nodes the walk may visit: `<instance_node>`s reused at every
/// level multiply.
const MAX_VISITS: usize = 1_000_000;

/// The most elements a file may have (about 1 GB of XML).
const MAX_XML_NODES: u32 = 50_000_000;

/// Parses Collada bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<MeshData>, String> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = std::str::from_utf8(bytes).map_err(|e| {
        format!(
            "{}: byte {}: not UTF-8 text (Collada is XML)",
            path.display(),
            e.valid_up_to()
        )
    })?;
    let options = ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, options).map_err(|e| {
        if matches!(
            e,
            roxmltree::Error::UnclosedRootNode | roxmltree::Error::UnexpectedEndOfStream
        ) {
            // roxmltree places these at 1:1; the place is the end.
            let row = text.matches('\n').count() + 1;
            let col = text.len() - text.rfind('\n').map_or(0, |i| i + 1) + 1;
            return format!(
                "{}:{row}:{col}: not Collada XML: the file ends before its root element is closed (cut short?)",
                path.display()
            );
        }
        let at = e.pos();
        let message = e.to_string();
        // roxmltree ends most messages with its own " at ROW:COL".
        let message = message
            .rsplit_once(" at ")
            .filter(|(_, pos)| pos.split(':').all(|n| n.parse::<u64>().is_ok()))
            .map_or(message.as_str(), |(m, _)| m);
        format!(
            "{}:{}:{}: not Collada XML: {message}",
            path.display(),
            at.row,
            at.col
        )
    })?;
    let dae = Dae::new(&doc, path)?;
    dae.meshes()
}

/// A placed geometry's triangles before they are moved: positions in the
/// file's unit and frame, three indices each.
#[derive(Clone, Default)]
struct Shape {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

/// What the walk has placed so far.
#[derive(Default)]
struct Placed {
    /// Each geometry's triangles, read once, by the element's index.
    cache: HashMap<u32, Shape>,
    /// Each geometry and transform placed (their bits).
    seen: std::collections::HashSet<(u32, [u64; 16])>,
    out: Vec<MeshData>,
    triangles: usize,
    vertices: usize,
}

struct Dae<'a, 'input> {
    doc: &'a Document<'input>,
    path: &'a Path,
    root: Node<'a, 'input>,
    /// Every element with an `id`, by it.
    ids: HashMap<&'a str, Node<'a, 'input>>,
    /// From the file's unit and up axis to metres, Z up.
    to_quadplan: Matrix4<f64>,
}

/// An element's name and the attribute that tells it apart, for errors:
/// `<instance_geometry url="#wall">`.
fn describe(node: Node) -> String {
    let tag = node.tag_name().name();
    for key in ["id", "url", "source", "target", "sid", "name"] {
        if let Some(v) = node.attribute(key) {
            let v: String = v.chars().take(60).collect();
            return format!("<{tag} {key}=\"{v}\">");
        }
    }
    format!("<{tag}>")
}

fn children<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn child<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> Option<Node<'a, 'i>> {
    children(node, tag).next()
}

/// A unit named without `meter`, in metres.
fn known_unit(name: &str) -> Option<f64> {
    Some(match name.to_ascii_lowercase().as_str() {
        "meter" | "meters" | "metre" | "metres" | "m" => 1.0,
        "kilometer" | "kilometre" | "km" => 1000.0,
        "decimeter" | "decimetre" | "dm" => 0.1,
        "centimeter" | "centimetre" | "cm" => 0.01,
        "millimeter" | "millimetre" | "mm" => 0.001,
        "inch" | "inches" | "in" => 0.0254,
        "foot" | "feet" | "ft" => 0.3048,
        "yard" | "yards" | "yd" => 0.9144,
        "mile" | "miles" => 1609.344,
        _ => return None,
    })
}

impl<'a, 'input> Dae<'a, 'input> {
    fn new(doc: &'a Document<'input>, path: &'a Path) -> Result<Self, String> {
        let root = doc.root_element();
        let mut dae = Dae {
            doc,
            path,
            root,
            ids: HashMap::new(),
            to_quadplan: Matrix4::identity(),
        };
        if root.tag_name().name() != "COLLADA" {
            return Err(dae.err(
                root,
                "not a Collada document (the root element is not <COLLADA>)",
            ));
        }
        for n in root.descendants().filter(Node::is_element) {
            if let Some(id) = n.attribute("id") {
                dae.ids.entry(id).or_insert(n);
            }
        }
        let asset = child(root, "asset");
        let mut meter = 1.0;
        if let Some(unit) = asset.and_then(|a| child(a, "unit")) {
            meter = match (unit.attribute("meter"), unit.attribute("name")) {
                (Some(m), _) => m
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .ok_or_else(|| {
                        dae.err(
                            unit,
                            format!("meter=\"{m}\" is not a positive finite number of metres"),
                        )
                    })?,
                (None, Some(name)) => known_unit(name).ok_or_else(|| {
                    dae.err(
                        unit,
                        format!(
                            "unknown unit `{name}` and no meter=\"…\" to tell its size (known names: meter, kilometer, decimeter, centimeter, millimeter, inch, foot, yard, mile)"
                        ),
                    )
                })?,
                (None, None) => 1.0,
            };
        }
        let axes = match asset.and_then(|a| child(a, "up_axis")) {
            None => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
            Some(up) => match up.text().unwrap_or("").trim() {
                "Z_UP" => Matrix3::identity(),
                "Y_UP" => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
                "X_UP" => Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0),
                other => {
                    let other: String = other.chars().take(40).collect();
                    return Err(dae.err(up, format!("`{other}` is not X_UP, Y_UP or Z_UP")));
                }
            },
        };
        dae.to_quadplan = (axes * meter).to_homogeneous();
        Ok(dae)
    }

    /// An error at `node`.
    fn err(&self, node: Node, message: impl std::fmt::Display) -> String {
        let at = self.doc.text_pos_at(node.range().start);
        format!(
            "{}:{}:{}: {}: {message}",
            self.path.display(),
            at.row,
            at.col,
            describe(node)
        )
    }

    /// The element `node`'s attribute `key` (`url`, `source`) refers to,
    /// which must be one of `tags`.
    fn target(
        &self,
        node: Node<'a, 'input>,
        key: &str,
        tags: &[&str],
    ) -> Result<Node<'a, 'input>, String> {
        let url = node
            .attribute(key)
            .ok_or_else(|| self.err(node, format!("has no {key}=\"#…\"")))?;
        let id = url.strip_prefix('#').ok_or_else(|| {
            self.err(
                node,
                format!("{key}=\"{url}\" is not a reference inside the file (#id); other files are not read"),
            )
        })?;
        let found = self
            .ids
            .get(id)
            .copied()
            .filter(|n| tags.contains(&n.tag_name().name()));
        found.ok_or_else(|| {
            self.err(
                node,
                format!("no <{} id=\"{id}\"> in the file", tags.join("> or <")),
            )
        })
    }

    fn meshes(&self) -> Result<Vec<MeshData>, String> {
        let scene = match child(self.root, "scene").and_then(|s| child(s, "instance_visual_scene"))
        {
            Some(instance) => self.target(instance, "url", &["visual_scene"])?,
            None => child(self.root, "library_visual_scenes")
                .and_then(|l| child(l, "visual_scene"))
                .ok_or_else(|| {
                    self.err(
                        self.root,
                        "the file has no <visual_scene>: nothing is placed",
                    )
                })?,
        };
        let mut placed = Placed::default();
        let mut visits = 0usize;
        let mut stack: Vec<(Node, Matrix4<f64>, usize)> = children(scene, "node")
            .map(|n| (n, self.to_quadplan, 1))
            .collect();
        stack.reverse();
        while let Some((node, parent, depth)) = stack.pop() {
            visits += 1;
            if visits > MAX_VISITS {
                return Err(self.err(
                    node,
                    format!("the scene visits more than {MAX_VISITS} nodes (<instance_node>s reused at every level?)"),
                ));
            }
            if depth > MAX_DEPTH {
                return Err(self.err(
                    node,
                    format!("nodes nest deeper than {MAX_DEPTH} (an <instance_node> cycle?)"),
                ));
            }
            let mut world = parent;
            let mut nested = Vec::new();
            for c in node.children().filter(Node::is_element) {
                match c.tag_name().name() {
                    "matrix" | "translate" | "rotate" | "scale" => world *= self.transform(c)?,
                    "lookat" | "skew" => {
                        return Err(
                            self.err(c, "is not read: write the node's transform as a <matrix>")
                        );
                    }
                    "node" => nested.push((c, depth + 1)),
                    "instance_node" => {
                        nested.push((self.target(c, "url", &["node"])?, depth + 1));
                    }
                    "instance_geometry" | "instance_controller" => {
                        self.place(&mut placed, node, c, &world)?;
                    }
                    _ => {}
                }
            }
            for (n, d) in nested.into_iter().rev() {
                stack.push((n, world, d));
            }
        }
        if placed.out.is_empty() {
            return Err(self.err(scene, "the scene places no triangles"));
        }
        Ok(placed.out)
    }

    /// Places the geometry `instance` (an `<instance_geometry>` or
    /// `<instance_controller>` of `node`) names at `world`.
    fn place(
        &self,
        placed: &mut Placed,
        node: Node<'a, 'input>,
        instance: Node<'a, 'input>,
        world: &Matrix4<f64>,
    ) -> Result<(), String> {
        let (geometry, bind) = if instance.tag_name().name() == "instance_geometry" {
            (
                self.target(instance, "url", &["geometry"])?,
                Matrix4::identity(),
            )
        } else {
            self.controller_geometry(instance)?
        };
        let at = world * bind;
        let key = geometry.id().get();
        if let std::collections::hash_map::Entry::Vacant(e) = placed.cache.entry(key) {
            e.insert(self.geometry(geometry)?);
        }
        let shape = &placed.cache[&key];
        // The same geometry under the same transform twice is one
        // obstacle.
        let mut bits = [0u64; 16];
        for (slot, v) in bits.iter_mut().zip(at.as_slice()) {
            *slot = v.to_bits();
        }
        if shape.triangles.is_empty() || !placed.seen.insert((key, bits)) {
            return Ok(());
        }
        placed.triangles += shape.triangles.len();
        placed.vertices += shape.vertices.len();
        if placed.triangles > MAX_TRIANGLES || placed.vertices > 3 * MAX_TRIANGLES {
            return Err(self.err(
                instance,
                format!("the scene places more than {MAX_TRIANGLES} triangles"),
            ));
        }
        let vertices: Vec<[f64; 3]> = shape
            .vertices
            .iter()
            .map(|v| {
                let p = at.transform_point(&Point3::new(v[0], v[1], v[2]));
                [p.x, p.y, p.z]
            })
            .collect();
        if vertices.iter().flatten().any(|x| !x.is_finite()) {
            return Err(self.err(
                instance,
                "a vertex is NaN or infinite after the nodes' transforms",
            ));
        }
        let label = |n: Node| {
            n.attribute("name")
                .or_else(|| n.attribute("id"))
                .unwrap_or("")
                .to_string()
        };
        let name = format!(
            "{}: {} {}",
            file_name(self.path),
            label(node),
            label(geometry)
        );
        let triangles = shape.triangles.clone();
        placed.out.push(MeshData {
            name,
            vertices,
            triangles,
        });
        Ok(())
    }

    /// The geometry an `<instance_controller>` deforms, with the skin's
    /// bind shape matrix (a morph: its base geometry).
    fn controller_geometry(
        &self,
        instance: Node<'a, 'input>,
    ) -> Result<(Node<'a, 'input>, Matrix4<f64>), String> {
        let mut controller = self.target(instance, "url", &["controller"])?;
        for _ in 0..MAX_DEPTH {
            let Some(how) = controller
                .children()
                .find(|c| c.is_element() && matches!(c.tag_name().name(), "skin" | "morph"))
            else {
                return Err(self.err(controller, "holds no <skin> or <morph>"));
            };
            let bind = match child(how, "bind_shape_matrix") {
                Some(m) => Matrix4::from_row_slice(&self.numbers::<16>(m)?),
                None => Matrix4::identity(),
            };
            let source = self.target(how, "source", &["geometry", "controller"])?;
            if source.tag_name().name() == "geometry" {
                return Ok((source, bind));
            }
            controller = source;
        }
        Err(self.err(instance, "controllers nest too deep"))
    }

    /// Exactly `N` finite numbers in `node`'s text.
    fn numbers<const N: usize>(&self, node: Node) -> Result<[f64; N], String> {
        let mut out = [0.0; N];
        let mut n = 0;
        for word in node.text().unwrap_or("").split_ascii_whitespace() {
            let v = word
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    let word: String = word.chars().take(40).collect();
                    self.err(node, format!("holds `{word}`, not a finite number"))
                })?;
            if n < N {
                out[n] = v;
            }
            n += 1;
        }
        if n != N {
            return Err(self.err(node, format!("holds {n} numbers, {N} expected")));
        }
        Ok(out)
    }

    /// A node's transform element as a matrix.
    fn transform(&self, t: Node) -> Result<Matrix4<f64>, String> {
        Ok(match t.tag_name().name() {
            "matrix" => Matrix4::from_row_slice(&self.numbers::<16>(t)?),
            "translate" => Matrix4::new_translation(&Vector3::from(self.numbers::<3>(t)?)),
            "scale" => Matrix4::new_nonuniform_scaling(&Vector3::from(self.numbers::<3>(t)?)),
            _ => {
                let [x, y, z, degrees] = self.numbers::<4>(t)?;
                let axis = Vector3::new(x, y, z);
                if degrees == 0.0 {
                    Matrix4::identity()
                } else if axis.norm() < 1e-12 {
                    return Err(self.err(t, "the rotation's axis is zero"));
                } else {
                    Rotation3::from_axis_angle(&Unit::new_normalize(axis), degrees.to_radians())
                        .to_homogeneous()
                }
            }
        })
    }

    /// A `<geometry>`'s triangles in the file's frame.
    fn geometry(&self, g: Node<'a, 'input>) -> Result<Shape, String> {
        let mesh = child(g, "mesh").ok_or_else(|| {
            self.err(
                g,
                "holds no <mesh> (convex meshes, splines and B-reps are not read)",
            )
        })?;
        let mut shape = Shape::default();
        // Where each position source's points start in `shape.vertices`.
        let mut starts: HashMap<u32, (u32, usize)> = HashMap::new();
        for prim in mesh.children().filter(Node::is_element) {
            let tag = prim.tag_name().name();
            if !matches!(
                tag,
                "triangles" | "polylist" | "polygons" | "trifans" | "tristrips"
            ) {
                continue;
            }
            let (stride, offset, source) = self.inputs(prim)?;
            let key = source.id().get();
            let (start, count) = match starts.get(&key) {
                Some(&s) => s,
                None => {
                    let points = self.positions(source)?;
                    let start = u32::try_from(shape.vertices.len())
                        .ok()
                        .filter(|s| s.checked_add(points.len() as u32).is_some())
                        .ok_or_else(|| self.err(g, "too many vertices"))?;
                    let entry = (start, points.len());
                    shape.vertices.extend(points);
                    starts.insert(key, entry);
                    entry
                }
            };
            // A corner's position index, checked.
            let vertex = |index: &[u32], at: usize| -> Result<u32, String> {
                let i = index[at * stride + offset];
                if i as usize >= count {
                    return Err(self.err(
                        prim,
                        format!("vertex index {i} refers to no position ({count} given)"),
                    ));
                }
                Ok(start + i)
            };
            for run in self.runs(prim, stride)? {
                let index = &run.index;
                if run.strip {
                    for k in 2..run.corners.first().copied().unwrap_or(0) {
                        let (a, b) = if k % 2 == 0 {
                            (k - 2, k - 1)
                        } else {
                            (k - 1, k - 2)
                        };
                        let t = [vertex(index, a)?, vertex(index, b)?, vertex(index, k)?];
                        shape.triangles.push(t);
                    }
                    continue;
                }
                let mut first = 0;
                for &n in &run.corners {
                    for k in first + 1..first + n.saturating_sub(1) {
                        let t = [
                            vertex(index, first)?,
                            vertex(index, k)?,
                            vertex(index, k + 1)?,
                        ];
                        shape.triangles.push(t);
                    }
                    first += n;
                }
            }
        }
        Ok(shape)
    }

    /// A primitive's index lists, each with its polygons' corner counts
    /// (a strip: one count, its length).
    fn runs(&self, prim: Node<'a, 'input>, stride: usize) -> Result<Vec<Run>, String> {
        let tag = prim.tag_name().name();
        let whole = |p: Node| -> Result<Vec<u32>, String> {
            let index = self.indices(p)?;
            if index.len() % stride != 0 {
                return Err(self.err(
                    p,
                    format!(
                        "holds {} indices, not a whole number of vertices of {stride} inputs",
                        index.len()
                    ),
                ));
            }
            Ok(index)
        };
        if !matches!(tag, "triangles" | "polylist") {
            // <polygons>, <trifans>, <tristrips>: one <p> each (a <ph>'s
            // outer <p>, its holes filled).
            let ps = prim.children().filter(|c| c.is_element()).filter_map(|c| {
                match c.tag_name().name() {
                    "p" => Some(c),
                    "ph" => child(c, "p"),
                    _ => None,
                }
            });
            return ps
                .map(|p| {
                    let index = whole(p)?;
                    let corners = vec![index.len() / stride];
                    Ok(Run {
                        index,
                        corners,
                        strip: tag == "tristrips",
                    })
                })
                .collect();
        }
        let index = match child(prim, "p") {
            Some(p) => whole(p)?,
            None => Vec::new(),
        };
        let corners = index.len() / stride;
        let counts: Vec<usize> = if tag == "triangles" {
            if !corners.is_multiple_of(3) {
                return Err(self.err(
                    prim,
                    format!("holds {corners} corners, not a whole number of triangles"),
                ));
            }
            vec![3; corners / 3]
        } else {
            let vcount = child(prim, "vcount");
            let counts: Vec<usize> = match vcount {
                Some(v) => self.indices(v)?.into_iter().map(|c| c as usize).collect(),
                None => Vec::new(),
            };
            let sum: usize = counts.iter().sum();
            if sum != corners {
                return Err(self.err(
                    vcount.unwrap_or(prim),
                    format!("the polygons have {sum} corners, <p> gives {corners}"),
                ));
            }
            counts
        };
        if let Some(c) = prim.attribute("count")
            && c.trim().parse::<usize>().ok() != Some(counts.len())
        {
            return Err(self.err(
                prim,
                format!("count=\"{c}\" but <p> holds {} {tag}", counts.len()),
            ));
        }
        Ok(vec![Run {
            index,
            corners: counts,
            strip: false,
        }])
    }

    /// A primitive's inputs: how many indices one vertex takes, which of
    /// them is the position's, and the position `<source>`.
    fn inputs(&self, prim: Node<'a, 'input>) -> Result<(usize, usize, Node<'a, 'input>), String> {
        let mut stride = 0;
        let mut position = None;
        for input in children(prim, "input") {
            let offset = match input.attribute("offset") {
                Some(o) => o
                    .trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|&o| o < 1024)
                    .ok_or_else(|| {
                        self.err(input, format!("offset=\"{o}\" is not an index under 1024"))
                    })?,
                None => 0,
            };
            stride = stride.max(offset + 1);
            match input.attribute("semantic") {
                Some("VERTEX") if position.is_none() => {
                    let v = self.target(input, "source", &["vertices", "source"])?;
                    let source = if v.tag_name().name() == "vertices" {
                        let p = children(v, "input")
                            .find(|i| i.attribute("semantic") == Some("POSITION"))
                            .ok_or_else(|| self.err(v, "has no <input semantic=\"POSITION\">"))?;
                        self.target(p, "source", &["source"])?
                    } else {
                        v
                    };
                    position = Some((offset, source));
                }
                Some("POSITION") if position.is_none() => {
                    position = Some((offset, self.target(input, "source", &["source"])?));
                }
                _ => {}
            }
        }
        let (offset, source) =
            position.ok_or_else(|| self.err(prim, "has no <input semantic=\"VERTEX\">"))?;
        Ok((stride, offset, source))
    }

    /// The points of a position `<source>`, in the file's unit and frame.
    fn positions(&self, source: Node<'a, 'input>) -> Result<Vec<[f64; 3]>, String> {
        let accessor = child(source, "technique_common").and_then(|t| child(t, "accessor"));
        let array = match accessor.and_then(|a| a.attribute("source")) {
            Some(_) => self.target(accessor.unwrap_or(source), "source", &["float_array"])?,
            None => child(source, "float_array")
                .ok_or_else(|| self.err(source, "holds no <float_array>"))?,
        };
        let values = self.floats(array)?;
        let attr = |key: &str, default: usize| -> Result<usize, String> {
            let Some(a) = accessor else {
                return Ok(default);
            };
            match a.attribute(key) {
                None => Ok(default),
                Some(v) => v
                    .trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|&v| v <= super::MAX_COUNT as usize)
                    .ok_or_else(|| self.err(a, format!("{key}=\"{v}\" is not a count"))),
            }
        };
        let stride = attr("stride", 3)?;
        let offset = attr("offset", 0)?;
        let count = attr("count", values.len() / stride.max(1))?;
        if stride < 3 {
            return Err(self.err(
                accessor.unwrap_or(source),
                format!("stride {stride} is under 3 (X, Y, Z)"),
            ));
        }
        if count > 0 && offset + (count - 1) * stride + 3 > values.len() {
            return Err(self.err(
                accessor.unwrap_or(source),
                format!(
                    "{count} points of stride {stride} need {} values, <float_array> holds {}",
                    offset + (count - 1) * stride + 3,
                    values.len()
                ),
            ));
        }
        let points: Vec<[f64; 3]> = (0..count)
            .map(|i| {
                let at = offset + i * stride;
                [values[at], values[at + 1], values[at + 2]]
            })
            .collect();
        if let Some((i, p)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| p.iter().any(|v| !v.is_finite()))
        {
            return Err(self.err(
                array,
                format!("position {i} ({}, {}, {}) is not finite", p[0], p[1], p[2]),
            ));
        }
        Ok(points)
    }

    /// A `<float_array>`'s numbers (NaN and infinities included: the
    /// caller says what is wrong with them).
    fn floats(&self, array: Node) -> Result<Vec<f64>, String> {
        let mut out = Vec::new();
        for (k, word) in array
            .text()
            .unwrap_or("")
            .split_ascii_whitespace()
            .enumerate()
        {
            let v = super::number(word).ok_or_else(|| {
                let word: String = word.chars().take(40).collect();
                self.err(array, format!("value {k} `{word}` is not a number"))
            })?;
            out.push(v);
        }
        self.check_count(array, out.len())?;
        Ok(out)
    }

    /// A list of whole numbers (`<p>`, `<vcount>`).
    fn indices(&self, node: Node) -> Result<Vec<u32>, String> {
        node.text()
            .unwrap_or("")
            .split_ascii_whitespace()
            .enumerate()
            .map(|(k, word)| {
                word.parse::<u32>().map_err(|_| {
                    let word: String = word.chars().take(40).collect();
                    self.err(node, format!("value {k} `{word}` is not a whole number"))
                })
            })
            .collect()
    }

    /// An array's `count` against the values it holds (a cut file holds
    /// fewer).
    fn check_count(&self, array: Node, n: usize) -> Result<(), String> {
        match array.attribute("count") {
            Some(c) if c.trim().parse::<usize>().ok() != Some(n) => {
                Err(self.err(array, format!("count=\"{c}\" but it holds {n} values")))
            }
            _ => Ok(()),
        }
    }
}

/// One index list of a primitive: the position of every corner (with the
/// other inputs' indices between), and how many corners each polygon has
/// (a strip: its length).
struct Run {
    index: Vec<u32>,
    corners: Vec<usize>,
    strip: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(asset: &str, geometry: &str, nodes: &str) -> String {
        format!(
            r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>{asset}</asset>
  <library_geometries>
    <geometry id="tri" name="tri">
      <mesh>
        <source id="tri-pos">
          <float_array id="tri-pos-array" count="12">{geometry}</float_array>
          <technique_common>
            <accessor source="#tri-pos-array" count="4" stride="3"/>
          </technique_common>
        </source>
        <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
        <polylist count="1">
          <input semantic="VERTEX" source="#tri-vtx" offset="0"/>
          <input semantic="NORMAL" source="#tri-vtx" offset="1"/>
          <vcount>4</vcount>
          <p>0 0 1 0 2 0 3 0</p>
        </polylist>
      </mesh>
    </geometry>
  </library_geometries>
  <library_nodes><node id="lib"><instance_geometry url="#tri"/></node></library_nodes>
  <library_visual_scenes>
    <visual_scene id="s">{nodes}</visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##
        )
    }

    const SQUARE: &str = "0 0 0 1 0 0 1 1 0 0 1 0";

    fn read(text: &str) -> Result<Vec<MeshData>, String> {
        parse(text.as_bytes(), Path::new("t.dae"))
    }

    #[test]
    fn a_quad_is_two_triangles_and_units_and_axes_apply() {
        let z = read(&doc(
            "<up_axis>Z_UP</up_axis>",
            SQUARE,
            r##"<node><translate>10 0 0</translate><instance_node url="#lib"/></node>"##,
        ))
        .unwrap();
        assert_eq!(z.len(), 1);
        assert_eq!(z[0].triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(z[0].vertices[2], [11.0, 1.0, 0.0]);
        // Y up in centimetres: the file's y is quadplan's z, its z is −y.
        let y = read(&doc(
            r#"<unit name="centimeter" meter="0.01"/><up_axis>Y_UP</up_axis>"#,
            SQUARE,
            r##"<node><instance_geometry url="#tri"/></node>"##,
        ))
        .unwrap();
        let v = y[0].vertices[2];
        assert!(
            (v[0] - 0.01).abs() < 1e-15 && v[1] == 0.0 && (v[2] - 0.01).abs() < 1e-15,
            "{v:?}"
        );
        // X up, a unit given by name only: the file's x is quadplan's z.
        let x = read(&doc(
            r#"<unit name="inch"/><up_axis>X_UP</up_axis>"#,
            SQUARE,
            r##"<node><instance_geometry url="#tri"/></node>"##,
        ))
        .unwrap();
        let v = x[0].vertices[1];
        assert!(
            v[0] == 0.0 && v[1] == 0.0 && (v[2] - 0.0254).abs() < 1e-15,
            "{v:?}"
        );
        // No <up_axis>: Y up, the specification's default.
        let d = read(&doc(
            "",
            SQUARE,
            r##"<node><instance_geometry url="#tri"/></node>"##,
        ))
        .unwrap();
        assert_eq!(d[0].vertices[3], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn transforms_apply_in_order_written() {
        // translate then rotate: the rotation turns the geometry about
        // the translated origin; a <matrix> is row-major.
        let m = read(&doc(
            "<up_axis>Z_UP</up_axis>",
            SQUARE,
            r##"<node><translate>5 0 0</translate><rotate>0 0 1 90</rotate>
                <node><matrix>1 0 0 0  0 1 0 0  0 0 1 2  0 0 0 1</matrix><scale>2 2 2</scale>
                <instance_geometry url="#tri"/></node></node>"##,
        ))
        .unwrap();
        let v = m[0].vertices[1]; // (1, 0, 0) → scaled (2, 0, 0), lifted 2, turned to (0, 2), moved +5 in x
        assert!(
            (v[0] - 5.0).abs() < 1e-12 && (v[1] - 2.0).abs() < 1e-12 && (v[2] - 2.0).abs() < 1e-12,
            "{v:?}"
        );
    }

    #[test]
    fn bad_files_name_the_element_and_what_is_wrong() {
        let ok = r##"<node><instance_geometry url="#tri"/></node>"##;
        let cases = [
            (
                doc("", SQUARE, ok)[..400].to_string(),
                "t.dae:10:44:",
                "not Collada XML: the file ends before its root element is closed",
            ),
            (
                doc("", SQUARE, ok).replace("</mesh>", "</mash>"),
                "t.dae:",
                "not Collada XML",
            ),
            (
                doc(
                    "",
                    SQUARE,
                    r##"<node><instance_geometry url="#wall"/></node>"##,
                ),
                "<instance_geometry url=\"#wall\">",
                "no <geometry id=\"wall\"> in the file",
            ),
            (
                doc(r#"<unit name="furlong"/>"#, SQUARE, ok),
                "t.dae:3:10: <unit name=\"furlong\">",
                "unknown unit `furlong`",
            ),
            (
                doc(r#"<unit meter="-1"/>"#, SQUARE, ok),
                "<unit>",
                "meter=\"-1\" is not a positive finite number",
            ),
            (
                doc("", "0 0 0 1 NaN 0 1 1 0 0 1 0", ok),
                "<float_array id=\"tri-pos-array\">",
                "position 1 (1, NaN, 0) is not finite",
            ),
            (
                doc("", "0 0 0 1 0 0 1 1 0 0 1", ok),
                "<float_array id=\"tri-pos-array\">",
                "count=\"12\" but it holds 11 values",
            ),
            (
                doc("<up_axis>W_UP</up_axis>", SQUARE, ok),
                "<up_axis>",
                "`W_UP` is not X_UP, Y_UP or Z_UP",
            ),
            (
                doc(
                    "",
                    SQUARE,
                    r##"<node id="a"><instance_node url="#a"/></node>"##,
                ),
                "<node id=\"a\">",
                "nodes nest deeper than 64",
            ),
            (
                doc(
                    "",
                    SQUARE,
                    r##"<node><rotate>0 0 1</rotate><instance_node url="#lib"/></node>"##,
                ),
                "<rotate>",
                "holds 3 numbers, 4 expected",
            ),
            (
                doc("", SQUARE, "<node/>"),
                "<visual_scene id=\"s\">",
                "the scene places no triangles",
            ),
        ];
        for (text, place, what) in cases {
            let e = read(&text).unwrap_err();
            assert!(
                e.starts_with("t.dae:") && e.contains(place) && e.contains(what),
                "{e}"
            );
        }
        // Each node instancing the next twice: 2^25 visits, cut short.
        let mut doubling: String = (0..24)
            .map(|i| {
                let next = format!(r##"<instance_node url="#n{}"/>"##, i + 1);
                format!(r#"<node id="n{i}">{next}{next}</node>"#)
            })
            .collect();
        doubling.push_str(r##"<node id="n24"><instance_node url="#lib"/></node>"##);
        let e = read(&doc("", SQUARE, &doubling)).unwrap_err();
        assert!(
            e.contains("the scene visits more than 1000000 nodes"),
            "{e}"
        );
        let e =
            read(&doc("", SQUARE, ok).replace("<p>0 0 1 0 2 0 3 0</p>", "<p>0 0 1 0 2 0 7 0</p>"))
                .unwrap_err();
        assert!(
            e.contains("<polylist>: vertex index 7 refers to no position (4 given)"),
            "{e}"
        );
    }
}
