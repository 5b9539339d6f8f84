//! glTF 2.0 in (GLB and .gltf, with the gltf crate) and GLB out.
//!
//! Read: the first skinned mesh (or first mesh) with all its triangle primitives, the skin's
//! joints as bones, inverse bind matrices, `JOINTS_0/1` + `WEIGHTS_0/1` (up to 8 influences),
//! morph targets, and every animation channel that targets a joint. Geometry is loaded with
//! `Gltf::from_slice_without_validation` + `Document::from_json` (after a check that the
//! validation itself would panic on) and populace's own bounded buffer loading (never
//! `gltf::import`, which would decode textures), and every accessor is checked before the
//! gltf crate reads it.
//!
//! A textured file's vertices, split at UV seams, are welded by position into the model's
//! mesh; the split layout (UV sets, colours, a primitive per material) and the look
//! (materials, textures, samplers, images) are kept beside it ([`crate::model::layout`]).
//!
//! Write: one GLB with the mesh (positions, normals, indices), skin (4 influences), joint
//! hierarchy, inverse bind matrices, all clips and morph targets, and the layout and look
//! expanded back to the file's vertices; it passes the Khronos validator with no errors.

mod buffers;
mod checks;
mod extras;
pub mod look;
mod nodes;
mod read;
mod write;

pub use look::ImagePolicy;
pub use read::{parse, read};
pub(crate) use read::{parse_embedded, read_confined};
pub(crate) use write::to_bytes_remembering_images;
pub use write::{to_bytes, to_bytes_with};
