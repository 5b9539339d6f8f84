//! Reading and verifying the database.

use super::meta::{FORMAT, Meta, VERSION};
use super::tensors::{Reader, checksum};
use super::{Database, ExtTensor};
use crate::error::{Error, Location, Result};
use crate::geom::Vec3;
use crate::io::{glb, sidecar};
use crate::pca::PcaModel;
use safetensors::SafeTensors;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Headers larger than this are not populace databases (safetensors itself allows 100 MB).
const MAX_HEADER: u64 = 100_000_000;

const DAMAGED: &str =
    "the file was cut short or damaged in a copy; copy it again or run `populace analyze` again";

/// The 8-byte header length of a database file of `len` bytes, whose first bytes are `head`.
///
/// # Errors
/// [`Error::Format`] for a file shorter than 8 bytes or a header longer than [`MAX_HEADER`].
pub(super) fn header_len(head: &[u8], len: u64, path: &Path) -> Result<u64> {
    if len < 8 || head.len() < 8 {
        return Err(Error::format(
            path,
            Location::Byte(len),
            format!("truncated: {len} bytes, shorter than the 8-byte header length"),
            DAMAGED,
        ));
    }
    let n = u64::from_le_bytes(head[..8].try_into().expect("8 bytes"));
    if n > MAX_HEADER {
        return Err(Error::format(
            path,
            Location::Byte(0),
            format!("a header of {n} bytes: this is not a safetensors database"),
            "give a database written by `populace analyze`",
        ));
    }
    Ok(n)
}

/// The JSON header of a database file of `len` bytes from its first bytes `head` (at least
/// the 8-byte length and the header it declares, when the file is that long), checked
/// against the file's length: the tensors must end exactly where the file does. Called on
/// the header alone before a file is read whole, and again on the whole file.
///
/// # Errors
/// [`Error::Format`] naming the byte for a truncated file, a header that is not a JSON
/// object, tensors ending past the file (or past any file: offsets near `u64::MAX`), or bytes
/// after them.
pub(super) fn header(head: &[u8], len: u64, path: &Path) -> Result<serde_json::Map<String, Value>> {
    let fail = |at: Location, msg: String, hint: &str| Err(Error::format(path, at, msg, hint));
    let n = header_len(head, len, path)?;
    if 8 + n > len || ((head.len() as u64) < 8 + n) {
        return fail(
            Location::Byte(len),
            format!("truncated: the header declares {n} bytes but the file ends at byte {len}"),
            DAMAGED,
        );
    }
    let header: Value = serde_json::from_slice(&head[8..8 + n as usize]).map_err(|e| {
        Error::format(
            path,
            Location::Byte(8),
            format!("the header is not JSON ({e}): this is not a safetensors database"),
            "give a database written by `populace analyze`",
        )
    })?;
    let Value::Object(h) = header else {
        return fail(
            Location::Byte(8),
            "the header is not a JSON object".into(),
            DAMAGED,
        );
    };
    let end = h
        .iter()
        .filter(|(k, _)| k.as_str() != "__metadata__")
        .filter_map(|(_, t)| t.pointer("/data_offsets/1").and_then(Value::as_u64))
        .max()
        .unwrap_or(0);
    // `end` comes from the file: added with a check, so a huge offset cannot wrap around.
    let data_end = (8 + n).checked_add(end);
    let Some(data_end) = data_end.filter(|&e| e <= len) else {
        let at = data_end.map_or_else(
            || format!("8 + {n} + {end} (past any file)"),
            |e| e.to_string(),
        );
        return fail(
            Location::Byte(len),
            format!("truncated: the tensors end at byte {at} but the file has {len} bytes"),
            DAMAGED,
        );
    };
    if data_end < len {
        return fail(
            Location::Byte(data_end),
            format!("{} unexpected bytes after the tensor data", len - data_end),
            DAMAGED,
        );
    }
    Ok(h)
}

