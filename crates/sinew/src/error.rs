//! Errors the jobs report when their inputs do not fit together.

use thiserror::Error;

/// A job's inputs do not fit together (checked once, before the job runs).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum JobError {
    /// A buffer has the wrong number of elements.
    #[error("{what}: expected {expected} elements, got {got}")]
    Length {
        /// Which buffer.
        what: &'static str,
        /// What the job needs.
        expected: usize,
        /// What it was given.
        got: usize,
    },
    /// An index in the input points past the end of what it indexes.
    #[error("{what}: index {index} out of range (len {len})")]
    Index {
        /// Which index.
        what: &'static str,
        /// The offending value.
        index: usize,
        /// The length of what it indexes.
        len: usize,
    },
    /// Bones that must form a chain do not: `bone` does not descend from `ancestor`.
    #[error("{what}: bone {bone} does not descend from bone {ancestor}")]
    NotInChain {
        /// Which joints and what the chain must be.
        what: &'static str,
        /// The joint that should descend.
        bone: usize,
        /// The joint it should descend from.
        ancestor: usize,
    },
    /// A handle (mixer, frame, crowd instance) was made for another rig than the one given.
    #[error("{what} was made for another rig")]
    WrongRig {
        /// Which handle.
        what: &'static str,
    },
    /// A numeric parameter is out of its range (not finite, or outside what the job takes).
    #[error("{what}: got {value}")]
    Value {
        /// Which parameter and what it must be.
        what: &'static str,
        /// The offending value.
        value: f32,
    },
}

/// Checks that a buffer has the length a job needs.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), JobError> {
    if expected == got {
        Ok(())
    } else {
        Err(JobError::Length {
            what,
            expected,
            got,
        })
    }
}
