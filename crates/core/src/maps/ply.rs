//! PLY (Stanford polygon files): ASCII, binary little- and big-endian.
//!
//! The header names elements (`element vertex N`, `element face M`, any
//! others) and their properties (`property float x`, `property list uchar
//! int vertex_indices`). The reader takes `x`, `y`, `z` of `vertex` and the
//! index list of `face` (`vertex_indices` or `vertex_index`), split into
//! triangles as a fan; every other element and property is read past.

use super::{Bytes, MAX_COUNT, Scalar, lines};
use std::path::Path;

/// What a PLY file holds for quadplan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ply {
    /// The vertices, in file order, with a NaN or infinite one kept only
    /// where faces refer to vertices by index (for a mesh a non-finite
    /// vertex is an error; for a cloud it is skipped: see `skipped`).
    pub vertices: Vec<[f64; 3]>,
    /// The faces as triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Vertices skipped because a coordinate was NaN or infinite (only when
    /// the file has no faces).
    pub skipped: usize,
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
    line: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Binary { little: bool },
}

fn scalar(word: &str) -> Option<Scalar> {
    Some(match word {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the data.
    body: usize,
    /// Lines of the header, `end_header` included.
    lines: usize,
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, String> {
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut body = None;
    let mut header_lines = 0;
    for (number, at, raw) in lines(bytes) {
        header_lines = number;
        let text = String::from_utf8_lossy(raw);
        let words: Vec<&str> = text.split_whitespace().collect();
        if number == 1 {
            if words != ["ply"] {
                return Err(err(
                    1,
                    "not a PLY file (the first line must be `ply`)".into(),
                ));
            }
            continue;
        }
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Binary { little: true },
                    "binary_big_endian" => Format::Binary { little: false },
                    other => return Err(err(number, format!("unknown PLY format `{other}`"))),
                });
            }
            ["element", name, count] => {
                let count: u64 = count
                    .parse()
                    .ok()
                    .filter(|&c| c <= MAX_COUNT)
                    .ok_or_else(|| err(number, format!("bad element count `{count}`")))?;
                if let Some(first) = elements.iter().find(|e| e.name == *name) {
                    return Err(err(
                        number,
                        format!(
                            "element `{name}` is declared twice (first at line {})",
                            first.line
                        ),
                    ));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: number,
                });
            }
            ["property", "list", count_type, item_type, name] => {
                let (Some(c), Some(i)) = (scalar(count_type), scalar(item_type)) else {
                    return Err(err(number, format!("unknown type in `{}`", text.trim())));
                };
                let e = elements
                    .last_mut()
                    .ok_or_else(|| err(number, "a property before any element".into()))?;
                e.properties.push(Property::List(name.to_string(), c, i));
            }
            ["property", ty, name] => {
                let t = scalar(ty)
                    .ok_or_else(|| err(number, format!("unknown property type `{ty}`")))?;
                let e = elements
                    .last_mut()
                    .ok_or_else(|| err(number, "a property before any element".into()))?;
                e.properties.push(Property::Scalar(name.to_string(), t));
            }
            ["end_header"] => {
                body = Some(at + raw.len());
                break;
            }
            _ => {
                return Err(err(
                    number,
                    format!("unknown PLY header line `{}`", text.trim()),
                ));
            }
        }
    }
    let Some(body) = body else {
        return Err(err(
            header_lines.max(1),
            "the header has no `end_header`".into(),
        ));
    };
    let format = format.ok_or_else(|| err(1, "the header has no `format` line".into()))?;
    // An item of an element with no properties takes no bytes: its count
    // says nothing the data can check, and a reader would loop over it.
    if let Some(e) = elements
        .iter()
        .find(|e| e.count > 0 && e.properties.is_empty())
    {
        return Err(err(
            e.line,
            format!(
                "element `{}` has {} items but no properties",
                e.name, e.count
            ),
        ));
    }
    Ok(Header {
        format,
        elements,
        body,
        lines: header_lines,
    })
}

