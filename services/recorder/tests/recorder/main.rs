//! The recorder integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

mod common;
mod record_run;
mod signals;
