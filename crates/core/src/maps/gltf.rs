//! glTF 2.0, as `.gltf` (JSON, buffers in files beside it or in `data:`
//! URIs, base64) and `.glb` (binary: a 12-byte header, a JSON chunk and a
//! BIN chunk).
//!
//! The default scene's nodes (or, with no scene, every node no other node
//! holds) are walked with their transforms (`matrix`, or `translation`,
//! `rotation`, `scale`) applied, and each mesh primitive drawn as
//! triangles (mode 4, the default; strips and fans are split) becomes one
//! mesh. Positions must be `FLOAT` `VEC3`; indices `UNSIGNED_BYTE`,
//! `UNSIGNED_SHORT` or `UNSIGNED_INT`, or none. glTF's own frame has +Y up:
//! a scene's `transform.rotation = [1.5707963, 0.0, 0.0]` turns it to
//! quadplan's +Z up.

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
    let mut stack: Vec<(usize, Matrix4<f64>)> = roots
        .into_iter()
        .rev()
        .map(|i| (i, Matrix4::identity()))
        .collect();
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
        };
        for (i, b) in array(doc, "buffers").iter().enumerate() {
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

    /// The bytes of accessor `a`'s elements: (data, stride, count,
    /// component type, components).
    fn accessor(&self, a: usize) -> Result<(&[u8], usize, usize, u64, usize), String> {
        let what = format!("accessors[{a}]");
        let acc = self
            .accessors
            .get(a)
            .ok_or_else(|| self.err(format!("accessor {a} does not exist")))?;
        if acc.get("sparse").is_some() {
            return Err(self.err(format!("{what}: sparse accessors are not read")));
        }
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
        let size = match ctype {
            5121 => 1,
            5123 => 2,
            5125 | 5126 => 4,
            t => return Err(self.err(format!("{what}: component type {t} is not read here"))),
        };
        let view_index =
            acc.get("bufferView")
                .and_then(Value::as_u64)
                .ok_or_else(|| self.err(format!("{what} has no bufferView")))? as usize;
        let view = self
            .views
            .get(view_index)
            .ok_or_else(|| self.err(format!("{what}: bufferView {view_index} does not exist")))?;
        let buffer = view
            .get("buffer")
            .and_then(Value::as_u64)
            .unwrap_or(u64::MAX) as usize;
        let data = self.buffers.get(buffer).ok_or_else(|| {
            self.err(format!(
                "bufferViews[{view_index}]: buffer {buffer} does not exist"
            ))
        })?;
        let view_offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
        let view_length = view
            .get("byteLength")
            .and_then(Value::as_u64)
            .ok_or_else(|| self.err(format!("bufferViews[{view_index}] has no byteLength")))?;
        if view_offset.saturating_add(view_length) > data.len() as u64 {
            return Err(self.err(format!(
                "bufferViews[{view_index}] reaches byte {} of a buffer of {}",
                view_offset.saturating_add(view_length),
                data.len()
            )));
        }
        let view_data = &data[view_offset as usize..(view_offset + view_length) as usize];
        let element = size * components;
        let stride = view
            .get("byteStride")
            .and_then(Value::as_u64)
            .map_or(element, |s| s as usize);
        if stride < element {
            return Err(self.err(format!(
                "bufferViews[{view_index}]: byteStride {stride} is less than an element's {element} bytes"
            )));
        }
        let offset = acc.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let needed = if count == 0 {
            0
        } else {
            offset as u64 + (count as u64 - 1) * stride as u64 + element as u64
        };
        if needed > view_data.len() as u64 {
            return Err(self.err(format!(
                "{what}: {count} elements need {needed} bytes of bufferView {view_index}, which has {}",
                view_data.len()
            )));
        }
        Ok((
            &view_data[offset.min(view_data.len())..],
            stride,
            count,
            ctype,
            components,
        ))
    }

    fn positions(&self, a: usize) -> Result<Vec<[f64; 3]>, String> {
        let (data, stride, count, ctype, components) = self.accessor(a)?;
        if ctype != 5126 || components != 3 {
            return Err(self.err(format!("accessors[{a}]: POSITION must be FLOAT VEC3")));
        }
        let f = |b: &[u8]| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        Ok((0..count)
            .map(|i| {
                let e = &data[i * stride..];
                [f(&e[0..4]), f(&e[4..8]), f(&e[8..12])]
            })
            .collect())
    }

    fn indices(&self, a: usize) -> Result<Vec<u32>, String> {
        let (data, stride, count, ctype, components) = self.accessor(a)?;
        if components != 1 || ctype == 5126 {
            return Err(self.err(format!(
                "accessors[{a}]: indices must be unsigned integer SCALARs"
            )));
        }
        Ok((0..count)
            .map(|i| {
                let e = &data[i * stride..];
                match ctype {
                    5121 => u32::from(e[0]),
                    5123 => u32::from(u16::from_le_bytes([e[0], e[1]])),
                    _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
                }
            })
            .collect())
    }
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

    /// One triangle in a data URI, under a node moved by +10 in x.
    fn doc(translation: &str) -> String {
        let mut bin = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bin.extend(v.to_le_bytes());
        }
        let b64: String = {
            const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
            bin.chunks(3)
                .flat_map(|c| {
                    let n = (u32::from(c[0]) << 16)
                        | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                        | u32::from(*c.get(2).unwrap_or(&0));
                    (0..=c.len()).map(move |k| T[((n >> (18 - 6 * k)) & 63) as usize] as char)
                })
                .collect()
        };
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
        assert_eq!(
            m[0].vertices,
            vec![[10.0, 0.0, 0.0], [12.0, 0.0, 0.0], [10.0, 2.0, 0.0]]
        );
        assert_eq!(m[0].triangles, vec![[0, 1, 2]]);
        let e = parse(doc("[10,0]").as_bytes(), Path::new("t.gltf")).unwrap_err();
        assert_eq!(e, "t.gltf: nodes[0].translation is not a list of 3 numbers");
        let e = parse(&doc("[1,0,0]").as_bytes()[..40], Path::new("t.gltf")).unwrap_err();
        assert!(e.starts_with("t.gltf:1:40: not glTF JSON: EOF"), "{e}");
    }
}
