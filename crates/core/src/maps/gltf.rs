//! glTF 2.0, as `.gltf` (JSON, buffers in files beside it or in `data:`
//! URIs, base64) and `.glb` (binary: a 12-byte header, a JSON chunk and a
//! BIN chunk).
//!
//! The default scene's nodes (`scene`, else the first of `scenes`; with no
//! scene, every node no other node holds) are walked with their
//! transforms (`matrix`, or `translation`, `rotation`, `scale`) applied,
//! and each mesh primitive drawn as triangles (mode 4, the default; strips
//! and fans are split) becomes one mesh. Positions are `VEC3` of `FLOAT`,
//! or, as `KHR_mesh_quantization` allows, `BYTE`, `UNSIGNED_BYTE`, `SHORT`
//! or `UNSIGNED_SHORT`, normalized or not (the node's scale and
//! translation dequantize them); indices `UNSIGNED_BYTE`, `UNSIGNED_SHORT`
//! or `UNSIGNED_INT`, or none. Accessors may be interleaved (`byteStride`)
//! and sparse (and a sparse accessor may have no `bufferView`: zeros
//! under its substitutions). Compressed geometry (`EXT_meshopt_compression`,
//! `KHR_draco_mesh_compression`) is refused with the extension named,
//! unless the file carries the uncompressed fallback.
//!
//! glTF's own frame has +Y up, in metres: the scene is turned to quadplan's
//! +Z up ((x, y, z) → (x, −z, y), exactly), so a Blender export needs no
//! `transform`.
//!
//! Why not the `gltf` crate (gltf-rs 1.4.1): its `Reader::read_positions`
//! yields `[f32; 3]` read from the raw bytes whatever the component type,
//! so quantized positions come out as garbage, and its validation refuses
//! any file that requires `KHR_mesh_quantization` (not among its
//! supported extensions); its accessor iterators compute `count - 1`
//! unchecked, and its default `import` feature brings in image decoders
//! a planner does not need. Reading the accessors here is ~200 lines, and
//! every error names the JSON path (`accessors[3].sparse.indices`).

use super::{Bytes, MeshData, file_name};
use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;
use std::path::Path;

/// Parses glTF or GLB bytes; `path` names the file in errors and is where
/// external buffers are looked for.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<MeshData>, String> {
    let (json, bin) = if bytes.starts_with(b"glTF") {
        glb_chunks(bytes, path)?
    } else {
        (bytes, None)
    };
    let doc: Value = serde_json::from_slice(json).map_err(|e| {
        format!(
            "{}:{}:{}: not glTF JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    for name in array(&doc, "extensionsRequired") {
        if let Some(what) = name.as_str().and_then(compression) {
            return Err(format!(
                "{}: extensionsRequired names `{}` ({what}), which is not read: write the file without it (gltfpack without -c/-cc, Blender without Draco)",
                path.display(),
                name.as_str().unwrap_or_default()
            ));
        }
    }
    let g = Gltf::new(&doc, path, bin)?;
    let mut meshes = Vec::new();
    let roots: Vec<usize> = match doc.get("scenes").and_then(Value::as_array) {
        Some(scenes) if !scenes.is_empty() => {
            let s = doc.get("scene").and_then(Value::as_u64).unwrap_or(0) as usize;
            let scene = scenes.get(s).ok_or_else(|| {
                g.err(format!(
                    "`scene` {s} is not among the {} scenes",
                    scenes.len()
                ))
            })?;
            index_list(scene.get("nodes"), &format!("scenes[{s}].nodes"), &g)?
        }
        _ => {
            let n = g.nodes.len();
            let mut held = vec![false; n];
            for (i, node) in g.nodes.iter().enumerate() {
                for c in index_list(node.get("children"), &format!("nodes[{i}].children"), &g)? {
                    if c < n {
                        held[c] = true;
                    }
                }
            }
            (0..n).filter(|&i| !held[i]).collect()
        }
    };
    // glTF's Y up to quadplan's Z up, exactly: (x, y, z) → (x, −z, y).
    let z_up = Matrix4::new(
        1.0, 0.0, 0.0, 0.0, //
        0.0, 0.0, -1.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 0.0, 1.0,
    );
    let mut stack: Vec<(usize, Matrix4<f64>)> =
        roots.into_iter().rev().map(|i| (i, z_up)).collect();
    let mut seen = vec![false; g.nodes.len()];
    while let Some((i, parent)) = stack.pop() {
        let node = g
            .nodes
            .get(i)
            .ok_or_else(|| g.err(format!("node {i} does not exist ({} nodes)", g.nodes.len())))?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(g.err(format!(
                "node {i} is reached twice (glTF nodes form trees: one parent each, no cycles)"
            )));
        }
        let world = parent * local_transform(node, i, &g)?;
        if let Some(m) = node.get("mesh") {
            let m = m
                .as_u64()
                .ok_or_else(|| g.err(format!("nodes[{i}].mesh is not an index")))?
                as usize;
            let name = node
                .get("name")
                .and_then(Value::as_str)
                .map_or_else(|| format!("node {i}"), str::to_string);
            for (k, mut mesh) in g.mesh(m)?.into_iter().enumerate() {
                for v in &mut mesh.vertices {
                    let p = world.transform_point(&nalgebra::Point3::new(v[0], v[1], v[2]));
                    *v = [p.x, p.y, p.z];
                }
                if mesh.vertices.iter().flatten().any(|x| !x.is_finite()) {
                    return Err(g.err(format!(
                        "nodes[{i}]: mesh {m} has a vertex that is NaN or infinite after the node's transform"
                    )));
                }
                mesh.name = format!("{}: {name} #{k}", file_name(path));
                meshes.push(mesh);
            }
        }
        for c in index_list(node.get("children"), &format!("nodes[{i}].children"), &g)?
            .into_iter()
            .rev()
        {
            stack.push((c, world));
        }
    }
    if meshes.iter().all(|m| m.triangles.is_empty()) {
        return Err(g.err("the scene draws no triangles".into()));
    }
    meshes.retain(|m| !m.triangles.is_empty());
    Ok(meshes)
}