/// Parses PLY bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Ply, String> {
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    let Header {
        format,
        elements,
        body,
        lines: header_lines,
    } = parse_header(bytes, path)?;
    let vertex = elements.iter().find(|e| e.name == "vertex");
    let Some(vertex) = vertex else {
        return Err(err(1, "the file has no `vertex` element".into()));
    };
    let axes: Vec<Option<usize>> = ["x", "y", "z"]
        .iter()
        .map(|a| {
            vertex
                .properties
                .iter()
                .position(|p| matches!(p, Property::Scalar(n, _) if n == a))
        })
        .collect();
    if axes.iter().any(Option::is_none) {
        return Err(err(
            vertex.line,
            "the `vertex` element needs scalar properties x, y and z".into(),
        ));
    }
    let axes: Vec<usize> = axes.into_iter().flatten().collect();
    let has_faces = elements.iter().any(|e| e.name == "face" && e.count > 0);
    let mut reader = match format {
        Format::Ascii => Reader::Ascii {
            lines: Box::new(lines(&bytes[body..]).map(move |(n, _, l)| (n + header_lines, l))),
            words: Vec::new(),
            line: header_lines,
            path,
        },
        Format::Binary { little } => Reader::Binary {
            bytes: Bytes::new(bytes, body, path),
            little,
        },
    };
    let mut ply = Ply::default();
    for e in &elements {
        if e.name == "face"
            && e.count > 0
            && !e.properties.iter().any(|p| {
                matches!(p, Property::List(n, _, _) if n == "vertex_indices" || n == "vertex_index")
            })
        {
            return Err(err(
                e.line,
                "the `face` element has no `vertex_indices` list".into(),
            ));
        }
        let context = Context {
            axes: &axes,
            vertices: vertex.count,
            has_faces,
        };
        read_element(&mut reader, e, &context, &mut ply)?;
    }
    Ok(ply)
}

struct Context<'a> {
    axes: &'a [usize],
    vertices: u64,
    has_faces: bool,
}

/// Reads every item of element `e` into `ply`.
fn read_element(
    reader: &mut Reader,
    e: &Element,
    cx: &Context,
    ply: &mut Ply,
) -> Result<(), String> {
    let face_list = (e.name == "face")
        .then(|| {
            e.properties.iter().position(|p| {
                matches!(p, Property::List(n, _, _) if n == "vertex_indices" || n == "vertex_index")
            })
        })
        .flatten();
    for item in 0..e.count {
        let mut point = [0.0; 3];
        for (k, p) in e.properties.iter().enumerate() {
            match p {
                Property::Scalar(_, t) => {
                    let v = reader.value(*t, &e.name)?;
                    if e.name == "vertex"
                        && let Some(a) = cx.axes.iter().position(|&i| i == k)
                    {
                        point[a] = v;
                    }
                }
                Property::List(_, ct, it) => {
                    let n = reader.value(*ct, &e.name)?;
                    // Where the list starts (its length was just read).
                    let place = reader.place();
                    if !(0.0..=1e6).contains(&n) || n.fract() != 0.0 {
                        return Err(reader.error_at(&place, format!("bad list length {n}")));
                    }
                    let mut list = Vec::with_capacity(n as usize);
                    for _ in 0..n as usize {
                        list.push(reader.value(*it, &e.name)?);
                    }
                    if face_list == Some(k) {
                        add_face(&list, item, cx.vertices, ply)
                            .map_err(|m| reader.error_at(&place, m))?;
                    }
                }
            }
        }
        if e.name == "vertex" {
            if !point.iter().all(|v| v.is_finite()) {
                if cx.has_faces {
                    return Err(reader
                        .error_at(&reader.place(), format!("vertex {item} is NaN or infinite")));
                }
                ply.skipped += 1;
                continue;
            }
            ply.vertices.push(point);
        }
    }
    Ok(())
}

/// Splits face `item` (its vertex indices) into triangles, as a fan.
fn add_face(list: &[f64], item: u64, vertices: u64, ply: &mut Ply) -> Result<(), String> {
    if list.len() < 3 {
        return Err(format!(
            "face {item} has {} vertices, fewer than three",
            list.len()
        ));
    }
    let mut idx = Vec::with_capacity(list.len());
    for &v in list {
        if !(v >= 0.0 && v < vertices as f64 && v.fract() == 0.0) {
            return Err(format!(
                "face {item} refers to vertex {v}, the file has {vertices}"
            ));
        }
        idx.push(v as u32);
    }
    for j in 1..idx.len() - 1 {
        ply.triangles.push([idx[0], idx[j], idx[j + 1]]);
    }
    Ok(())
}

enum Reader<'a> {
    Ascii {
        lines: Box<dyn Iterator<Item = (usize, &'a [u8])> + 'a>,
        words: Vec<String>,
        line: usize,
        path: &'a Path,
    },
    Binary {
        bytes: Bytes<'a>,
        little: bool,
    },
}

/// Where a value was read: a line or a byte offset.
enum Place {
    Line(usize),
    Byte(usize),
}

