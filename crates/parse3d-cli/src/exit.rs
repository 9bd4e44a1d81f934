//! Exit statuses: 0 success, 1 failure, 2 usage (clap), 3 a batch in which
//! some inputs failed and the others were done, 130 a batch stopped by Ctrl-C.

/// A batch that partly failed: the other inputs were done. `main` prints it
/// as the last line and exits with [`PARTIAL_FAILURE`].
#[derive(Debug)]
pub struct PartialFailure(pub String);

impl std::fmt::Display for PartialFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PartialFailure {}

/// The exit status of a batch that partly failed.
pub const PARTIAL_FAILURE: i32 = 3;

/// The outcome of an evaluation of `total` prediction/ground-truth pairs of
/// which `failed` could not be evaluated: `Ok` when none failed, a failure
/// when all did, else a [`PartialFailure`].
///
/// # Errors
/// As above.
pub fn pairs_outcome(total: usize, failed: usize) -> anyhow::Result<()> {
    if failed == total {
        anyhow::bail!("none of the {failed} pairs could be evaluated");
    }
    if failed > 0 {
        return Err(PartialFailure(format!("{failed} of {total} pairs could not be evaluated")).into());
    }
    Ok(())
}

/// A batch stopped by Ctrl-C after finishing the inputs in hand; the message says what was done. `main` prints
/// it as the last line and exits with [`INTERRUPTED`].
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// The exit status of a batch stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const INTERRUPTED: i32 = 130;

/// The exit status of `err`: [`PARTIAL_FAILURE`] for a [`PartialFailure`], [`INTERRUPTED`] for an
/// [`Interrupted`], else 1.
pub fn status_of(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<PartialFailure>().is_some() {
        PARTIAL_FAILURE
    } else if err.downcast_ref::<Interrupted>().is_some() {
        INTERRUPTED
    } else {
        1
    }
}

/// `err` and its causes on one line, `: `-separated, leaving out a cause whose
/// text the line already holds (an I/O error's message that its wrapper
/// repeats, a file name given twice).
pub fn one_line(err: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in err.chain() {
        let s = cause.to_string();
        if msg.contains(&s) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&s);
    }
    msg.replace('\n', " ")
}

/// The message of one failed input of a batch: `input: error`, or the error
/// alone when it names the input already.
pub fn input_error(input: &std::path::Path, err: &dyn std::fmt::Display) -> String {
    let (name, msg) = (input.display().to_string(), err.to_string().replace('\n', " "));
    if msg.contains(&name) { msg } else { format!("{name}: {msg}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_are_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory (os error 2)");
        let err = anyhow::Error::new(io).context("m.onnx: No such file or directory (os error 2)");
        assert_eq!(one_line(&err), "m.onnx: No such file or directory (os error 2)");
        let err = anyhow::anyhow!("inner").context("outer");
        assert_eq!(one_line(&err), "outer: inner");
        assert_eq!(status_of(&err), 1);
        assert_eq!(status_of(&PartialFailure("1 of 2".into()).into()), PARTIAL_FAILURE);
    }

    #[test]
    fn an_input_is_named_once() {
        let p = std::path::Path::new("a/x.png");
        assert_eq!(input_error(p, &"a/x.png: not a PNG"), "a/x.png: not a PNG");
        assert_eq!(input_error(p, &"panorama: 64 x 48"), "a/x.png: panorama: 64 x 48");
    }
}
