//! Cross-crate integration tests and real-data regression tests of parse3d; the tests are the files beside this one.
