//! PCD (the Point Cloud Library's format), version 0.7 and older:
//! `DATA ascii`, `binary` and `binary_compressed` (LZF).
//!
//! The header (`VERSION`, `FIELDS`, `SIZE`, `TYPE`, `COUNT`, `WIDTH`,
//! `HEIGHT`, `VIEWPOINT`, `POINTS`, `DATA`) says how each point is laid
//! out; the reader takes the fields `x`, `y`, `z`. `binary` stores points
//! one after the other; `binary_compressed` stores a compressed and an
//! uncompressed size (`u32`, little-endian) and LZF data that, once
//! decompressed, holds each field for all points in turn. The viewpoint is
//! the sensor's pose and, as in PCL, is not applied to the points.

use super::{Bytes, Cloud, MAX_COUNT, Scalar, lines};
use std::path::Path;

struct Field {
    name: String,
    kind: Scalar,
    count: usize,
}

/// The header's lines as read: (line, values) per key.
#[derive(Default)]
struct RawHeader {
    names: Option<(usize, Vec<String>)>,
    sizes: Option<(usize, Vec<String>)>,
    types: Option<(usize, Vec<String>)>,
    counts: Option<(usize, Vec<String>)>,
    width: Option<u64>,
    height: u64,
    points: Option<(usize, u64)>,
    /// The DATA line, its kind, and the offset of the data.
    data: (usize, String, usize),
}

/// What the data holds and where.
struct Header {
    fields: Vec<Field>,
    /// The fields holding x, y and z.
    axes: [usize; 3],
    points: usize,
    data_line: usize,
    kind: String,
    body: usize,
}

fn read_header_lines(bytes: &[u8], path: &Path) -> Result<RawHeader, String> {
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    let mut names: Option<(usize, Vec<String>)> = None;
    let mut sizes: Option<(usize, Vec<String>)> = None;
    let mut types: Option<(usize, Vec<String>)> = None;
    let mut counts: Option<(usize, Vec<String>)> = None;
    let mut width: Option<u64> = None;
    let mut height: u64 = 1;
    let mut points: Option<(usize, u64)> = None;
    let mut data = None;
    let mut last = 0;
    for (number, at, raw) in lines(bytes) {
        last = number;
        let text = String::from_utf8_lossy(raw);
        let text = text.split('#').next().unwrap_or("");
        let words: Vec<&str> = text.split_whitespace().collect();
        let Some((key, rest)) = words.split_first() else {
            continue;
        };
        let list = || Some((number, rest.iter().map(|s| s.to_string()).collect()));
        let count = |what: &str| -> Result<u64, String> {
            match rest {
                [n] => n
                    .parse::<u64>()
                    .ok()
                    .filter(|&c| c <= MAX_COUNT)
                    .ok_or_else(|| err(number, format!("bad {what} `{n}`"))),
                _ => Err(err(number, format!("{key} needs one number"))),
            }
        };
        match key.to_ascii_uppercase().as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = list(),
            "SIZE" => sizes = list(),
            "TYPE" => types = list(),
            "COUNT" => counts = list(),
            "WIDTH" => width = Some(count("width")?),
            "HEIGHT" => height = count("height")?,
            "POINTS" => points = Some((number, count("point count")?)),
            "DATA" => {
                let kind = rest.first().copied().unwrap_or("");
                data = Some((number, kind.to_ascii_lowercase(), at + raw.len()));
                break;
            }
            _ => return Err(err(number, format!("unknown PCD header key `{key}`"))),
        }
    }
    let Some(data) = data else {
        return Err(err(last.max(1), "the header has no `DATA` line".into()));
    };
    Ok(RawHeader {
        names,
        sizes,
        types,
        counts,
        width,
        height,
        points,
        data,
    })
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, String> {
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    let RawHeader {
        names,
        sizes,
        types,
        counts,
        width,
        height,
        points,
        data: (data_line, data_kind, body),
    } = read_header_lines(bytes, path)?;
    let (names_line, names) =
        names.ok_or_else(|| err(data_line, "the header has no `FIELDS` line".into()))?;
    let n_fields = names.len();
    let per_field = |v: Option<(usize, Vec<String>)>, what: &str, default: Option<&str>| match v {
        Some((line, v)) if v.len() == n_fields => Ok((line, v)),
        Some((line, v)) => Err(err(
            line,
            format!("{what} lists {} values for {n_fields} fields", v.len()),
        )),
        None => match default {
            Some(d) => Ok((names_line, vec![d.to_string(); n_fields])),
            None => Err(err(data_line, format!("the header has no `{what}` line"))),
        },
    };
    let (size_line, sizes) = per_field(sizes, "SIZE", None)?;
    let (type_line, types) = per_field(types, "TYPE", None)?;
    let (count_line, counts) = per_field(counts, "COUNT", Some("1"))?;
    let mut fields = Vec::with_capacity(n_fields);
    for i in 0..n_fields {
        let size: usize = sizes[i]
            .parse()
            .map_err(|_| err(size_line, format!("bad size `{}`", sizes[i])))?;
        let kind = match (types[i].to_ascii_uppercase().as_str(), size) {
            ("F", 4) => Scalar::F32,
            ("F", 8) => Scalar::F64,
            ("I", 1) => Scalar::I8,
            ("I", 2) => Scalar::I16,
            ("I", 4) => Scalar::I32,
            ("I", 8) => Scalar::I64,
            ("U", 1) => Scalar::U8,
            ("U", 2) => Scalar::U16,
            ("U", 4) => Scalar::U32,
            ("U", 8) => Scalar::U64,
            (t, s) => {
                return Err(err(
                    type_line,
                    format!(
                        "field `{}` has type {t} of size {s}, which PCD does not have",
                        names[i]
                    ),
                ));
            }
        };
        let count: usize = counts[i]
            .parse()
            .ok()
            .filter(|c| (1..=1 << 20).contains(c))
            .ok_or_else(|| err(count_line, format!("bad count `{}`", counts[i])))?;
        fields.push(Field {
            name: names[i].clone(),
            kind,
            count,
        });
    }
    let mut axes = [0; 3];
    for (k, a) in ["x", "y", "z"].iter().enumerate() {
        axes[k] = fields
            .iter()
            .position(|f| f.name == *a)
            .ok_or_else(|| err(names_line, format!("no field `{a}` among the FIELDS")))?;
    }
    let n = match (points, width) {
        (Some((_, p)), _) => p,
        (None, Some(w)) => w.saturating_mul(height),
        (None, None) => {
            return Err(err(
                data_line,
                "the header has neither POINTS nor WIDTH".into(),
            ));
        }
    };
    if let (Some((line, p)), Some(w)) = (points, width)
        && p != w.saturating_mul(height)
    {
        return Err(err(
            line,
            format!("POINTS {p} is not WIDTH × HEIGHT = {w} × {height}"),
        ));
    }
    Ok(Header {
        fields,
        axes,
        points: n as usize,
        data_line,
        kind: data_kind,
        body,
    })
}