pub(super) fn from_bytes(bytes: &[u8], path: &Path) -> Result<Database> {
    let fail = |at: Location, msg: String, hint: &str| Err(Error::format(path, at, msg, hint));
    let h = header(bytes, bytes.len() as u64, path)?;
    let Some(Value::String(json)) = h.get("__metadata__").and_then(|m| m.get("populace")) else {
        return fail(
            Location::Pointer("/__metadata__/populace".into()),
            "no populace metadata: this safetensors file is not a populace database".into(),
            "give a database written by `populace analyze`",
        );
    };
    let raw: Value = serde_json::from_str(json).map_err(|e| {
        Error::format(
            path,
            Location::Pointer("/__metadata__/populace".into()),
            format!("the metadata is not JSON: {e}"),
            DAMAGED,
        )
    })?;
    check_version(&raw, path)?;
    let meta: Meta = serde_json::from_value(raw).map_err(|e| {
        Error::format(
            path,
            Location::Pointer("/__metadata__/populace".into()),
            format!("the metadata does not fit version {VERSION}: {e}"),
            DAMAGED,
        )
    })?;
    let st = SafeTensors::deserialize(bytes).map_err(|e| {
        Error::format(
            path,
            Location::File,
            format!("invalid safetensors file: {e}"),
            DAMAGED,
        )
    })?;
    let stored = h
        .get("__metadata__")
        .and_then(|m| m.get("sha256"))
        .and_then(Value::as_str);
    let computed = checksum(st.iter().map(|(name, t)| (name, t.data())), json);
    if stored != Some(computed.as_str()) {
        return fail(
            Location::Pointer("/__metadata__/sha256".into()),
            format!(
                "checksum mismatch (stored {}, computed {computed}): the file was altered or corrupted after it was written",
                stored.unwrap_or("none")
            ),
            "restore the database from a good copy or run `populace analyze` again",
        );
    }
    let rd = Reader { st: &st, path };
    let (m, k, r, nx) = (
        meta.dimension,
        meta.components,
        meta.eigenvalues,
        meta.examples.len(),
    );
    let s = |v: &[usize]| v.iter().map(|&d| Some(d)).collect::<Vec<_>>();
    let (_, mean) = rd.f64s("mean", &s(&[m]))?;
    let (_, components) = rd.f64s("components", &s(&[k, m]))?;
    let (_, eigenvalues) = rd.f64s("eigenvalues", &s(&[r]))?;
    rd.f64s("energy", &s(&[r]))?;
    let (_, coords) = rd.f64s("example_coords", &s(&[nx, k]))?;
    let standardized = if rd.has("standardized_eigenvalues") {
        Some(rd.f64s("standardized_eigenvalues", &[None])?.1)
    } else {
        None
    };
    let mut selection = meta.selection.clone();
    selection.kept = k;
    let pca = PcaModel::from_parts(
        mean,
        components,
        eigenvalues,
        coords,
        selection,
        standardized,
    )
    .map_err(|e| e.in_file(path))?;
    let mut reference = glb::parse_embedded(&rd.u8s("reference.glb")?, path)?;
    let v = meta.reference.vertices;
    let (_, pos) = rd.f64s("reference.positions", &s(&[v, 3]))?;
    rd.u32s("reference.triangles", &s(&[meta.reference.triangles, 3]))?;
    if reference.mesh.vertex_count() != v {
        return fail(
            Location::Element("tensor reference.glb".into()),
            format!(
                "the reference GLB has {} vertices, the metadata says {v}",
                reference.mesh.vertex_count()
            ),
            DAMAGED,
        );
    }
    // The GLB stores f32; the exact f64 rest positions come from their own tensor.
    reference.mesh.positions = pos
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    reference.name = meta.reference.name.clone();
    if let Some(doc) = &meta.reference.landmarks {
        let lm = sidecar::parse(doc.to_string().as_bytes(), path)?;
        lm.check(v).map_err(|e| e.in_file(path))?;
        reference.landmarks = Some(lm);
    }
    let mut ext = BTreeMap::new();
    for name in st.names() {
        if let Some(short) = name.strip_prefix("ext.") {
            let (shape, data) = rd.f64s(
                name,
                &vec![None; st.tensor(name).map_or(0, |t| t.shape().len())],
            )?;
            ext.insert(short.to_string(), ExtTensor { shape, data });
        }
    }
    let mut db =
        Database::new(pca, meta.examples, reference, meta.quality).map_err(|e| e.in_file(path))?;
    db.extensions = meta.extensions;
    db.extension_tensors = ext;
    Ok(db)
}

fn check_version(raw: &Value, path: &Path) -> Result<()> {
    let fail = |ptr: &str, msg: String, hint: String| {
        Err(Error::format(
            path,
            Location::Pointer(ptr.into()),
            msg,
            hint,
        ))
    };
    match raw.get("format").and_then(Value::as_str) {
        Some(FORMAT) => {}
        other => {
            return fail(
                "/__metadata__/populace/format",
                format!("format {other:?}, expected {FORMAT:?}"),
                "give a database written by `populace analyze`".into(),
            );
        }
    }
    match raw.get("version").and_then(Value::as_u64) {
        Some(v) if v == u64::from(VERSION) => Ok(()),
        Some(v) if v > u64::from(VERSION) => fail(
            "/__metadata__/populace/version",
            format!("database version {v} is newer than this populace reads (version {VERSION})"),
            "update populace to read it".into(),
        ),
        Some(v) => fail(
            "/__metadata__/populace/version",
            format!("database version {v} is older than this populace reads (version {VERSION})"),
            "run `populace analyze` again to rebuild it".into(),
        ),
        None => fail(
            "/__metadata__/populace/version",
            "no version number".into(),
            "give a database written by `populace analyze`".into(),
        ),
    }
}
