//! Writes a large scene for measuring the 3D view's frame time: a wavy
//! terrain of about `TRIANGLES` triangles as an OBJ file, and a problem
//! that flies over it.
//!
//! ```sh
//! cargo run --release -p quadplan-viewer --example big_scene -- /tmp/big 1000000
//! quadplan /tmp/big/big.toml --bench-frames 120
//! ```

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "big-scene".into()));
    let triangles: usize = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let n = ((triangles as f64 / 2.0).sqrt().ceil() as usize).max(1);
    std::fs::create_dir_all(&dir)?;
    let size = 8.0;
    let mut obj = String::with_capacity(n * n * 60);
    obj.push_str("o terrain\n");
    for j in 0..=n {
        for i in 0..=n {
            let x = size * i as f64 / n as f64;
            let y = size * j as f64 / n as f64;
            let z = 0.25 + 0.2 * (1.7 * x).sin() * (1.3 * y).cos();
            let _ = writeln!(obj, "v {x:.5} {y:.5} {z:.5}");
        }
    }
    let at = |i: usize, j: usize| j * (n + 1) + i + 1;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            let _ = writeln!(obj, "f {a} {b} {c}\nf {a} {c} {d}");
        }
    }
    std::fs::write(dir.join("big.obj"), obj)?;
    let toml = format!(
        "# {} triangles of terrain.\nname = \"terrain of {} triangles\"\n\n[start]\nposition = [1.0, 1.0, 1.5]\n\n[goal]\nposition = [7.0, 7.0, 1.5]\n\n[scene]\nfile = \"big.obj\"\nbounds = {{ min = [-0.5, -0.5, -0.5], max = [8.5, 8.5, 3.0] }}\n",
        2 * n * n,
        2 * n * n
    );
    std::fs::write(dir.join("big.toml"), toml)?;
    println!(
        "{} triangles in {}",
        2 * n * n,
        dir.join("big.obj").display()
    );
    Ok(())
}
