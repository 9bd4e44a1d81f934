//! Running a copy of the program that was just written.

use std::process::{Command, Output};

/// Runs `cmd` (a freshly copied program) to completion. Another test's child may still hold the copy's file open
/// for writing for a moment after `fs::copy` (the "text file busy" race of fork and exec), so a busy program is
/// retried for up to 4 s.
pub fn output_of_fresh_copy(cmd: &mut Command) -> Output {
    for _ in 0..200 {
        match cmd.output() {
            Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy => {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            other => return other.unwrap(),
        }
    }
    panic!("the copied program stayed busy for 4 s")
}
