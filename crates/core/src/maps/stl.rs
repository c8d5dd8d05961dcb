//! STL, ASCII and binary.
//!
//! Binary: an 80-byte header, a little-endian `u32` triangle count, then
//! 50 bytes per triangle (normal, three vertices as `f32`, a `u16`
//! attribute). ASCII: `solid NAME`, then `facet normal …`, `outer loop`,
//! three `vertex x y z`, `endloop`, `endfacet`, …, `endsolid`. A file that
//! starts with `solid` is read as ASCII unless its size is exactly what its
//! binary count says (some binary exporters write `solid` in the header).
//! Normals are not used: the vertex order is what it is.

use super::{Bytes, MeshData, file_name, lines};
use std::path::Path;

/// Parses STL bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<MeshData, String> {
    let binary_size = (bytes.len() >= 84).then(|| {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        84 + 50 * n as u64
    });
    // ASCII: starts with `solid` and its beginning is text (a binary
    // header that says `solid` is followed by zeros or a count).
    let looks_ascii = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .is_some_and(|i| bytes[i..].starts_with(b"solid"))
        && bytes[..bytes.len().min(1024)]
            .iter()
            .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace());
    let mesh = if looks_ascii && binary_size != Some(bytes.len() as u64) {
        parse_ascii(bytes, path)?
    } else {
        parse_binary(bytes, path)?
    };
    if mesh.triangles.is_empty() {
        return Err(format!("{}: the STL file has no triangles", path.display()));
    }
    Ok(mesh)
}

fn parse_binary(bytes: &[u8], path: &Path) -> Result<MeshData, String> {
    let mut r = Bytes::new(bytes, 0, path);
    r.take(80, "the 80-byte header")?;
    let n = r.u32_le("the triangle count")? as usize;
    let needed = 84u64 + 50 * n as u64;
    if (bytes.len() as u64) < needed {
        return Err(format!(
            "{}: byte {}: the file ends inside triangle {} of {n} (binary STL of {n} triangles is {needed} bytes, the file {})",
            path.display(),
            bytes.len(),
            (bytes.len() - 84) / 50,
            bytes.len()
        ));
    }
    let mut vertices = Vec::with_capacity(3 * n);
    let mut triangles = Vec::with_capacity(n);
    for t in 0..n {
        r.take(12, "a normal")?;
        for _ in 0..3 {
            let at = r.pos;
            let v = [
                r.f32_le("a vertex")?,
                r.f32_le("a vertex")?,
                r.f32_le("a vertex")?,
            ];
            if v.iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "{}: byte {at}: triangle {t} has a vertex that is NaN or infinite",
                    path.display()
                ));
            }
            vertices.push(v.map(f64::from));
        }
        r.take(2, "an attribute")?;
        let i = 3 * t as u32;
        triangles.push([i, i + 1, i + 2]);
    }
    Ok(MeshData {
        name: file_name(path),
        vertices,
        triangles,
    })
}

fn parse_ascii(bytes: &[u8], path: &Path) -> Result<MeshData, String> {
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut triangles = Vec::new();
    let mut in_facet: Option<(usize, usize)> = None; // (line, vertices so far)
    let mut name = file_name(path);
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    for (number, _, raw) in lines(bytes) {
        let text = String::from_utf8_lossy(raw);
        let mut words = text.split_whitespace();
        let Some(key) = words.next() else { continue };
        match key {
            "solid" => {
                if let Some(n) = words.next() {
                    name = format!("{}: {n}", file_name(path));
                }
            }
            "facet" => {
                if in_facet.is_some() {
                    return Err(err(number, "`facet` before the previous `endfacet`".into()));
                }
                in_facet = Some((number, 0));
            }
            "vertex" => {
                let Some((_, count)) = in_facet.as_mut() else {
                    return Err(err(number, "`vertex` outside a facet".into()));
                };
                if *count == 3 {
                    return Err(err(number, "a facet has more than three vertices".into()));
                }
                let v: Vec<f64> = words
                    .by_ref()
                    .take(3)
                    .filter_map(|w| w.parse().ok())
                    .collect();
                if v.len() != 3 {
                    return Err(err(
                        number,
                        format!("`{}` needs three numbers", text.trim()),
                    ));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(err(number, "a vertex is NaN or infinite".into()));
                }
                vertices.push([v[0], v[1], v[2]]);
                *count += 1;
            }
            "endfacet" => {
                let Some((start, count)) = in_facet.take() else {
                    return Err(err(number, "`endfacet` without `facet`".into()));
                };
                if count != 3 {
                    return Err(err(
                        start,
                        format!("the facet has {count} vertices, not three"),
                    ));
                }
                let i = vertices.len() as u32 - 3;
                triangles.push([i, i + 1, i + 2]);
            }
            "outer" | "endloop" | "endsolid" => {}
            other => {
                return Err(err(number, format!("unknown ASCII STL keyword `{other}`")));
            }
        }
    }
    if let Some((start, _)) = in_facet {
        return Err(err(start, "the file ends inside this facet".into()));
    }
    Ok(MeshData {
        name,
        vertices,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";

    #[test]
    fn ascii_and_binary_read_the_same_triangle() {
        let a = parse(ASCII.as_bytes(), Path::new("t.stl")).unwrap();
        let mut bin = vec![0u8; 80];
        bin.extend(1u32.to_le_bytes());
        for v in [
            0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ] {
            bin.extend(v.to_le_bytes());
        }
        bin.extend([0, 0]);
        let b = parse(&bin, Path::new("t.stl")).unwrap();
        assert_eq!(a.vertices, b.vertices);
        assert_eq!(a.triangles, b.triangles);
        // A binary file whose header starts with "solid".
        bin[..5].copy_from_slice(b"solid");
        assert_eq!(
            parse(&bin, Path::new("t.stl")).unwrap().vertices,
            a.vertices
        );
        let e = parse(&bin[..100], Path::new("t.stl")).unwrap_err();
        assert!(
            e.starts_with("t.stl: byte 100: the file ends inside triangle 0"),
            "{e}"
        );
        bin[..5].copy_from_slice(b"\0\0\0\0\0");
        let e = parse(&bin[..100], Path::new("t.stl")).unwrap_err();
        assert!(
            e.starts_with("t.stl: byte 100: the file ends inside triangle 0"),
            "{e}"
        );
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let e = parse(
            ASCII.replace("vertex 1 0 0", "vertex 1 x 0").as_bytes(),
            Path::new("t.stl"),
        )
        .unwrap_err();
        assert!(
            e.starts_with("t.stl:5: `vertex 1 x 0` needs three numbers"),
            "{e}"
        );
        let e = parse(
            ASCII.replace("endfacet\n", "").as_bytes(),
            Path::new("t.stl"),
        )
        .unwrap_err();
        assert!(
            e.starts_with("t.stl:2: the file ends inside this facet"),
            "{e}"
        );
        let e = parse(b"solid empty\nendsolid\n", Path::new("t.stl")).unwrap_err();
        assert!(e.contains("no triangles"), "{e}");
    }
}