/// What a compression extension compresses, if `name` is one.
fn compression(name: &str) -> Option<&'static str> {
    match name {
        "EXT_meshopt_compression" | "KHR_meshopt_compression" => {
            Some("meshopt-compressed buffer views")
        }
        "KHR_draco_mesh_compression" => Some("Draco-compressed meshes"),
        _ => None,
    }
}

/// The JSON and BIN chunks of a GLB file.
fn glb_chunks<'a>(bytes: &'a [u8], path: &'a Path) -> Result<(&'a [u8], Option<&'a [u8]>), String> {
    let mut r = Bytes::new(bytes, 0, path);
    r.take(4, "the magic")?;
    let version = r.u32_le("the version")?;
    if version != 2 {
        return Err(format!(
            "{}: byte 4: GLB version {version} (only 2 is read)",
            path.display()
        ));
    }
    let length = r.u32_le("the length")? as usize;
    if length > bytes.len() {
        return Err(format!(
            "{}: byte 8: the header says {length} bytes, the file has {}",
            path.display(),
            bytes.len()
        ));
    }
    let mut r = Bytes::new(&bytes[..length], 12, path);
    let mut json = None;
    let mut bin = None;
    while r.pos < length {
        let at = r.pos;
        let n = r.u32_le("a chunk length")? as usize;
        let kind = r.u32_le("a chunk type")?;
        let data = r.take(n, "a chunk")?;
        match kind {
            0x4E4F_534A if json.is_none() => json = Some(data),
            0x004E_4942 if bin.is_none() => bin = Some(data),
            0x4E4F_534A | 0x004E_4942 => {
                return Err(format!(
                    "{}: byte {at}: a second chunk of one type",
                    path.display()
                ));
            }
            _ => {}
        }
    }
    let json = json.ok_or_else(|| {
        format!(
            "{}: byte 12: the GLB file has no JSON chunk",
            path.display()
        )
    })?;
    Ok((json, bin))
}

struct Gltf<'a> {
    path: &'a Path,
    nodes: Vec<Value>,
    meshes: Vec<Value>,
    accessors: Vec<Value>,
    views: Vec<Value>,
    buffers: Vec<Vec<u8>>,
    /// Buffers that are `EXT_meshopt_compression` fallbacks: no data.
    fallback: Vec<bool>,
}

