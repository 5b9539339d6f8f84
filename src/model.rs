//! A model: a mesh with its optional rig, clips, landmarks and morph targets, and, for a
//! textured asset, the file's vertex layout and its look.
//!
//! The mesh is always the welded surface (one vertex per point; see [`layout`]): every
//! algorithm works on it. The layout and the look ride along untouched through fitting and
//! synthesis (a normalized or synthesized body is a copy of the reference with other
//! positions) and the writers expand them again.

pub mod layout;
pub mod look;

pub use layout::{Layout, Part};
pub use look::{BaseColor, ImageSource, Look, Picture};

use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::landmarks::Landmarks;
use crate::mesh::Mesh;
use crate::rig::{Clip, Pose, Rig};

/// A named set of per-vertex displacements (a glTF morph target, a shape key in Blender).
#[derive(Debug, Clone, PartialEq)]
pub struct MorphTarget {
    /// Name (glTF `mesh.extras.targetNames`).
    pub name: String,
    /// Displacement of every vertex.
    pub deltas: Vec<Vec3>,
}

/// A model as loaded or as produced by the pipeline.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    /// Name (file stem by default).
    pub name: String,
    /// The surface, in the rig's bind space when rigged.
    pub mesh: Mesh,
    /// Skeleton and skin weights, when rigged.
    pub rig: Option<Rig>,
    /// Animation clips (need a rig).
    pub clips: Vec<Clip>,
    /// Landmarks, contours and annotations.
    pub landmarks: Option<Landmarks>,
    /// Morph targets.
    pub morphs: Vec<MorphTarget>,
    /// What the importer changed or ignored (renormalized weights, skipped primitives, ...).
    pub notes: Vec<String>,
    /// The file's own vertices (split at UV seams), their UVs and colours, when the file had
    /// any of these; `None` when the file's vertices are the mesh's.
    pub layout: Option<Layout>,
    /// Materials, textures and images, when the file had any.
    pub look: Option<Look>,
}

impl Model {
    /// A bare model from a mesh.
    pub fn new(name: impl Into<String>, mesh: Mesh) -> Self {
        Model {
            name: name.into(),
            mesh,
            ..Default::default()
        }
    }

    /// Number of vertices as the file stores them (the layout's, else the mesh's).
    pub fn file_vertex_count(&self) -> usize {
        self.layout
            .as_ref()
            .map_or(self.mesh.vertex_count(), Layout::file_vertex_count)
    }

    /// Checks that the layout (if any) still matches the mesh and the look.
    ///
    /// # Errors
    /// As [`Layout::check`].
    pub fn check_layout(&self) -> Result<()> {
        match &self.layout {
            Some(l) => l.check(
                self.mesh.vertex_count(),
                &self.mesh.triangles,
                self.mesh.polygons.as_ref().map(|p| p.indices.as_slice()),
                self.look.as_ref().map_or(0, |k| k.materials.len()),
            ),
            None => Ok(()),
        }
    }

    /// The clip named `name`.
    pub fn clip(&self, name: &str) -> Option<&Clip> {
        self.clips.iter().find(|c| c.name == name)
    }

    /// The rig, or an error naming the model.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the model has no rig.
    pub fn require_rig(&self) -> Result<&Rig> {
        self.rig.as_ref().ok_or_else(|| {
            Error::invalid(
                format!("model {:?}", self.name),
                "has no skeleton or skin",
                "use a rigged GLB (for example the reference model)",
            )
        })
    }

    /// The landmarks, or an error naming the model.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the model has none.
    pub fn require_landmarks(&self) -> Result<&Landmarks> {
        self.landmarks.as_ref().ok_or_else(|| {
            Error::invalid(
                format!("model {:?}", self.name),
                "has no landmarks",
                "put NAME.landmarks.json beside the model, or run `populace landmarks` to place them",
            )
        })
    }

    /// The mesh deformed by `pose`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the model has no rig.
    pub fn posed_mesh(&self, pose: &Pose) -> Result<Mesh> {
        let rig = self.require_rig()?;
        self.mesh
            .with_positions(rig.deform(&self.mesh.positions, pose))
    }

    /// The mesh posed by clip `clip` at `time` seconds.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the model has no rig or no clip of that name.
    pub fn animated_mesh(&self, clip: &str, time: f64) -> Result<Mesh> {
        let rig = self.require_rig()?;
        let c = self.clip(clip).ok_or_else(|| {
            Error::invalid(
                format!("model {:?}", self.name),
                format!("has no clip {clip:?}"),
                format!(
                    "available clips: {}",
                    if self.clips.is_empty() {
                        "none".to_string()
                    } else {
                        self.clips
                            .iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
            )
        })?;
        self.posed_mesh(&c.sample(&rig.skeleton, time))
    }
}
