//! The database file: one versioned safetensors file (numpy reads it with the `safetensors`
//! package) holding the PCA space, the reference model it synthesizes from, the examples'
//! names and coordinates, the model's quality, and open extension sections.
//!
//! Tensors (little-endian): `mean` f64 [M]; `components` f64 [k, M] (unit rows);
//! `eigenvalues` and `energy` f64 [r]; `example_coords` f64 [N, k];
//! `standardized_eigenvalues` f64 [s] (when computed); `reference.positions` f64 [V, 3];
//! `reference.triangles` u32 [T, 3]; `reference.glb` u8 (the rigged reference as GLB: skeleton,
//! skin, clips); `skin.joints` u16 [V, 4] and `skin.weights` f32 [V, 4];
//! `skeleton.parents` i32 [B] (-1 for roots); `skeleton.rest` and `skeleton.inverse_bind`
//! f64 [B, 4, 4] (row-major matrices); `landmarks.vertices` u32 [L]; `ext.NAME` f64 (extension
//! tensors). The header's `__metadata__` holds `populace` (JSON: format, version, names,
//! selection, landmarks and contours, quality, `extensions`) and `sha256`, a checksum over the
//! tensors and that JSON, verified on load.

mod decode;
mod encode;
mod meta;
mod tensors;

pub use meta::{FORMAT, VERSION};

use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::io::{open_bounded, read_bounded, write_atomic};
use crate::model::Model;
use crate::pca::expand::{self, Expansion, Regions};
use crate::pca::{PcaModel, Quality};
use std::collections::BTreeMap;
use std::path::Path;

/// Largest database file read (16 GiB).
pub const MAX_DB_BYTES: u64 = 16 << 30;

/// An extension tensor (f64, any shape) other modules store beside the PCA space.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtTensor {
    /// Its shape.
    pub shape: Vec<usize>,
    /// Its values, row-major.
    pub data: Vec<f64>,
}

/// A PCA space with everything synthesis needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Database {
    pca: PcaModel,
    names: Vec<String>,
    reference: Model,
    quality: Option<Quality>,
    /// Open metadata sections for other modules (measurement definitions, mappings, ...).
    pub extensions: serde_json::Map<String, serde_json::Value>,
    /// Open f64 tensors for other modules, stored as `ext.NAME`.
    pub extension_tensors: BTreeMap<String, ExtTensor>,
}

impl Database {
    /// A database from a fitted space, the examples' names (in fitting order), the rigged
    /// reference in the same topology, and optionally the quality measured at analysis.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the name count differs from the example count, the reference
    /// has no rig or another vertex count than the space, or a name is empty.
    pub fn new(
        pca: PcaModel,
        names: Vec<String>,
        reference: Model,
        quality: Option<Quality>,
    ) -> Result<Self> {
        let bad = |msg: String, hint: &str| Err(Error::invalid("database", msg, hint));
        if names.len() != pca.example_count() {
            return bad(
                format!("{} names for {} examples", names.len(), pca.example_count()),
                "give one name per analyzed model",
            );
        }
        if names.iter().any(String::is_empty) {
            return bad("an example has an empty name".into(), "name every example");
        }
        reference.require_rig()?;
        if reference.mesh.vertex_count() != pca.vertex_count() {
            return bad(
                format!(
                    "the reference {:?} has {} vertices, the PCA space {}",
                    reference.name,
                    reference.mesh.vertex_count(),
                    pca.vertex_count()
                ),
                "use the reference the models were normalized to",
            );
        }
        Ok(Database {
            pca,
            names,
            reference,
            quality,
            extensions: serde_json::Map::new(),
            extension_tensors: BTreeMap::new(),
        })
    }

    /// The PCA space.
    pub fn pca(&self) -> &PcaModel {
        &self.pca
    }

    /// The examples' names, in the order of [`PcaModel::example_coords`].
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The reference model (mesh, skeleton, skin, clips, landmarks) new bodies are built on.
    /// After [`Database::load`] it is rebuilt from the stored GLB, exact f64 positions and the
    /// landmarks document.
    pub fn reference(&self) -> &Model {
        &self.reference
    }

    /// The quality measured when the database was made.
    pub fn quality(&self) -> Option<&Quality> {
        self.quality.as_ref()
    }

