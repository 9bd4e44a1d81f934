use parse3d_core::testdata::shared_data;

use super::*;

/// A one-sequence file: one primitive (3 steps), written as Torch7 would.
fn one_sequence() -> String {
    sequence_with_end(&[0.0, 0.0, 1.0])
}

fn sequence_with_end(end: &[f64]) -> String {
    let mut s = String::from("3\n1\n1\n1\n1\n3\n2\n7\n");
    let field = |s: &mut String, name: &str, idx: usize, vals: &[f64]| {
        s.push_str(&format!("2\n{}\n{name}\n3\n{idx}\n{}\n", name.len(), vals.len()));
        for (i, v) in vals.iter().enumerate() {
            s.push_str(&format!("1\n{}\n1\n{v}\n", i + 1));
        }
    };
    field(&mut s, "x_vals", 3, &[0.5, -0.25, 1.0]);
    field(&mut s, "y_vals", 4, &[0.1, 0.2, 0.3]);
    field(&mut s, "r_vals", 5, &[0.0, 0.0, 0.0]);
    field(&mut s, "rs_vals", 6, &[1.0, 0.0, 0.0]);
    field(&mut s, "s_vals", 7, &[0.0, 0.0, 0.0]);
    field(&mut s, "e_vals", 8, end);
    s.push_str("2\n3\nstr\n2\n1\nc\n");
    s
}

#[test]
fn known_bytes_read_back() {
    let top = parse_t7(one_sequence().as_bytes(), "t").unwrap();
    let seqs = sequences(&top, "t").unwrap();
    assert_eq!(seqs.len(), 1);
    let s = &seqs[0];
    assert_eq!((s.len(), s.primitives()), (3, 1));
    assert_eq!(s.size, vec![0.5, -0.25, 1.0]);
    assert_eq!(s.translation, vec![0.1, 0.2, 0.3]);
    assert_eq!(s.end, vec![0.0, 0.0, 1.0]);
    assert_eq!(s.label.as_deref(), Some("c"));
}

#[test]
fn scalars_strings_with_newlines_and_references() {
    let v = parse_t7(b"3\n1\n3\n1\n1\n2\n3\na\nb\n1\n2\n5\n1\n1\n3\n3\n3\n1\n1\n1\n0\n", "t").unwrap();
    assert_eq!(v.get(&T7Value::Number(1.0)), Some(&T7Value::Str("a\nb".into())));
    assert_eq!(v.get(&T7Value::Number(2.0)), Some(&T7Value::Bool(true)));
    assert_eq!(v.get(&T7Value::Number(3.0)), Some(&T7Value::Table(vec![(T7Value::Number(1.0), T7Value::Nil)])));
    // A table index seen before refers to that table.
    let v = parse_t7(b"3\n1\n2\n1\n1\n3\n2\n0\n1\n2\n3\n2\n", "t").unwrap();
    assert_eq!(v.get(&T7Value::Number(2.0)), Some(&T7Value::Table(vec![])));
    assert_eq!(parse_t7(b"1\n-inf\n", "t").unwrap(), T7Value::Number(f64::NEG_INFINITY));
}

#[test]
fn other_types_and_truncation_are_typed_errors() {
    let full = one_sequence();
    for cut in [1, full.len() / 3, full.len() - 3] {
        let e = parse_t7(&full.as_bytes()[..cut], "t").unwrap_err();
        assert!(matches!(e, PrimitivesError::Torch7 { .. }) && e.to_string().contains("truncated"), "{cut}: {e}");
    }
    // Binary t7 starts with a little-endian int32 type id.
    let e = parse_t7(&[3, 0, 0, 0, 1, 0, 0, 0, 0xff, 0xfe], "t").unwrap_err().to_string();
    assert!(e.contains("not Torch7 ASCII"), "{e}");
    let e = parse_t7(b"ply\nformat ascii 1.0\n", "t").unwrap_err().to_string();
    assert!(e.contains("not Torch7 ASCII"), "{e}");
    let e = parse_t7(b"4\n1\n3\nV 1\n17\ntorch.FloatTensor\n", "t").unwrap_err().to_string();
    assert!(e.contains("Torch class object"), "{e}");
    let deep = "3\n1\n1\n1\n1\n".repeat(100);
    assert!(parse_t7(deep.as_bytes(), "t").unwrap_err().to_string().contains("nested deeper"));
    // Valid Torch7 but not sequences.
    let e = sequences(&parse_t7(b"1\n2.5\n", "t").unwrap(), "t").unwrap_err().to_string();
    assert!(e.contains("not a table of 3D-PRNN sequences"), "{e}");
    let short = sequence_with_end(&[0.0, 1.0]);
    let e = sequences(&parse_t7(short.as_bytes(), "t").unwrap(), "t").unwrap_err().to_string();
    assert!(e.contains("expected equal multiples of 3"), "{e}");
}

#[test]
fn shared_ground_truth_sequences() {
    let Some(dir) = shared_data("primitives") else { return };
    let seqs = read_sequences(&dir.join("3dprnn_prim_rnn_batch_nz_all_val.t7")).unwrap();
    assert_eq!(seqs.len(), 1850);
    for s in &seqs {
        assert!((1..=11).contains(&s.primitives()), "{}", s.len());
        // The end token marks exactly the last step.
        assert_eq!(s.end.iter().filter(|&&e| e > 0.5).count(), 1);
        assert!(s.end[s.len() - 1] > 0.5);
        assert!(s.size.iter().chain(&s.translation).all(|v| v.is_finite()));
        // One rotation-axis flag per primitive at most.
        for p in s.rotation_axis.chunks(3) {
            assert!(p.iter().filter(|&&f| f > 0.5).count() <= 1);
        }
    }
}
