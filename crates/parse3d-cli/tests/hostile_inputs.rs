//! Hostile inputs: headers that claim huge sizes must fail fast with a one-line error and no large allocation.
//! Each command runs in a child shell whose address space is capped (`ulimit -v`, 1.5 GiB), so an allocation of
//! what a header claims would abort the child instead of passing.

// Helpers outside #[test] functions unwrap too: a failure there is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

/// The address-space cap of the child, KiB.
const CAP_KIB: u64 = 1_536 * 1024;

/// Runs `parse3d args` under the address-space cap.
fn capped(args: &[&str]) -> Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!("ulimit -v {CAP_KIB} && exec '{}' {}", env!("CARGO_BIN_EXE_parse3d"), quoted.join(" "));
    Command::new("sh").arg("-c").arg(script).output().unwrap()
}

/// Exit 1 and one `parse3d: error:` line naming `file` and containing `needle`.
fn assert_refused(out: &Output, file: &str, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("parse3d: error:") && err.contains(file) && err.contains(needle), "{err}");
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// CRC-32 (ISO-HDLC) of PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&u32::try_from(data.len()).unwrap().to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

#[test]
fn a_png_claiming_100000_by_50000_pixels_is_refused_from_its_header() {
    let dir = tempfile::tempdir().unwrap();
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&50_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    png_chunk(&mut png, b"IHDR", &ihdr);
    png_chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    png_chunk(&mut png, b"IEND", &[]);
    let path = dir.path().join("huge.png");
    std::fs::write(&path, png).unwrap();
    let out = capped(&["align", p(&path), "-o", p(&dir.path().join("a.png"))]);
    assert_refused(&out, "huge.png", "100000x50000");
    assert!(!dir.path().join("a.png").exists());
}

#[test]
fn a_ply_header_claiming_a_billion_vertices_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (name, format) in [("bin.ply", "binary_little_endian"), ("ascii.ply", "ascii")] {
        let header = format!(
            "ply\nformat {format} 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n\
             property float z\nelement face 1000000000\nproperty list uchar int vertex_indices\nend_header\n"
        );
        let body: &[u8] = if format == "ascii" { b"0 0 0\n1 0 0\n" } else { &[0u8; 120] };
        let path = dir.path().join(name);
        std::fs::write(&path, [header.as_bytes(), body].concat()).unwrap();
        let out = capped(&["metrics", p(&path), p(&path)]);
        assert_refused(&out, name, "of 1000000000 is cut off");
    }
}

#[test]
fn a_glb_with_a_huge_buffer_length_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let json = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":1000000000000}],"bufferViews":[{"buffer":0,"byteLength":1000000000000}],"accessors":[{"bufferView":0,"componentType":5126,"count":83333333333,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;
    let mut json = json.to_vec();
    json.resize(json.len().next_multiple_of(4), b' ');
    let bin = [0u8; 16];
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = b"glTF".to_vec();
    for v in [2, total, json.len()] {
        glb.extend_from_slice(&u32::try_from(v).unwrap().to_le_bytes());
    }
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&u32::try_from(bin.len()).unwrap().to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    let path = dir.path().join("huge.glb");
    std::fs::write(&path, glb).unwrap();
    let cam = dir.path().join("cam.json");
    std::fs::write(&cam, r#"{"fx": 500, "fy": 500, "cx": 320, "cy": 240, "width": 640, "height": 480}"#).unwrap();
    let out = capped(&["render", p(&path), "--camera", p(&cam), "-o", p(&dir.path().join("d.png"))]);
    assert_refused(&out, "huge.glb", "1000000000000");
}

#[test]
fn an_npy_header_claiming_10_gb_or_more_than_2_pow_64_bytes_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (name, shape, needle) in [
        ("ten_gb.npy", "(50000, 50000)", "10000000000 data bytes"),
        ("overflow.npy", "(18446744073709551615, 3)", "more than 2^64 data bytes"),
    ] {
        let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
        let pad = (64 - (10 + header.len() + 1) % 64) % 64;
        header.push_str(&" ".repeat(pad));
        header.push('\n');
        let mut npy = b"\x93NUMPY\x01\x00".to_vec();
        npy.extend_from_slice(&u16::try_from(header.len()).unwrap().to_le_bytes());
        npy.extend_from_slice(header.as_bytes());
        let path = dir.path().join(name);
        std::fs::write(&path, npy).unwrap();
        let out = capped(&["layout-fit", "--bon", p(&path), "--cor", p(&path), "-o", p(&dir.path().join("fit"))]);
        assert_refused(&out, name, needle);
    }
}