    /// The growth threshold for [`Database::expansion`]: the worst leave-one-out error (mm)
    /// of the examples at the kept k, if the quality was measured there.
    pub fn growth_threshold_mm(&self) -> Option<f64> {
        self.quality
            .as_ref()
            .and_then(|q| expand::threshold_from_quality(q, self.pca.kept()))
    }

    /// The expansion suggestion for a new normalized model, with the reference's bones as
    /// regions and [`Database::growth_threshold_mm`] (or `fallback_mm` without it) as threshold.
    ///
    /// # Errors
    /// As [`PcaModel::expansion`].
    pub fn expansion(&self, positions: &[Vec3], fallback_mm: f64) -> Result<Expansion> {
        let regions = self.reference.rig.as_ref().map(Regions::from_rig);
        let t = self.growth_threshold_mm().unwrap_or(fallback_mm);
        self.pca.expansion(positions, regions.as_ref(), t)
    }

    /// The file's bytes.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the reference cannot be encoded as GLB or an extension tensor's
    /// shape does not match its data.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        encode::to_bytes(self)
    }

    /// Parses a database; `path` names errors.
    ///
    /// # Errors
    /// [`Error::Format`] naming the byte, tensor or JSON pointer for a truncated file, a file
    /// that is not a populace database, another version, a checksum mismatch, or a tensor of
    /// the wrong type or shape.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        decode::from_bytes(bytes, path)
    }

    /// Writes the database atomically: a failed save leaves any previous file untouched.
    ///
    /// # Errors
    /// As [`Database::to_bytes`]; [`Error::Io`].
    ///
    /// # Performance
    /// Builds the file in memory (about the size of mean + components + reference), then one
    /// write and fsync.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let bytes = self.to_bytes()?;
        write_atomic(path.as_ref(), &bytes)
    }

    /// Reads and verifies a database.
    ///
    /// # Errors
    /// [`Error::Io`]; as [`Database::from_bytes`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        check_before_reading(path, available_memory())?;
        let bytes = read_bounded(path, MAX_DB_BYTES)?;
        decode::from_bytes(&bytes, path)
    }
}

/// Reads only the header of the database at `path` and checks it against the file's size,
/// then that the file would fit in `available` bytes of memory (when known): a damaged or
/// mistaken file is refused before gigabytes are read.
///
/// # Errors
/// [`Error::Io`]; [`Error::Limit`] for a file over [`MAX_DB_BYTES`] or one that would not fit
/// in memory, with its size; [`Error::Format`] as [`decode::header`].
fn check_before_reading(path: &Path, available: Option<u64>) -> Result<()> {
    use std::io::Read;
    let mut file = open_bounded(path, MAX_DB_BYTES)?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    let len = meta.len();
    if !meta.is_file() || len == 0 {
        return Ok(()); // A pipe or a device (read_bounded bounds it), or an empty file.
    }
    let mut head = vec![0u8; 8.min(len) as usize];
    file.read_exact(&mut head).map_err(|e| Error::io(path, e))?;
    let n = decode::header_len(&head, len, path)?;
    let mut rest = Vec::new();
    (&mut file)
        .take(n)
        .read_to_end(&mut rest)
        .map_err(|e| Error::io(path, e))?;
    head.extend_from_slice(&rest);
    decode::header(&head, len, path)?;
    // The bytes and the values decoded from them are held together for a moment.
    let needed = len.saturating_mul(2);
    if let Some(avail) = available.filter(|&a| needed > a) {
        return Err(Error::limit(
            path.display().to_string(),
            format!(
                "the database is {len} bytes ({:.1} GiB); reading it needs about {:.1} GiB of memory and {:.1} GiB are available",
                gib(len),
                gib(needed),
                gib(avail)
            ),
            format!("{avail} bytes of available memory"),
            "free memory or read it on a machine with more; a database of many examples can also be made with fewer components (`populace analyze --energy`)",
        ));
    }
    Ok(())
}

fn gib(b: u64) -> f64 {
    b as f64 / (1u64 << 30) as f64
}

/// The memory the system can give without swapping (`MemAvailable` of `/proc/meminfo`), or
/// `None` where that is not known.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

impl Database {}

#[cfg(test)]
mod tests;
