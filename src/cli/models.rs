//! `convert` and `pose`.

use super::{Outcome, out};
use populace::io;
use std::path::Path;

/// How a command that writes models stores a textured model's external images (`--images`
/// of `convert`, `pose`, `rig`, `normalize`, `synthesize` and `batch`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum ImagesArg {
    /// Copy each beside the output, named by its file name.
    #[default]
    Copy,
    /// Put each inside the GLB.
    Embed,
    /// Keep the URI it came with (the output must sit where that URI resolves).
    Reference,
}

impl ImagesArg {
    /// The library's policy.
    pub fn policy(self) -> io::glb::ImagePolicy {
        match self {
            ImagesArg::Copy => io::glb::ImagePolicy::Copy,
            ImagesArg::Embed => io::glb::ImagePolicy::Embed,
            ImagesArg::Reference => io::glb::ImagePolicy::Reference,
        }
    }
}

/// `populace convert IN OUT [--images copy|embed|reference]`.
pub fn convert(input: &Path, output: &Path, images: ImagesArg) -> Outcome {
    io::format_of(output)?;
    let model = io::load(input)?;
    io::save_with(&model, output, images.policy())?;
    out(&format!(
        "wrote {} ({} vertices, {} faces{})\n",
        output.display(),
        model.mesh.vertex_count(),
        model.mesh.face_count(),
        if model.rig.is_some() && io::format_of(output)? == io::Format::Glb {
            ", rigged"
        } else {
            ""
        }
    ))
}

/// `populace pose REF --clip C --time T OUT [--images copy|embed|reference]`.
pub fn pose(reference: &Path, clip: &str, time: f64, output: &Path, images: ImagesArg) -> Outcome {
    io::format_of(output)?;
    let model = io::load(reference)?;
    let mesh = model.animated_mesh(clip, time)?;
    let mut posed = populace::Model::new(format!("{}_{clip}_{time}", model.name), mesh);
    posed.landmarks = None;
    // Posed, the body keeps its split vertices, UVs and materials.
    posed.layout = model.layout.clone();
    posed.look = model.look.clone();
    io::save_with(&posed, output, images.policy())?;
    out(&format!(
        "wrote {} ({} at {time} s)\n",
        output.display(),
        clip
    ))
}
