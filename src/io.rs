//! File formats: OBJ, glTF/GLB, X3D, the landmarks sidecar (and the database file).
//!
//! [`load`] and [`save`] pick the format from the extension. Every reader names the file and
//! the place (line, byte, accessor, JSON pointer) in its errors and validates the mesh it
//! returns; every writer goes through [`write_atomic`], so a failed or interrupted save never
//! leaves a half-written file behind.

pub mod db;
pub mod glb;
pub mod obj;
pub mod sidecar;
pub mod x3d;

use crate::error::{Error, Location, Result};
use crate::model::Model;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Largest model file read (bytes). Larger files are refused before any allocation, so a
/// mistaken 2 GB input fails in milliseconds instead of exhausting memory.
pub const MAX_MODEL_BYTES: u64 = 1 << 30;
/// Most vertices accepted in one model.
pub const MAX_VERTICES: usize = 4_000_000;
/// Most faces accepted in one model.
pub const MAX_FACES: usize = 8_000_000;

/// A model file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ (text).
    Obj,
    /// glTF 2.0 binary container.
    Glb,
    /// glTF 2.0 JSON with external or embedded buffers.
    Gltf,
    /// X3D XML (write only).
    X3d,
}

/// The format implied by `path`'s extension.
///
/// # Errors
/// [`Error::Format`] for an unknown extension.
pub fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => Ok(Format::Obj),
        Some("glb") => Ok(Format::Glb),
        Some("gltf") => Ok(Format::Gltf),
        Some("x3d") => Ok(Format::X3d),
        _ => Err(Error::format(
            path,
            Location::File,
            "unknown model format",
            "use a file ending in .obj, .glb, .gltf (read and write) or .x3d (write)",
        )),
    }
}

/// The sidecar path of a model: `NAME.landmarks.json` beside `NAME.ext`.
pub fn sidecar_path(model: &Path) -> PathBuf {
    let stem = model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    model.with_file_name(format!("{stem}.landmarks.json"))
}

/// The model's name from its path (the file stem).
pub fn model_name(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string()
}

/// Opens `path` for a bounded read: refuses folders, and regular files larger than `limit`
/// bytes before reading any of them.
///
/// # Errors
/// [`Error::Io`] if it cannot be opened; [`Error::Format`] for a folder; [`Error::Limit`] if
/// too large.
pub fn open_bounded(path: &Path, limit: u64) -> Result<std::fs::File> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::format(
            path,
            Location::File,
            "is a folder, not a file",
            "give the path of a model file",
        ));
    }
    if meta.len() > limit {
        return Err(too_large(
            path,
            &format!("file is {} bytes", meta.len()),
            limit,
        ));
    }
    Ok(file)
}

/// The limit error of a file larger than `limit` bytes.
pub(crate) fn too_large(path: &Path, what: &str, limit: u64) -> Error {
    Error::limit(
        path.display().to_string(),
        what,
        format!("{limit} bytes"),
        format!(
            "check that it is the right file; populace reads files of this kind up to {} MiB (decimate or split a model)",
            limit >> 20
        ),
    )
}

/// Reads a whole file, refusing files larger than `limit` bytes and empty files.
///
/// Pipes, devices and files that grow while read have no size up front: reading stops one
/// byte past `limit`, so `/dev/zero` or an endless stream fails instead of filling memory.
///
/// # Errors
/// [`Error::Io`] if it cannot be read; [`Error::Limit`] if too large; [`Error::Format`] if empty.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let file = open_bounded(path, limit)?;
    let hint = file.metadata().map_or(0, |m| m.len());
    let mut bytes = Vec::with_capacity(usize::try_from(hint.saturating_add(1)).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(
            path,
            "the stream is longer than the limit",
            limit,
        ));
    }
    if bytes.is_empty() {
        return Err(Error::format(
            path,
            Location::File,
            "the file is empty",
            "the export or copy that made it failed; export it again",
        ));
    }
    Ok(bytes)
}

/// Which files a load may open: given each path before it is opened (the model, the files its
/// glTF buffers name, its sidecar), returns the path to open or refuses it. [`load`] opens
/// any; the script sandbox passes its jail, so a file inside it cannot name one outside.
pub type Confine<'a> = &'a dyn Fn(&Path) -> Result<PathBuf>;

/// Loads a model (OBJ, GLB or glTF) and, when present, its `NAME.landmarks.json` sidecar.
/// The mesh is validated and the landmarks are checked against it.
///
/// # Errors
/// Any read, format, validation or sidecar error, naming the file.
pub fn load(path: impl AsRef<Path>) -> Result<Model> {
    load_confined(path, &|p| Ok(p.to_path_buf()))
}

/// [`load`], opening only the files `confine` allows: the model, its glTF buffers and
/// external images, its OBJ material libraries and their textures, and the sidecar.
///
/// # Errors
/// As [`load`], and `confine`'s refusal of the model, of a buffer's file (as
/// [`Error::Format`] naming the buffer) or of the sidecar.
pub fn load_confined(path: impl AsRef<Path>, confine: Confine) -> Result<Model> {
    let path = &confine(path.as_ref())?;
    let mut model = match format_of(path)? {
        Format::Obj => obj::read_confined(path, confine)?,
        Format::Glb | Format::Gltf => glb::read_confined(path, confine)?,
        Format::X3d => {
            return Err(Error::format(
                path,
                Location::File,
                "X3D is an export format here",
                "load the OBJ or GLB the X3D was made from",
            ));
        }
    };
    let v = model.mesh.ensure_usable(&path.display().to_string())?;
    if v.degenerate > 0 || v.duplicate > 0 {
        model.notes.push(format!("mesh: {v}"));
    }
    let side = sidecar_path(path);
    if side.exists() {
        let side = confine(&side)?;
        let lm = sidecar::read(&side)?;
        // The sidecar names the file's vertices; the model's landmarks name the welded ones.
        lm.check(model.file_vertex_count())
            .map_err(|e| e.in_file(&side))?;
        model.landmarks = Some(match &model.layout {
            Some(l) => lm.map_vertices(|i| l.welded[i as usize]),
            None => lm,
        });
    }
    Ok(model)
}