fn array(doc: &Value, key: &str) -> Vec<Value> {
    doc.get(key)
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
}

fn index_list(v: Option<&Value>, what: &str, g: &Gltf) -> Result<Vec<usize>, String> {
    let Some(v) = v else { return Ok(Vec::new()) };
    let a = v
        .as_array()
        .ok_or_else(|| g.err(format!("{what} is not a list")))?;
    a.iter()
        .map(|x| {
            x.as_u64()
                .map(|i| i as usize)
                .ok_or_else(|| g.err(format!("{what} holds `{x}`, not an index")))
        })
        .collect()
}

fn numbers<const N: usize>(v: &Value, what: &str, g: &Gltf) -> Result<[f64; N], String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == N)
        .ok_or_else(|| g.err(format!("{what} is not a list of {N} numbers")))?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| g.err(format!("{what} holds `{x}`, not a finite number")))?;
    }
    Ok(out)
}

fn local_transform(node: &Value, i: usize, g: &Gltf) -> Result<Matrix4<f64>, String> {
    if let Some(m) = node.get("matrix") {
        let m: [f64; 16] = numbers(m, &format!("nodes[{i}].matrix"), g)?;
        return Ok(Matrix4::from_column_slice(&m));
    }
    let t: [f64; 3] = match node.get("translation") {
        Some(v) => numbers(v, &format!("nodes[{i}].translation"), g)?,
        None => [0.0; 3],
    };
    let r: [f64; 4] = match node.get("rotation") {
        Some(v) => numbers(v, &format!("nodes[{i}].rotation"), g)?,
        None => [0.0, 0.0, 0.0, 1.0],
    };
    let s: [f64; 3] = match node.get("scale") {
        Some(v) => numbers(v, &format!("nodes[{i}].scale"), g)?,
        None => [1.0; 3],
    };
    let q = Quaternion::new(r[3], r[0], r[1], r[2]);
    if q.norm() < 1e-9 {
        return Err(g.err(format!(
            "nodes[{i}].rotation is not a rotation (zero quaternion)"
        )));
    }
    let rot = UnitQuaternion::from_quaternion(q).to_homogeneous();
    Ok(Matrix4::new_translation(&Vector3::from(t))
        * rot
        * Matrix4::new_nonuniform_scaling(&Vector3::from(s)))
}

impl<'a> Gltf<'a> {
    fn new(doc: &Value, path: &'a Path, bin: Option<&[u8]>) -> Result<Self, String> {
        let mut g = Gltf {
            path,
            nodes: array(doc, "nodes"),
            meshes: array(doc, "meshes"),
            accessors: array(doc, "accessors"),
            views: array(doc, "bufferViews"),
            buffers: Vec::new(),
            fallback: Vec::new(),
        };
        for (i, b) in array(doc, "buffers").iter().enumerate() {
            let fallback = b
                .pointer("/extensions/EXT_meshopt_compression/fallback")
                .and_then(Value::as_bool)
                == Some(true);
            g.fallback.push(fallback);
            if fallback && b.get("uri").is_none() {
                g.buffers.push(Vec::new());
                continue;
            }
            let len = b
                .get("byteLength")
                .and_then(Value::as_u64)
                .ok_or_else(|| g.err(format!("buffers[{i}] has no byteLength")))?
                as usize;
            let data = match b.get("uri").and_then(Value::as_str) {
                None => bin
                    .ok_or_else(|| {
                        g.err(format!("buffers[{i}] has no uri and the file no BIN chunk"))
                    })?
                    .to_vec(),
                Some(uri) if uri.starts_with("data:") => {
                    let (_, b64) = uri.split_once(";base64,").ok_or_else(|| {
                        g.err(format!("buffers[{i}]: a data URI that is not base64"))
                    })?;
                    base64(b64).map_err(|at| {
                        g.err(format!(
                            "buffers[{i}]: bad base64 at character {at} of the data"
                        ))
                    })?
                }
                Some(uri) => {
                    let file = path
                        .parent()
                        .unwrap_or(Path::new(""))
                        .join(percent_decode(uri));
                    std::fs::read(&file).map_err(|e| {
                        g.err(format!("buffers[{i}]: cannot read {}: {e}", file.display()))
                    })?
                }
            };
            if data.len() < len {
                return Err(g.err(format!(
                    "buffers[{i}] holds {} bytes, byteLength says {len}",
                    data.len()
                )));
            }
            g.buffers.push(data);
        }
        Ok(g)
    }

