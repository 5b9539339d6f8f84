//! populace: mass-produce game-ready humanoid characters from a handful of examples.
//!
//! The method is the 2007 thesis *Procedural Character Generation*: fit one rigged reference
//! to every example (normalize), run PCA over the fitted models (analyze), map intuitive
//! parameters to components (map), and synthesize new rigged bodies (synthesize).
//!
//! Crate map:
//! - [`geom`]: nalgebra aliases, tolerances, the thesis's rotation and stretch matrices.
//! - [`mesh`]: [`mesh::Mesh`] (positions, triangles, kept polygons), `validate()`, topology.
//! - [`rig`]: skeleton, skin weights, poses (the thesis's bone operations), LBS, clips.
//! - [`landmarks`]: landmarks, contours, annotations; contour planes; automatic placement and hand editing (`landmarks::auto`).
//! - [`mapping`]: intuitive parameters to components: the thesis's GA, the constrained mapping, artistic parameters.
//! - [`measure`]: anthropometric measurements (stature, lengths, tape-measure girths, mass, BMI).
//! - [`model`]: a mesh with its rig, clips, landmarks and morph targets; a textured file's vertex layout (split at UV seams, welded in the mesh) and look (materials, textures, images).
//! - [`io`]: OBJ, glTF/GLB, X3D, the landmarks sidecar; crash-safe writes.
//! - [`bvh`]: closest points and ray hits on triangle meshes.
//! - [`fit`]: the normalizer: similarity + skeleton fit (Powell), mesh fit, back to rest pose.
//! - [`synth`]: synthesis from coordinates, rigged by the joint regressor; random draws; the shape-space model.
//! - [`batch`]: batch specs (random draws, grids, lists), member names, farm shards.
//! - [`pipeline`]: the stages as calls on values (normalize all, analyze, synthesizer, batch placement), shared by CLI, scripts and TUI.
//! - [`job`]: progress reports and cancel tokens for long work.
//! - [`render`]: the CPU rasterizer, contact sheets, plots, terminal half-block cells, PNG.
//! - [`samples`]: the built-in procedural reference humanoid and example population.
//! - [`script`]: Rhai scripting: the whole pipeline as script functions, the sandbox, the console.
//! - [`pca`]: the analyzer: PCA (Gram route), selection, quality, expansion, thesis comparators.
//! - [`session`], [`command`]: the workstation's document and the one command vocabulary that changes it; `tui` (feature `tui`): the terminal workstation.
//!
//! Seams: the core modules return values and never print; only `io` touches files; the
//! terminal crates live behind the `tui` feature and only in `tui`; Rhai only in `script`.

pub mod batch;
pub mod bvh;
pub mod command;
pub mod error;
pub mod fit;
pub mod geom;
pub mod io;
pub mod job;
pub mod landmarks;
pub mod mapping;
pub mod measure;
pub mod mesh;
pub mod model;
pub mod pca;
pub mod pipeline;
pub mod render;
pub mod rig;
pub mod samples;
pub mod script;
pub mod session;
pub mod stats;
pub mod synth;
#[cfg(feature = "tui")]
pub mod tui;

pub use error::{Error, Location, Result};
pub use mesh::Mesh;
pub use model::Model;
