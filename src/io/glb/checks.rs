//! Checks on an accessor before the gltf crate's readers touch it.
//!
//! The readers trust the file: an attribute of an unexpected component type hits an
//! `unreachable!()`, a byte stride shorter than the element indexes past its slice, a count of
//! 0 underflows, and a sparse accessor without a buffer view yields `count` zeros however large
//! `count` claims to be. Each accessor populace reads is checked here first, so a hostile or
//! broken file gets an error naming the accessor instead of a panic or an exhausted memory.

use crate::error::{Error, Location, Result};
use gltf::accessor::{DataType, Dimensions};
use std::path::Path;

/// What the reader of one accessor accepts.
pub(super) struct Want {
    /// What the accessor holds, for messages (`POSITION`, `JOINTS_0`, ...).
    pub what: &'static str,
    /// Accepted component types.
    pub types: &'static [DataType],
    /// Accepted element shapes.
    pub dims: &'static [Dimensions],
    /// Most elements accepted.
    pub max_count: usize,
}

pub(super) const FLOAT: &[DataType] = &[DataType::F32];
pub(super) const INDEX: &[DataType] = &[DataType::U8, DataType::U16, DataType::U32];
pub(super) const JOINT: &[DataType] = &[DataType::U8, DataType::U16];
pub(super) const WEIGHT: &[DataType] = &[DataType::U8, DataType::U16, DataType::F32];
pub(super) const ROTATION: &[DataType] = &[
    DataType::I8,
    DataType::U8,
    DataType::I16,
    DataType::U16,
    DataType::F32,
];

/// Checks `acc` against `want` and against the buffers it reads from.
///
/// # Errors
/// [`Error::Format`] naming the accessor for a wrong type or shape, a count of 0, a stride
/// shorter than the element, or data outside its buffer view or buffer; [`Error::Limit`] for
/// more elements than `want.max_count`.
pub(super) fn accessor(
    acc: &gltf::Accessor,
    want: &Want,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<()> {
    let i = acc.index();
    let bad = |msg: String| {
        Error::format(
            path,
            Location::Accessor(i),
            msg,
            "the file is corrupt or its exporter is broken; export it again",
        )
    };
    let (ty, dims) = (acc.data_type(), acc.dimensions());
    if !want.types.contains(&ty) || !want.dims.contains(&dims) {
        return Err(bad(format!(
            "{} has elements of {ty:?} {dims:?}; expected {:?} of {:?}",
            want.what, want.dims, want.types
        )));
    }
    let count = acc.count();
    if count == 0 {
        return Err(bad(format!("{} has a count of 0", want.what)));
    }
    if count > want.max_count {
        return Err(Error::limit(
            format!("{} (accessor {i})", path.display()),
            format!("{} claims {count} elements", want.what),
            want.max_count,
            "decimate the model, or export it again if it is not that large",
        ));
    }
    let elem = acc.size();
    if let Some(view) = acc.view() {
        span(&view, acc.offset(), count, elem, buffers).map_err(|m| bad(m.into()))?;
    }
    if let Some(sparse) = acc.sparse() {
        let n = sparse.count();
        if n == 0 || n > count {
            return Err(bad(format!(
                "{} has {n} sparse values for {count} elements",
                want.what
            )));
        }
        let idx = sparse.indices();
        span(
            &idx.view(),
            idx.offset(),
            n,
            idx.index_type().size(),
            buffers,
        )
        .map_err(|m| bad(format!("sparse indices: {m}")))?;
        let val = sparse.values();
        span(&val.view(), val.offset(), n, elem, buffers)
            .map_err(|m| bad(format!("sparse values: {m}")))?;
    }
    Ok(())
}

/// Checks that `count` elements of `elem` bytes from `offset` fit in `view` and the view in
/// its buffer.
fn span(
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    elem: usize,
    buffers: &[Vec<u8>],
) -> std::result::Result<(), &'static str> {
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err("the byte stride is shorter than one element");
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(elem))
        .and_then(|x| x.checked_add(offset))
        .ok_or("the data's extent overflows")?;
    if end > view.length() {
        return Err("the data lies outside its buffer view");
    }
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    match view.offset().checked_add(view.length()) {
        Some(e) if e <= buffer_len => Ok(()),
        _ => Err("the buffer view lies outside its buffer"),
    }
}

/// Checks that every primitive's `POSITION` names an existing accessor.
///
/// gltf-json 1.4.1's validation reads `accessors[POSITION]` before it checks the index
/// (`mesh.rs`, `primitive_validate_hook`), so an index past the accessors panics inside
/// `Gltf::from_slice`; found by the `glb` fuzz target.
///
/// # Errors
/// [`Error::Format`] naming the attribute.
pub(super) fn position_indices(root: &gltf::json::Root, path: &Path) -> Result<()> {
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let Some(i) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) else {
                continue;
            };
            if i.value() >= root.accessors.len() {
                return Err(Error::format(
                    path,
                    Location::Pointer(format!("/meshes/{m}/primitives/{p}/attributes/POSITION")),
                    format!(
                        "accessor {} does not exist (the file has {})",
                        i.value(),
                        root.accessors.len()
                    ),
                    "the file is corrupt; export it again",
                ));
            }
        }
    }
    Ok(())
}
