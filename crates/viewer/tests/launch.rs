//! The app started where it cannot open a window says so plainly and points
//! to the command line, rather than passing on winit's error.

#[cfg(all(unix, not(target_os = "macos")))]
#[test]
fn without_a_display_the_app_says_so_and_points_to_the_cli() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadplan"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("the app runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("quadplan: no display to open a window on"),
        "{err}"
    );
    assert!(
        err.contains("quadplan-cli plan assets/problems/wall.toml"),
        "{err}"
    );
    assert!(!err.contains("WAYLAND_SOCKET"), "winit's message: {err}");
}
