//! Integration tests: the library on fixtures and on the MakeHuman set in `../shared/data`,
//! and the built binary as a user runs it.
//!
//! Tests that need `../shared` call [`common::shared`]: with `CI=true` a missing folder fails
//! the test; elsewhere the test prints why it skipped and passes.

mod autolm;
mod bvh;
mod common;
mod docs;
mod fit;
mod foundation;
mod landmark_editor;
mod mapping;
mod measure;
mod pca;
mod regressor;
mod render;
mod rig;
mod robust;
mod samples;
mod script;
mod synth;
mod textured;
#[cfg(feature = "tui")]
mod tui;
