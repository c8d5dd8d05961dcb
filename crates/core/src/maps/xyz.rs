//! XYZ text clouds: one point a line, `x y z` first (separated by spaces,
//! tabs or commas), anything after them (colour, intensity) ignored. Blank
//! lines and lines starting with `#` or `//` are skipped.

use super::{Cloud, lines};
use std::path::Path;

/// Parses XYZ bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Cloud, String> {
    let mut cloud = Cloud::default();
    for (number, _, raw) in lines(bytes) {
        let text = String::from_utf8_lossy(raw);
        let t = text.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with("//") {
            continue;
        }
        let mut words = t
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|w| !w.is_empty());
        let mut p = [0.0; 3];
        for (k, v) in p.iter_mut().enumerate() {
            let Some(w) = words.next() else {
                return Err(format!(
                    "{}:{number}: a point needs three coordinates, the line has {k}",
                    path.display()
                ));
            };
            *v = super::number(w)
                .ok_or_else(|| format!("{}:{number}: `{w}` is not a number", path.display()))?;
        }
        cloud.push(p);
    }
    if cloud.points.is_empty() && cloud.skipped == 0 {
        return Err(format!("{}: the XYZ file has no points", path.display()));
    }
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_points_and_names_bad_lines() {
        let c = parse(
            b"# scan\n1 2 3 255 0 0\n4,5,6\n\ninf 0 0\n",
            Path::new("a.xyz"),
        )
        .unwrap();
        assert_eq!(c.points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(c.skipped, 1);
        let e = parse(b"1 2 3\n1 2\n", Path::new("a.xyz")).unwrap_err();
        assert_eq!(
            e,
            "a.xyz:2: a point needs three coordinates, the line has 2"
        );
        let e = parse(b"1 2 z\n", Path::new("a.xyz")).unwrap_err();
        assert_eq!(e, "a.xyz:1: `z` is not a number");
    }
}
