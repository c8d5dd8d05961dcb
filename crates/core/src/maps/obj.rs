//! Wavefront OBJ scenes (through `tobj`), one mesh obstacle per object
//! and material, with every index checked and errors naming the file and
//! its line.

use crate::scene::Obstacle;
use std::path::Path;

/// Reads a Wavefront OBJ file as one mesh obstacle per object (and per
/// material, where the file names a material library beside it).
pub fn load_obj(path: &Path) -> Result<Vec<Obstacle>, String> {
    let bytes =
        std::fs::read(path).map_err(|e| format!("cannot load OBJ file {}: {e}", path.display()))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    obj_from_bytes(&bytes, path, |mtl| tobj::load_mtl(dir.join(mtl)))
}

/// Parses OBJ text already in memory as [`load_obj`] does; `path` names it
/// in errors. Material libraries are not read (materials are not used), so
/// an object is one obstacle whatever materials it names.
pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Vec<Obstacle>, String> {
    obj_from_bytes(bytes, path, |_| Ok((Vec::new(), Default::default())))
}

fn obj_from_bytes(
    bytes: &[u8],
    path: &Path,
    materials: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> Result<Vec<Obstacle>, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..tobj::LoadOptions::default()
    };
    check_obj_indices(bytes, path)?;
    let mut reader = LineCounter {
        rest: bytes,
        newlines: 0,
        line: 1,
    };
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, materials).map_err(|e| {
            format!(
                "{}:{}: cannot load OBJ file: {e}",
                path.display(),
                reader.line
            )
        })?;
    obstacles_from_models(models, path)
}

/// Checks that every face and line index of an OBJ file refers to an
/// element that exists, naming the line where one does not. tobj 4.0.5
/// does not check a relative (negative) index that reaches before the
/// first element, nor a zero texture or normal index: its arithmetic on
/// them overflows (a panic, or a wrong index that is then out of bounds).
fn check_obj_indices(bytes: &[u8], path: &Path) -> Result<(), String> {
    const KINDS: [(&str, &str); 3] = [
        ("v", "vertex"),
        ("vt", "texture coordinate"),
        ("vn", "normal"),
    ];
    let text = String::from_utf8_lossy(bytes);
    let kind_of = |line: &str| {
        let first = line.split_whitespace().next()?;
        KINDS.iter().position(|(k, _)| *k == first)
    };
    let mut totals = [0usize; 3];
    for line in text.lines() {
        if let Some(k) = kind_of(line) {
            totals[k] += 1;
        }
    }
    let mut seen = [0usize; 3];
    for (number, line) in text.lines().enumerate() {
        if let Some(k) = kind_of(line) {
            seen[k] += 1;
            continue;
        }
        let mut words = line.split_whitespace();
        if !matches!(words.next(), Some("f" | "l")) {
            continue;
        }
        for word in words {
            for (k, part) in word.split('/').enumerate().take(3) {
                let Ok(x) = part.parse::<isize>() else {
                    // Empty (`1//3`) or not a number: tobj reports it.
                    continue;
                };
                let (_, what) = KINDS[k];
                let bad = if x == 0 {
                    Some("indices start at 1".to_string())
                } else if x < 0 {
                    (x.unsigned_abs() > seen[k])
                        .then(|| format!("only {} come before this line", seen[k]))
                } else {
                    (x.unsigned_abs() > totals[k]).then(|| format!("the file has {}", totals[k]))
                };
                if let Some(why) = bad {
                    return Err(format!(
                        "{}:{}: cannot load OBJ file: {what} index {x} refers to no {what} ({why})",
                        path.display(),
                        number + 1
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A reader over bytes that knows which line it read last (tobj's errors
/// do not say).
struct LineCounter<'a> {
    rest: &'a [u8],
    newlines: usize,
    /// The line (from 1) the last read started on.
    line: usize,
}

impl std::io::Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.rest.len().min(buf.len());
        buf[..n].copy_from_slice(&self.rest[..n]);
        std::io::BufRead::consume(self, n);
        Ok(n)
    }
}

impl std::io::BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.rest)
    }

    fn consume(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        self.line = self.newlines + 1;
        self.newlines += self.rest[..n].iter().filter(|&&b| b == b'\n').count();
        self.rest = &self.rest[n..];
    }
}

fn obstacles_from_models(models: Vec<tobj::Model>, path: &Path) -> Result<Vec<Obstacle>, String> {
    let file = path
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    let mut obstacles = Vec::new();
    for m in models {
        let vertices: Vec<[f64; 3]> = m
            .mesh
            .positions
            .chunks_exact(3)
            .map(|c| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])])
            .collect();
        let triangles: Vec<[u32; 3]> = m
            .mesh
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        if triangles.is_empty() {
            continue;
        }
        obstacles.push(Obstacle::new_mesh(
            format!("{file}: {}", m.name),
            vertices,
            triangles,
        )?);
    }
    if obstacles.is_empty() {
        return Err(format!("OBJ file {} has no triangles", path.display()));
    }
    Ok(obstacles)
}
