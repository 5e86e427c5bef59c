//! The cli integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

mod bench_stack;
mod lab4cf_bridge_offline;
mod lab_traps;