/// Parses PCD bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Cloud, String> {
    let h = parse_header(bytes, path)?;
    match h.kind.as_str() {
        "ascii" => read_ascii(bytes, path, &h),
        "binary" => read_binary(bytes, path, &h),
        "binary_compressed" => read_compressed(bytes, path, &h),
        other => Err(format!(
            "{}:{}: unknown DATA `{other}` (known: ascii, binary, binary_compressed)",
            path.display(),
            h.data_line
        )),
    }
}

fn read_ascii(bytes: &[u8], path: &Path, h: &Header) -> Result<Cloud, String> {
    let err = |line: usize, m: String| format!("{}:{line}: {m}", path.display());
    let (fields, axes, n, data_line, body) = (&h.fields, &h.axes, h.points, h.data_line, h.body);
    let mut cloud = Cloud::default();
    let total: usize = fields.iter().map(|f| f.count).sum();
    // The first value of each field in a point's row.
    let mut offsets = Vec::with_capacity(fields.len());
    let mut o = 0;
    for f in fields {
        offsets.push(o);
        o += f.count;
    }
    let mut read = 0;
    for (number, _, raw) in lines(&bytes[body..]) {
        let number = number + data_line;
        let text = String::from_utf8_lossy(raw);
        let words: Vec<&str> = text.split_whitespace().collect();
        if words.is_empty() {
            continue;
        }
        if read == n {
            return Err(err(number, format!("more points than the {n} announced")));
        }
        if words.len() != total {
            return Err(err(
                number,
                format!("{} values where each point has {total}", words.len()),
            ));
        }
        let mut p = [0.0; 3];
        for (a, &f) in axes.iter().enumerate() {
            let w = words[offsets[f]];
            p[a] = super::number(w).ok_or_else(|| err(number, format!("`{w}` is not a number")))?;
        }
        cloud.push(p);
        read += 1;
    }
    if read < n {
        return Err(err(
            data_line,
            format!("the file ends after {read} of the {n} points announced"),
        ));
    }
    Ok(cloud)
}

fn read_binary(bytes: &[u8], path: &Path, h: &Header) -> Result<Cloud, String> {
    let (fields, axes, n, body) = (&h.fields, &h.axes, h.points, h.body);
    let mut cloud = Cloud::default();
    let stride: usize = fields.iter().map(|f| f.kind.size() * f.count).sum();
    let offsets = byte_offsets(fields);
    let needed = n as u64 * stride as u64;
    let have = (bytes.len() - body) as u64;
    if have < needed {
        return Err(format!(
            "{}: byte {}: the file ends inside point {} of {n} ({needed} bytes of points needed from byte {body}, {have} there)",
            path.display(),
            bytes.len(),
            have / stride.max(1) as u64
        ));
    }
    cloud.points.reserve(n);
    for i in 0..n {
        let row = &bytes[body + i * stride..body + (i + 1) * stride];
        let mut p = [0.0; 3];
        for (a, &f) in axes.iter().enumerate() {
            let k = fields[f].kind;
            p[a] = k.decode(&row[offsets[f]..offsets[f] + k.size()], true);
        }
        cloud.push(p);
    }
    Ok(cloud)
}