/// Saves a model by extension (OBJ, GLB, X3D), atomically; with landmarks, also writes the
/// sidecar beside it, first: the model file appears last, so a model file that exists has its
/// sidecar even when the process was killed between the two writes.
///
/// # Errors
/// [`Error::Format`] for an unsupported extension; [`Error::Io`] when writing fails.
pub fn save(model: &Model, path: impl AsRef<Path>) -> Result<()> {
    save_with(model, path, glb::ImagePolicy::Copy)
}

/// [`save`], storing a GLB's external images as `images` says: embedded, copied beside the
/// output under their file names ([`glb::ImagePolicy::Copy`], also an OBJ's textures; an
/// image already there with the same bytes is not written again), or referenced by the URI
/// they came with. Embedded images always stay embedded in a GLB (an OBJ's `.mtl` needs
/// files: they are written beside it whatever `images` says).
///
/// # Errors
/// As [`save`].
pub fn save_with(model: &Model, path: impl AsRef<Path>, images: glb::ImagePolicy) -> Result<()> {
    let path = path.as_ref();
    let bytes = match format_of(path)? {
        Format::Obj => {
            let bytes = obj::write_textured(model, path)?;
            if model.layout.as_ref().is_some_and(|l| !l.uvs.is_empty()) {
                copy_images(model, path, true)?;
            }
            bytes
        }
        Format::Glb => {
            if images == glb::ImagePolicy::Copy {
                copy_images(model, path, false)?;
            }
            glb::to_bytes_with(model, images)?
        }
        Format::X3d => x3d::to_string(&model.mesh, &model.name).into_bytes(),
        Format::Gltf => {
            return Err(Error::format(
                path,
                Location::File,
                "writing .gltf (JSON + .bin) is not supported",
                "write a .glb: one self-contained binary file that every tool reads",
            ));
        }
    };
    if let Some(lm) = &model.landmarks {
        sidecar::write(&sidecar_path(path), &file_landmarks(model, lm))?;
    }
    write_atomic(path, &bytes)
}

/// Writes the look's external images (with `all`, every image) beside `out` under their
/// file names, skipping a file that already holds the same bytes (the source itself, when
/// writing beside it, or the copy an earlier body of a batch wrote).
fn copy_images(model: &Model, out: &Path, all: bool) -> Result<()> {
    let Some(look) = &model.look else {
        return Ok(());
    };
    let dir = out.parent().unwrap_or(Path::new(""));
    for (i, p) in look.images.iter().enumerate() {
        let name = match glb::look::copied_name(p) {
            Some(n) => n,
            None if all => glb::look::embedded_name(p, i),
            None => continue,
        };
        let dst = dir.join(&name);
        let same = std::fs::metadata(&dst).is_ok_and(|m| m.len() == p.bytes.len() as u64)
            && std::fs::read(&dst).is_ok_and(|b| b == *p.bytes);
        if !same {
            write_atomic(&dst, &p.bytes)?;
        }
    }
    Ok(())
}

/// `lm` (landmarks of `model`'s welded mesh) as its sidecar names them: each welded vertex by
/// its first copy among the file's vertices.
pub fn file_landmarks(
    model: &Model,
    lm: &crate::landmarks::Landmarks,
) -> crate::landmarks::Landmarks {
    match &model.layout {
        Some(l) => {
            let first = l.first_copies(model.mesh.vertex_count());
            lm.map_vertices(|w| first.get(w as usize).copied().unwrap_or(w))
        }
        None => lm.clone(),
    }
}

/// Writes `bytes` to `path` crash-safely: into a temporary file in the same folder, flushed and
/// fsynced, then renamed over `path`. Readers see the old file or the new one, never a part.
/// The temporary file (`.NAME.tmpPID_N`) is unique per call, so two writes of the same path at
/// once (two jobs of the workstation) never share it: the last rename wins, whole.
///
/// # Errors
/// [`Error::Io`] naming `path`; the temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp{}_{n}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Make the rename itself durable.
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_and_sidecars() {
        assert_eq!(format_of(Path::new("a/B.OBJ")).unwrap(), Format::Obj);
        assert!(format_of(Path::new("a.fbx")).is_err());
        assert_eq!(
            sidecar_path(Path::new("d/body_001.obj")),
            PathBuf::from("d/body_001.landmarks.json")
        );
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let bad = dir.path().join("missing/x.txt");
        assert!(write_atomic(&bad, b"z").is_err());
    }

    #[test]
    fn concurrent_atomic_writes_of_one_path_each_succeed_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.bin");
        let contents: Vec<Vec<u8>> = (0..4u8).map(|i| vec![i; 1 << 20]).collect();
        std::thread::scope(|s| {
            for c in &contents {
                let p = &p;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(p, c).unwrap();
                        let now = std::fs::read(p).unwrap();
                        assert!(now.len() == 1 << 20 && now.iter().all(|&b| b == now[0]));
                    }
                });
            }
        });
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temp left"
        );
    }
}