impl Reader<'_> {
    fn place(&self) -> Place {
        match self {
            Reader::Ascii { line, .. } => Place::Line(*line),
            Reader::Binary { bytes, .. } => Place::Byte(bytes.pos),
        }
    }

    fn error_at(&self, place: &Place, m: String) -> String {
        let path = match self {
            Reader::Ascii { path, .. } => *path,
            Reader::Binary { bytes, .. } => bytes.path,
        };
        match place {
            Place::Line(l) => format!("{}:{l}: {m}", path.display()),
            Place::Byte(b) => format!("{}: byte {b}: {m}", path.display()),
        }
    }

    fn value(&mut self, t: Scalar, element: &str) -> Result<f64, String> {
        match self {
            Reader::Binary { bytes, little } => {
                let b = bytes.take(t.size(), &format!("a `{element}` element"))?;
                Ok(t.decode(b, *little))
            }
            Reader::Ascii {
                lines,
                words,
                line,
                path,
            } => {
                while words.is_empty() {
                    let Some((n, l)) = lines.next() else {
                        return Err(format!(
                            "{}:{line}: the file ends inside a `{element}` element",
                            path.display()
                        ));
                    };
                    *line = n;
                    words.extend(
                        String::from_utf8_lossy(l)
                            .split_whitespace()
                            .rev()
                            .map(str::to_string),
                    );
                }
                let w = words.pop().unwrap_or_default();
                super::number(&w)
                    .ok_or_else(|| format!("{}:{line}: `{w}` is not a number", path.display()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "ply\nformat ascii 1.0\ncomment a square\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n";

    #[test]
    fn ascii_quad_is_two_triangles() {
        let p = parse(QUAD.as_bytes(), Path::new("q.ply")).unwrap();
        assert_eq!(p.vertices.len(), 4);
        assert_eq!(p.vertices[2], [1.0, 1.0, 0.0]);
        assert_eq!(p.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn errors_name_the_line_or_byte() {
        let e = parse(
            QUAD.replace("4 0 1 2 3", "4 0 1 2 9").as_bytes(),
            Path::new("q.ply"),
        )
        .unwrap_err();
        assert!(e.starts_with("q.ply:16: face 0 refers to vertex 9"), "{e}");
        let e = parse(
            QUAD.trim_end_matches("4 0 1 2 3\n").as_bytes(),
            Path::new("q.ply"),
        )
        .unwrap_err();
        assert_eq!(e, "q.ply:15: the file ends inside a `face` element");
        let e = parse(
            QUAD.replace("end_header\n", "").as_bytes(),
            Path::new("q.ply"),
        )
        .unwrap_err();
        assert!(
            e.contains("q.ply:11: unknown PLY header line `0 0 0 1`"),
            "{e}"
        );
        let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
        let head = bin.len();
        for v in [1.0f32, 2.0, 3.0, f32::NAN] {
            bin.extend(v.to_le_bytes());
        }
        let e = parse(&bin, Path::new("c.ply")).unwrap_err();
        assert_eq!(
            e,
            format!(
                "c.ply: byte {}: the file ends inside a `vertex` element (4 bytes needed, 0 left)",
                head + 16
            )
        );
        for v in [5.0f32, 6.0] {
            bin.extend(v.to_le_bytes());
        }
        let p = parse(&bin, Path::new("c.ply")).unwrap();
        assert_eq!((p.vertices.clone(), p.skipped), (vec![[1.0, 2.0, 3.0]], 1));
    }

    /// Found by the fuzzer: a second `vertex` element of 2³² − 1 items and
    /// no properties took no bytes per item, so the reader pushed four
    /// billion points (20 GB in minutes). Both are refused at the header.
    #[test]
    fn an_element_declared_twice_or_without_properties_is_refused() {
        let twice = QUAD.replace(
            "element face 1\n",
            "element vertex 4294967295\nelement face 1\n",
        );
        let e = parse(twice.as_bytes(), Path::new("q.ply")).unwrap_err();
        assert_eq!(
            e,
            "q.ply:9: element `vertex` is declared twice (first at line 4)"
        );
        let empty = QUAD.replace(
            "element face 1\n",
            "element extra 1000000\nelement face 1\n",
        );
        let e = parse(empty.as_bytes(), Path::new("q.ply")).unwrap_err();
        assert_eq!(
            e,
            "q.ply:9: element `extra` has 1000000 items but no properties"
        );
        let none = QUAD.replace("element face 1\n", "element extra 0\nelement face 1\n");
        assert!(parse(none.as_bytes(), Path::new("q.ply")).is_ok());
    }
}
