//! The image files of a batch and their output folder names.
//!
//! An argument is a file (taken as it is), a folder (its `.png`, `.jpg` and
//! `.jpeg` files, sorted, not recursive), or a name whose last component
//! holds `*` (any run of characters) or `?` (one character), matched against
//! the file names of its folder. Every other character of a pattern, `[`,
//! `]`, `{` and `}` included, matches itself.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

pub use parse3d_infer::result_files::output_names;

use globset::{GlobBuilder, GlobMatcher};
use parse3d_core::CoreError;

/// The image files named by `args` (see the module docs), in argument order.
///
/// # Errors
/// [`CoreError::InvalidParameter`] naming the argument when a folder holds no
/// image or a pattern matches no file.
pub fn collect_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>, CoreError> {
    let mut out = Vec::new();
    for a in args {
        let name = a.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if a.is_dir() {
            let before = out.len();
            out.extend(list_dir(a, &|n| is_image_name(n)));
            if out.len() == before {
                return Err(CoreError::invalid(a.display().to_string(), "folder holds no .png, .jpg or .jpeg file"));
            }
        } else if name.contains('*') || name.contains('?') {
            let dir = match a.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let matcher = name_matcher(&name).map_err(|e| CoreError::invalid(a.display().to_string(), e))?;
            let before = out.len();
            out.extend(list_dir(&dir, &|n| matcher.is_match(n)));
            if out.len() == before {
                return Err(CoreError::invalid(a.display().to_string(), "pattern matches no file"));
            }
        } else {
            out.push(a.clone());
        }
    }
    Ok(out)
}

/// A matcher of one file-name pattern in which only `*` and `?` are special.
fn name_matcher(pattern: &str) -> Result<GlobMatcher, String> {
    let mut glob = String::with_capacity(pattern.len());
    let mut buf = [0u8; 4];
    for c in pattern.chars() {
        match c {
            '*' | '?' => glob.push(c),
            _ => glob.push_str(&globset::escape(c.encode_utf8(&mut buf))),
        }
    }
    let built = GlobBuilder::new(&glob).literal_separator(true).backslash_escape(false).build();
    built.map(|g| g.compile_matcher()).map_err(|e| format!("not a file-name pattern: {e}"))
}

fn is_image_name(n: &str) -> bool {
    let l = n.to_ascii_lowercase();
    l.ends_with(".png") || l.ends_with(".jpg") || l.ends_with(".jpeg")
}

/// The files of `dir` whose names `keep` accepts, sorted; none when `dir`
/// cannot be read.
fn list_dir(dir: &Path, keep: &dyn Fn(&str) -> bool) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.file_name().and_then(|n| n.to_str()).is_some_and(keep))
        .collect();
    v.sort();
    v
}

/// One line for each input whose output folder is not its stem (a stem that
/// an earlier input has): which input goes where, and which input holds the
/// plain stem, so a user can tell `x/` from `x-2/`.
pub fn renamed_notes(inputs: &[PathBuf], names: &[String], output: &Path) -> Vec<String> {
    let mut first = HashMap::<String, &Path>::new();
    let mut notes = Vec::new();
    for (p, name) in inputs.iter().zip(names) {
        let stem = p.file_stem().map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
        if *name == stem {
            first.entry(stem).or_insert(p.as_path());
            continue;
        }
        let holder = first
            .get(&stem)
            .map_or_else(String::new, |q| format!(", {} -> {}", q.display(), output.join(&stem).display()));
        notes.push(format!("{} -> {} (stem {stem} taken{holder})", p.display(), output.join(name).display()));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matches(pattern: &str, name: &str) -> bool {
        name_matcher(pattern).unwrap().is_match(name)
    }

    #[test]
    fn pattern_known_answers() {
        assert!(matches("*.png", "a.png"));
        assert!(matches("pano_?b*.jpg", "pano_xbyz.jpg"));
        assert!(!matches("*.png", "a.jpg"));
        assert!(matches("*", ""));
        assert!(!matches("a?", "a"));
        assert!(matches("*.png", ".hidden.png"));
    }

    #[test]
    fn only_star_and_question_mark_are_special() {
        assert!(matches("scan[1]_*.png", "scan[1]_a.png"));
        assert!(!matches("scan[1]_*.png", "scan1_a.png"));
        assert!(matches("{a,b}*", "{a,b}.png"));
        assert!(!matches("{a,b}*", "a.png"));
        assert!(matches(r"a\*", r"a\b"));
    }

    #[test]
    fn output_names_are_unique() {
        let n = output_names(&[PathBuf::from("a/x.png"), PathBuf::from("b/x.jpg"), PathBuf::from("y.png")]);
        assert_eq!(n, vec!["x", "x-2", "y"]);
        let inputs = [PathBuf::from("a/x.png"), PathBuf::from("b/x.jpg"), PathBuf::from("y.png")];
        let notes = renamed_notes(&inputs, &n, Path::new("out"));
        assert_eq!(notes, vec!["b/x.jpg -> out/x-2 (stem x taken, a/x.png -> out/x)".to_string()]);
    }

    #[test]
    fn inputs_from_folders_and_patterns() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["b.png", "a.JPG", "c.txt"] {
            std::fs::write(dir.path().join(n), b"x").unwrap();
        }
        let v = collect_inputs(&[dir.path().to_path_buf()]).unwrap();
        assert_eq!(v.len(), 2);
        assert!(v[0].ends_with("a.JPG"));
        let v = collect_inputs(&[dir.path().join("*.png")]).unwrap();
        assert_eq!(v, vec![dir.path().join("b.png")]);
        let e = collect_inputs(&[dir.path().join("*.gif")]).unwrap_err().to_string();
        assert!(e.contains("pattern matches no file"), "{e}");
        let empty = tempfile::tempdir().unwrap();
        assert!(collect_inputs(&[empty.path().to_path_buf()]).is_err());
        let file = dir.path().join("not-there.png");
        assert_eq!(collect_inputs(std::slice::from_ref(&file)).unwrap(), vec![file]);
    }
}
