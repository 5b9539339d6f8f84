//! The JSON metadata stored in the safetensors header (`__metadata__["populace"]`).

use crate::pca::{Quality, Selection};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The `format` value of a populace database.
pub const FORMAT: &str = "populace-database";
/// The database version this build writes and reads.
pub const VERSION: u32 = 1;

/// The metadata document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Meta {
    pub format: String,
    pub version: u32,
    /// The program that wrote the file.
    pub writer: String,
    /// How to read the tensors, for people opening the file in numpy.
    pub layout: String,
    pub units: String,
    pub vertices: usize,
    pub dimension: usize,
    pub components: usize,
    pub eigenvalues: usize,
    /// The examples' names, in the row order of `example_coords`.
    pub examples: Vec<String>,
    pub selection: Selection,
    pub reference: ReferenceMeta,
    pub quality: Option<Quality>,
    /// Free sections for other modules (measurement definitions, mappings, ...).
    pub extensions: Map<String, Value>,
}

/// What the metadata says about the reference model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ReferenceMeta {
    pub name: String,
    pub vertices: usize,
    pub triangles: usize,
    /// Bone names, in joint order (the order of the skin and skeleton tensors).
    pub bones: Vec<String>,
    /// Clip names.
    pub clips: Vec<String>,
    /// The landmarks sidecar document (`landmarks/1`), if the reference has landmarks.
    pub landmarks: Option<Value>,
    /// Names of the vertex landmarks, in the order of the `landmarks.vertices` tensor.
    pub landmark_vertices: Vec<String>,
}

/// The layout note written into every file.
pub(crate) const LAYOUT: &str = "x = mean + components.T @ example_coords[j] (metres, x = [x0 y0 z0 x1 ...]); \
components is k x M with unit rows; eigenvalues (m^2, descending) are the covariance B B^T/(N-1)'s; \
checksum: sha256 over each tensor sorted by name (name bytes, then raw bytes), then this JSON";