    fn err(&self, m: String) -> String {
        format!("{}: {m}", self.path.display())
    }

    fn mesh(&self, m: usize) -> Result<Vec<MeshData>, String> {
        let mesh = self.meshes.get(m).ok_or_else(|| {
            self.err(format!(
                "mesh {m} does not exist ({} meshes)",
                self.meshes.len()
            ))
        })?;
        let prims = mesh
            .get("primitives")
            .and_then(Value::as_array)
            .ok_or_else(|| self.err(format!("meshes[{m}] has no primitives")))?;
        let mut out = Vec::new();
        for (k, p) in prims.iter().enumerate() {
            let what = format!("meshes[{m}].primitives[{k}]");
            let mode = p.get("mode").and_then(Value::as_u64).unwrap_or(4);
            if mode < 4 {
                continue; // points and lines: nothing solid
            }
            if mode > 6 {
                return Err(self.err(format!("{what}: unknown mode {mode}")));
            }
            let pos = p
                .get("attributes")
                .and_then(|a| a.get("POSITION"))
                .and_then(Value::as_u64)
                .ok_or_else(|| self.err(format!("{what} has no POSITION attribute")))?
                as usize;
            if p.pointer("/extensions/KHR_draco_mesh_compression")
                .is_some()
                && self
                    .accessors
                    .get(pos)
                    .is_some_and(|a| a.get("bufferView").is_none() && a.get("sparse").is_none())
            {
                return Err(self.err(format!(
                    "{what} is compressed with `KHR_draco_mesh_compression`, which is not read, and carries no uncompressed positions"
                )));
            }
            let vertices = self.positions(pos)?;
            let indices: Vec<u32> = match p.get("indices") {
                Some(v) => {
                    let a = v
                        .as_u64()
                        .ok_or_else(|| self.err(format!("{what}.indices is not an index")))?;
                    self.indices(a as usize)?
                }
                None => (0..vertices.len() as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(self.err(format!(
                    "{what}: index {bad} refers to no vertex ({} given)",
                    vertices.len()
                )));
            }
            let triangles: Vec<[u32; 3]> = match mode {
                4 => indices
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
                5 => (2..indices.len())
                    .map(|j| {
                        if j % 2 == 0 {
                            [indices[j - 2], indices[j - 1], indices[j]]
                        } else {
                            [indices[j - 1], indices[j - 2], indices[j]]
                        }
                    })
                    .collect(),
                _ => (2..indices.len())
                    .map(|j| [indices[0], indices[j - 1], indices[j]])
                    .collect(),
            };
            out.push(MeshData {
                name: String::new(),
                vertices,
                triangles,
            });
        }
        Ok(out)
    }

    /// The bytes of bufferView `v` and its stride, if it sets one.
    fn view(&self, v: usize, what: &str) -> Result<(&[u8], Option<usize>), String> {
        let view = self
            .views
            .get(v)
            .ok_or_else(|| self.err(format!("{what}: bufferView {v} does not exist")))?;
        let buffer = view
            .get("buffer")
            .and_then(Value::as_u64)
            .unwrap_or(u64::MAX) as usize;
        let data = self
            .buffers
            .get(buffer)
            .ok_or_else(|| self.err(format!("bufferViews[{v}]: buffer {buffer} does not exist")))?;
        if self.fallback[buffer] {
            return Err(self.err(format!(
                "bufferViews[{v}] is compressed with `EXT_meshopt_compression`, which is not read (buffer {buffer} is its fallback and holds no data)"
            )));
        }
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
        let length = view
            .get("byteLength")
            .and_then(Value::as_u64)
            .ok_or_else(|| self.err(format!("bufferViews[{v}] has no byteLength")))?;
        if offset.saturating_add(length) > data.len() as u64 {
            return Err(self.err(format!(
                "bufferViews[{v}] reaches byte {} of a buffer of {}",
                offset.saturating_add(length),
                data.len()
            )));
        }
        let stride = view
            .get("byteStride")
            .and_then(Value::as_u64)
            .map(|s| s as usize);
        Ok((&data[offset as usize..(offset + length) as usize], stride))
    }

    /// Accessor `a`'s elements, each component as f64 (normalized
    /// integers mapped to [−1, 1] or [0, 1]), sparse substitutions
    /// applied: (values, components per element, component type).
    fn decode(&self, a: usize) -> Result<(Vec<f64>, usize, u64), String> {
        let what = format!("accessors[{a}]");
        let acc = self
            .accessors
            .get(a)
            .ok_or_else(|| self.err(format!("accessor {a} does not exist")))?;
        let count = acc
            .get("count")
            .and_then(Value::as_u64)
            .filter(|&c| c <= super::MAX_COUNT)
            .ok_or_else(|| self.err(format!("{what} has no count")))? as usize;
        let ctype = acc
            .get("componentType")
            .and_then(Value::as_u64)
            .ok_or_else(|| self.err(format!("{what} has no componentType")))?;
        let components = match acc.get("type").and_then(Value::as_str) {
            Some("SCALAR") => 1,
            Some("VEC3") => 3,
            other => {
                return Err(self.err(format!(
                    "{what}: type {other:?} (SCALAR or VEC3 expected here)"
                )));
            }
        };
        let size = component_size(ctype)
            .ok_or_else(|| self.err(format!("{what}: component type {ctype} is not read here")))?;
        let normalized = acc.get("normalized").and_then(Value::as_bool) == Some(true);
        let element = size * components;
        let mut values = match acc.get("bufferView") {
            Some(v) => {
                let v = v
                    .as_u64()
                    .ok_or_else(|| self.err(format!("{what}.bufferView is not an index")))?
                    as usize;
                let (data, stride) = self.view(v, &what)?;
                let stride = stride.unwrap_or(element);
                if stride < element {
                    return Err(self.err(format!(
                        "bufferViews[{v}]: byteStride {stride} is less than an element's {element} bytes"
                    )));
                }
                let offset = acc.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
                let needed = if count == 0 {
                    0
                } else {
                    offset + (count as u64 - 1) * stride as u64 + element as u64
                };
                if needed > data.len() as u64 {
                    return Err(self.err(format!(
                        "{what}: {count} elements need {needed} bytes of bufferView {v}, which has {}",
                        data.len()
                    )));
                }
                let data = &data[offset as usize..];
                let mut values = Vec::with_capacity(count * components);
                for i in 0..count {
                    for c in 0..components {
                        let at = i * stride + c * size;
                        values.push(component(&data[at..at + size], ctype, normalized));
                    }
                }
                values
            }
            None => {
                // Zeros, as the specification says, under the sparse
                // substitutions (without them, a count of zeros).
                if acc.get("sparse").is_none() {
                    return Err(
                        self.err(format!("{what} has no bufferView (and no sparse values)"))
                    );
                }
                if count > MAX_ZEROS {
                    return Err(self.err(format!(
                        "{what}: {count} elements with no bufferView (more than {MAX_ZEROS})"
                    )));
                }
                vec![0.0; count * components]
            }
        };
        if let Some(sparse) = acc.get("sparse") {
            let layout = Layout {
                count,
                components,
                size,
                ctype,
                normalized,
            };
            self.substitute(sparse, &format!("{what}.sparse"), layout, &mut values)?;
        }
        Ok((values, components, ctype))
    }

    /// Applies a sparse accessor's substitutions to `values`.
    fn substitute(
        &self,
        sparse: &Value,
        what: &str,
        layout: Layout,
        values: &mut [f64],
    ) -> Result<(), String> {
        let Layout {
            count,
            components,
            size,
            ctype,
            normalized,
        } = layout;
        let element = size * components;
        let n = sparse
            .get("count")
            .and_then(Value::as_u64)
            .filter(|&n| n >= 1 && n <= count as u64)
            .ok_or_else(|| self.err(format!("{what}.count is not a count from 1 to {count}")))?
            as usize;
        let part = |key: &str| -> Result<(&[u8], u64), String> {
            let p = sparse
                .get(key)
                .ok_or_else(|| self.err(format!("{what} has no {key}")))?;
            let v = p
                .get("bufferView")
                .and_then(Value::as_u64)
                .ok_or_else(|| self.err(format!("{what}.{key} has no bufferView")))?
                as usize;
            let (data, _) = self.view(v, &format!("{what}.{key}"))?;
            let offset = p.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
            let data = data
                .get(offset.min(data.len() as u64) as usize..)
                .unwrap_or(&[]);
            Ok((
                data,
                p.get("componentType").and_then(Value::as_u64).unwrap_or(0),
            ))
        };
        let (index_data, index_type) = part("indices")?;
        let index_size = match index_type {
            5121 | 5123 | 5125 => component_size(index_type).unwrap_or(4),
            t => {
                return Err(self.err(format!(
                    "{what}.indices: component type {t} (UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT expected)"
                )));
            }
        };
        let (value_data, _) = part("values")?;
        if index_data.len() < n * index_size || value_data.len() < n * element {
            return Err(self.err(format!(
                "{what}: {n} substitutions need {} bytes of indices and {} of values, the views hold {} and {}",
                n * index_size,
                n * element,
                index_data.len(),
                value_data.len()
            )));
        }
        for k in 0..n {
            let i = component(
                &index_data[k * index_size..(k + 1) * index_size],
                index_type,
                false,
            ) as usize;
            if i >= count {
                return Err(self.err(format!(
                    "{what}.indices: index {i} is past the accessor's {count} elements"
                )));
            }
            for c in 0..components {
                let at = k * element + c * size;
                values[i * components + c] =
                    component(&value_data[at..at + size], ctype, normalized);
            }
        }
        Ok(())
    }

    fn positions(&self, a: usize) -> Result<Vec<[f64; 3]>, String> {
        let (values, components, ctype) = self.decode(a)?;
        if components != 3 || ctype == 5125 {
            return Err(self.err(format!(
                "accessors[{a}]: POSITION must be VEC3 of FLOAT (or, with KHR_mesh_quantization, BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT)"
            )));
        }
        Ok(values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    fn indices(&self, a: usize) -> Result<Vec<u32>, String> {
        let (values, components, ctype) = self.decode(a)?;
        let normalized = self.accessors[a].get("normalized").and_then(Value::as_bool) == Some(true);
        if components != 1 || !matches!(ctype, 5121 | 5123 | 5125) || normalized {
            return Err(self.err(format!(
                "accessors[{a}]: indices must be unsigned integer SCALARs"
            )));
        }
        // Whole numbers below 2³², exact in f64.
        Ok(values.into_iter().map(|v| v as u32).collect())
    }
}

/// How an accessor's elements are laid out.
#[derive(Clone, Copy)]
struct Layout {
    count: usize,
    components: usize,
    size: usize,
    ctype: u64,
    normalized: bool,
}

/// Most elements an accessor with no bufferView (zeros under sparse
/// substitutions) may have.
const MAX_ZEROS: usize = 1 << 24;

/// Bytes of a component type.
fn component_size(ctype: u64) -> Option<usize> {
    match ctype {
        5120 | 5121 => Some(1),
        5122 | 5123 => Some(2),
        5125 | 5126 => Some(4),
        _ => None,
    }
}

/// One component (little-endian, exactly its size in bytes) as f64;
/// normalized integers as glTF maps them (signed: max(c / max, −1),
/// unsigned: c / max).
fn component(b: &[u8], ctype: u64, normalized: bool) -> f64 {
    let (v, max) = match ctype {
        5120 => (f64::from(b[0] as i8), 127.0),
        5121 => (f64::from(b[0]), 255.0),
        5122 => (f64::from(i16::from_le_bytes([b[0], b[1]])), 32767.0),
        5123 => (f64::from(u16::from_le_bytes([b[0], b[1]])), 65535.0),
        5125 => (
            f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            4294967295.0,
        ),
        _ => return f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    };
    if normalized { (v / max).max(-1.0) } else { v }
}

/// `%20`-style escapes in a relative URI.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    let hex = |c: u8| (c as char).to_digit(16);
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (padding optional); the error is the offending
/// character's position.
pub fn base64(s: &str) -> Result<Vec<u8>, usize> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut acc = 0u32;
    let mut bits = 0;
    for (i, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' => break,
            _ => return Err(i),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes() {
        assert_eq!(base64("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64("aG!s"), Err(2));
    }

    fn to_base64(bin: &[u8]) -> String {
        const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        bin.chunks(3)
            .flat_map(|c| {
                let n = (u32::from(c[0]) << 16)
                    | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                    | u32::from(*c.get(2).unwrap_or(&0));
                (0..=c.len()).map(move |k| T[((n >> (18 - 6 * k)) & 63) as usize] as char)
            })
            .collect()
    }

    /// One triangle in a data URI, under a node moved by +10 in x.
    fn doc(translation: &str) -> String {
        let mut bin = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bin.extend(v.to_le_bytes());
        }
        let b64 = to_base64(&bin);
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"translation":{translation},"children":[1]}},{{"mesh":0,"scale":[2,2,2]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
        )
    }

    #[test]
    fn node_transforms_compose() {
        let m = parse(doc("[10,0,0]").as_bytes(), Path::new("t.gltf")).unwrap();
        assert_eq!(m.len(), 1);
        // glTF's y (up) is quadplan's z.
        assert_eq!(
            m[0].vertices,
            vec![[10.0, 0.0, 0.0], [12.0, 0.0, 0.0], [10.0, 0.0, 2.0]]
        );
        assert_eq!(m[0].triangles, vec![[0, 1, 2]]);
        let e = parse(doc("[10,0]").as_bytes(), Path::new("t.gltf")).unwrap_err();
        assert_eq!(e, "t.gltf: nodes[0].translation is not a list of 3 numbers");
        let e = parse(&doc("[1,0,0]").as_bytes()[..40], Path::new("t.gltf")).unwrap_err();
        assert!(e.starts_with("t.gltf:1:40: not glTF JSON: EOF"), "{e}");
    }

    /// One triangle whose positions are `accessor` (JSON, over bufferView
    /// 0 = `bin`), with `extra` top-level keys.
    fn quantized(
        accessor: &str,
        view: &str,
        bin: &[u8],
        extra: &str,
    ) -> Result<Vec<MeshData>, String> {
        let text = format!(
            r#"{{"asset":{{"version":"2.0"}}{extra},"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
            "accessors":[{accessor}],
            "bufferViews":[{view}],
            "buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
            bin.len(),
            to_base64(bin)
        );
        parse(text.as_bytes(), Path::new("q.gltf"))
    }

    #[test]
    fn quantized_interleaved_and_sparse_positions_are_read() {
        // SHORT normalized positions at stride 8, each followed by a
        // 2-byte field another attribute would use.
        let mut bin = Vec::new();
        for p in [[0i16, 0, 0], [32767, 0, 0], [0, -32768, 16384]] {
            for c in p {
                bin.extend(c.to_le_bytes());
            }
            bin.extend([0xAA, 0xBB]);
        }
        let m = quantized(
            r#"{"bufferView":0,"componentType":5122,"normalized":true,"count":3,"type":"VEC3"}"#,
            r#"{"buffer":0,"byteLength":24,"byteStride":8}"#,
            &bin,
            r#","extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"]"#,
        )
        .unwrap();
        // (x, y, z) in glTF is (x, -z, y) here; -32768 clamps to -1.
        let v = &m[0].vertices;
        assert_eq!(v[1], [1.0, 0.0, 0.0]);
        assert!(
            v[2][0] == 0.0 && (v[2][1] + 16384.0 / 32767.0).abs() < 1e-15 && v[2][2] == -1.0,
            "{v:?}"
        );
        // UNSIGNED_BYTE, not normalized: the integers themselves.
        let m = quantized(
            r#"{"bufferView":0,"componentType":5121,"count":3,"type":"VEC3"}"#,
            r#"{"buffer":0,"byteLength":12,"byteStride":4}"#,
            &[0, 0, 0, 0, 200, 0, 0, 0, 0, 7, 0, 0],
            "",
        )
        .unwrap();
        assert_eq!(m[0].vertices[1], [200.0, 0.0, 0.0]);
        assert_eq!(m[0].vertices[2], [0.0, 0.0, 7.0]);
        // Sparse with no bufferView: zeros, vertex 2 set to (0, 3, 0) by
        // one substitution (index UNSIGNED_BYTE at 0, value FLOAT at 4).
        let mut bin = vec![2, 0, 0, 0];
        for v in [0.0f32, 3.0, 0.0] {
            bin.extend(v.to_le_bytes());
        }
        let m = quantized(
            r#"{"componentType":5126,"count":3,"type":"VEC3","sparse":{"count":1,
                "indices":{"bufferView":0,"componentType":5121},
                "values":{"bufferView":0,"byteOffset":4}}}"#,
            r#"{"buffer":0,"byteLength":16}"#,
            &bin,
            "",
        )
        .unwrap();
        assert_eq!(m[0].vertices, vec![[0.0; 3], [0.0; 3], [0.0, 0.0, 3.0]]);
        let e = quantized(
            r#"{"componentType":5126,"count":3,"type":"VEC3","sparse":{"count":1,
                "indices":{"bufferView":0,"componentType":5121},
                "values":{"bufferView":0,"byteOffset":4}}}"#,
            r#"{"buffer":0,"byteLength":16}"#,
            &[9, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
            "",
        )
        .unwrap_err();
        assert_eq!(
            e,
            "q.gltf: accessors[0].sparse.indices: index 9 is past the accessor's 3 elements"
        );
    }

