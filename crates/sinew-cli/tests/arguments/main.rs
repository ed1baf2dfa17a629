//! The command line's arguments and inputs: hostile files refused with located errors,
//! pose specs (`--pose`), `sample`'s output formats. One binary.

#[path = "../support/run.rs"]
mod run;

mod hostile;
mod layers;
mod sample_formats;
