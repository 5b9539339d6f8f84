//! `populace rig --reference REF BODY OUT`: a body made from the reference's mesh, rigged like
//! the reference.

use super::{Outcome, out};
use clap::Args;
use populace::io;
use populace::synth::{POSED_DEGREES, Rigger};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `populace rig`.
#[derive(Args, Debug)]
pub struct RigArgs {
    /// The rigged reference (GLB) whose mesh the body was made from.
    #[arg(long)]
    reference: PathBuf,
    /// The body: an OBJ or GLB with the reference's vertices in the same order (a MakeHuman
    /// export, a morph of the base mesh), at the reference's rest pose.
    body: PathBuf,
    /// A textured model's external images in a GLB: copied beside it, embedded in it, or
    /// referenced by the URI they came with (embedded images always stay embedded).
    #[arg(long, value_enum, default_value = "copy")]
    images: super::models::ImagesArg,
    /// The rigged body to write (.glb: the reference's skeleton placed at the body's joints,
    /// its skin, every clip and its landmarks).
    output: PathBuf,
}

/// Runs `populace rig`.
pub fn run(args: &RigArgs) -> Outcome {
    if io::format_of(&args.output)? != io::Format::Glb {
        anyhow::bail!(populace::Error::invalid(
            format!("output {}", args.output.display()),
            "a rigged body is written as GLB",
            "name the output NAME.glb",
        ));
    }
    let reference = io::load(&args.reference)?;
    let rigger = Rigger::new(reference).map_err(|e| e.in_file(&args.reference))?;
    let body = io::load(&args.body)?;
    let rigged = rigger.rig_model(&body).map_err(|e| e.in_file(&args.body))?;
    io::save_with(&rigged.model, &args.output, args.images.policy())?;
    let m = &rigged.model;
    let mut text = format!(
        "wrote {} ({} vertices, {} bones placed by the joint regressor, {} clips)\n",
        args.output.display(),
        m.mesh.vertex_count(),
        m.rig.as_ref().map_or(0, |r| r.skeleton.bone_count()),
        m.clips.len()
    );
    if !rigged.turned_bones.is_empty() {
        let list: Vec<String> = rigged
            .turned_bones
            .iter()
            .map(|(b, d)| format!("{b} {d:.0}°"))
            .collect();
        let _ = writeln!(
            text,
            "  note: {} bone(s) point more than {POSED_DEGREES}° away from the reference's rest ({}); \
             the body looks posed, and rig expects it at the reference's rest pose \
             (normalize it to bring it there)",
            list.len(),
            list.join(", ")
        );
    }
    out(&text)
}