    #[test]
    fn compressed_files_name_the_extension() {
        let plain = r#"{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}"#;
        let view = r#"{"buffer":0,"byteLength":36}"#;
        for ext in ["EXT_meshopt_compression", "KHR_draco_mesh_compression"] {
            let e = quantized(
                plain,
                view,
                &[0; 36],
                &format!(r#","extensionsUsed":["{ext}"],"extensionsRequired":["{ext}"]"#),
            )
            .unwrap_err();
            assert!(
                e.starts_with(&format!("q.gltf: extensionsRequired names `{ext}` (")),
                "{e}"
            );
            assert!(e.contains("which is not read"), "{e}");
        }
        // A meshopt view whose buffer is the (empty) fallback.
        let text = r#"{"asset":{"version":"2.0"},"extensionsUsed":["EXT_meshopt_compression"],
            "nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
            "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
            "bufferViews":[{"buffer":0,"byteLength":36,"extensions":{"EXT_meshopt_compression":{"buffer":1}}}],
            "buffers":[{"byteLength":36,"extensions":{"EXT_meshopt_compression":{"fallback":true}}},
                       {"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}]}"#;
        let e = parse(text.as_bytes(), Path::new("m.gltf")).unwrap_err();
        assert!(
            e.contains("bufferViews[0] is compressed with `EXT_meshopt_compression`"),
            "{e}"
        );
        // A Draco primitive without uncompressed positions.
        let text = r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
            "nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},
              "extensions":{"KHR_draco_mesh_compression":{"bufferView":0,"attributes":{"POSITION":0}}}}]}],
            "accessors":[{"componentType":5126,"count":3,"type":"VEC3"}]}"#;
        let e = parse(text.as_bytes(), Path::new("d.gltf")).unwrap_err();
        assert_eq!(
            e,
            "d.gltf: meshes[0].primitives[0] is compressed with `KHR_draco_mesh_compression`, which is not read, and carries no uncompressed positions"
        );
    }

    #[test]
    fn the_default_scene_is_read() {
        // Scene 1 is the default; scene 0's node would move the triangle.
        let text = doc("[10,0,0]").replace(
            r#""scene":0,"scenes":[{"nodes":[0]}]"#,
            r#""scene":1,"scenes":[{"nodes":[0]},{"nodes":[1]}]"#,
        );
        let m = parse(text.as_bytes(), Path::new("t.gltf")).unwrap();
        assert_eq!(m[0].vertices[1], [2.0, 0.0, 0.0]);
    }
}