fn read_compressed(bytes: &[u8], path: &Path, h: &Header) -> Result<Cloud, String> {
    let (fields, axes, n, body) = (&h.fields, &h.axes, h.points, h.body);
    let n_fields = fields.len();
    let mut cloud = Cloud::default();
    let mut r = Bytes::new(bytes, body, path);
    let compressed = r.u32_le("the compressed size")? as usize;
    let size = r.u32_le("the uncompressed size")? as usize;
    let stride: usize = fields.iter().map(|f| f.kind.size() * f.count).sum();
    if size as u64 != n as u64 * stride as u64 {
        return Err(format!(
            "{}: byte {}: the uncompressed size {size} is not {n} points × {stride} bytes",
            path.display(),
            body + 4
        ));
    }
    let start = r.pos;
    let input = r.take(compressed, "the compressed data")?;
    let raw = lzf_decompress(input, size).map_err(|(at, m)| {
        format!(
            "{}: byte {}: corrupt LZF data: {m}",
            path.display(),
            start + at
        )
    })?;
    // Field-major: field f's values for all points, in turn.
    let mut block = Vec::with_capacity(n_fields);
    let mut o = 0;
    for f in fields {
        block.push(o);
        o += f.kind.size() * f.count * n;
    }
    cloud.points.reserve(n);
    for i in 0..n {
        let mut p = [0.0; 3];
        for (a, &f) in axes.iter().enumerate() {
            let k = fields[f].kind;
            let at = block[f] + i * k.size() * fields[f].count;
            p[a] = k.decode(&raw[at..at + k.size()], true);
        }
        cloud.push(p);
    }
    Ok(cloud)
}

fn byte_offsets(fields: &[Field]) -> Vec<usize> {
    let mut out = Vec::with_capacity(fields.len());
    let mut o = 0;
    for f in fields {
        out.push(o);
        o += f.kind.size() * f.count;
    }
    out
}

/// LZF decompression (liblzf's format, as PCL writes it) to exactly `size`
/// bytes. Errors give the offset in `input` and what is wrong.
pub fn lzf_decompress(input: &[u8], size: usize) -> Result<Vec<u8>, (usize, String)> {
    // Never more than the data can hold (LZF expands at most ~100 times).
    let mut out = Vec::with_capacity(size.min(input.len().saturating_mul(8)));
    let mut i = 0;
    while i < input.len() {
        let at = i;
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            if i + len > input.len() {
                return Err((
                    at,
                    format!("a literal run of {len} bytes passes the end of the data"),
                ));
            }
            if out.len() + len > size {
                return Err((
                    at,
                    format!("the output grows beyond the {size} bytes announced"),
                ));
            }
            out.extend_from_slice(&input[i..i + len]);
            i += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                let Some(&b) = input.get(i) else {
                    return Err((at, "a back reference is cut off".into()));
                };
                len += b as usize;
                i += 1;
            }
            let Some(&low) = input.get(i) else {
                return Err((at, "a back reference is cut off".into()));
            };
            i += 1;
            let back = ((ctrl & 0x1f) << 8) + low as usize + 1;
            len += 2;
            if back > out.len() {
                return Err((
                    at,
                    format!("a back reference reaches {back} bytes back, before the start"),
                ));
            }
            if out.len() + len > size {
                return Err((
                    at,
                    format!("the output grows beyond the {size} bytes announced"),
                ));
            }
            let from = out.len() - back;
            for k in 0..len {
                let b = out[from + k];
                out.push(b);
            }
        }
    }
    if out.len() != size {
        return Err((
            input.len(),
            format!(
                "the data decompresses to {} bytes, not the {size} announced",
                out.len()
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n";

    #[test]
    fn ascii_skips_and_counts_nan() {
        let text = format!("{HEAD}DATA ascii\n1 2 3\nnan nan nan\n4 5 6\n");
        let c = parse(text.as_bytes(), Path::new("s.pcd")).unwrap();
        assert_eq!(c.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(c.skipped, 1);
        let e = parse(
            format!("{HEAD}DATA ascii\n1 2 3\n4 5\n").as_bytes(),
            Path::new("s.pcd"),
        )
        .unwrap_err();
        assert!(
            e.starts_with("s.pcd:13: 2 values where each point has 3"),
            "{e}"
        );
        let e = parse(
            format!("{HEAD}DATA ascii\n1 2 3\n").as_bytes(),
            Path::new("s.pcd"),
        )
        .unwrap_err();
        assert!(
            e.contains("s.pcd:11: the file ends after 1 of the 3 points"),
            "{e}"
        );
    }

    #[test]
    fn lzf_literals_and_back_references() {
        // "abcabcabc": literal "abc", then a back reference of 6 bytes 3 back.
        let data = [2, b'a', b'b', b'c', (4 << 5), 2];
        assert_eq!(lzf_decompress(&data, 9).unwrap(), b"abcabcabc");
        assert!(lzf_decompress(&data, 8).is_err());
        let e = lzf_decompress(&[(1 << 5), 9], 3).unwrap_err();
        assert_eq!(e.0, 0);
        assert!(e.1.contains("before the start"), "{}", e.1);
    }
}
