//! CLI tests of `parse3d layout-fit`.

use std::process::Command;

use parse3d_core::npy::write_npy;
use parse3d_layout::Layout;
use parse3d_layout::formats::layout_json;
use parse3d_layout::synth_outputs::{MapStyle, Noise, render_1d, render_2d};

fn room() -> Layout {
    Layout::new(vec![[-2.0, -1.0], [-2.0, 3.0], [0.5, 3.0], [0.5, 1.5], [3.0, 1.5], [3.0, -1.0]], 1.6, 1.1).unwrap()
}

fn parse3d() -> Command {
    Command::new(env!("CARGO_BIN_EXE_parse3d"))
}

#[test]
fn fits_1d_outputs_and_writes_the_layout() {
    let dir = tempfile::tempdir().unwrap();
    let out = render_1d(&room(), 512, &Noise::clean()).unwrap();
    let (bon, cor) = (dir.path().join("bon.npy"), dir.path().join("cor.npy"));
    write_npy(&bon, &[2, 512], &out.bon).unwrap();
    write_npy(&cor, &[1, 512], &out.cor).unwrap();
    let o = dir.path().join("out");
    let run = parse3d()
        .args(["layout-fit", "--bon"])
        .arg(&bon)
        .arg("--cor")
        .arg(&cor)
        .args(["--camera-height", "1.6", "-o"])
        .arg(&o)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let fitted = layout_json::read(&o.join("layout.json")).unwrap();
    assert_eq!(fitted.wall_count(), 6);
    assert!((fitted.floor_area_m2() - room().floor_area_m2()).abs() < 0.5);
}

#[test]
fn fits_2d_maps_in_cuboid_mode() {
    let dir = tempfile::tempdir().unwrap();
    let maps = render_2d(&room(), 256, 128, &MapStyle::default(), &Noise::clean()).unwrap();
    let (e, k) = (dir.path().join("edges.npy"), dir.path().join("corners.npy"));
    write_npy(&e, &[3, 128, 256], &maps.edges).unwrap();
    write_npy(&k, &[1, 128, 256], &maps.corners).unwrap();
    let o = dir.path().join("out");
    let run = parse3d()
        .args(["layout-fit", "--mode", "cuboid", "--edges"])
        .arg(&e)
        .arg("--corners")
        .arg(&k)
        .arg("-o")
        .arg(&o)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(layout_json::read(&o.join("layout.json")).unwrap().wall_count(), 4);
}

#[test]
fn mismatched_widths_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let (bon, cor) = (dir.path().join("bon.npy"), dir.path().join("cor.npy"));
    write_npy(&bon, &[2, 512], &vec![0.3; 1024]).unwrap();
    write_npy(&cor, &[256], &vec![0.0; 256]).unwrap();
    let run = parse3d()
        .args(["layout-fit", "--bon"])
        .arg(&bon)
        .arg("--cor")
        .arg(&cor)
        .arg("-o")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("cor"), "{err}");
    let run = parse3d().args(["layout-fit", "--mode", "box", "-o"]).arg(dir.path()).output().unwrap();
    assert_eq!(run.status.code(), Some(1));
}
