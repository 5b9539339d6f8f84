//! Little-endian tensor buffers for safetensors, typed readers with shape checks, and the
//! checksum.

use crate::error::{Error, Location, Result};
use safetensors::tensor::{Dtype, SafeTensors, View};
use sha2::{Digest, Sha256};
use std::borrow::Cow;
use std::path::Path;

/// An owned tensor ready to serialize.
#[derive(Debug, Clone)]
pub(crate) struct Tensor {
    dtype: Dtype,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl View for &Tensor {
    fn dtype(&self) -> Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.data)
    }
    fn data_len(&self) -> usize {
        self.data.len()
    }
}

impl Tensor {
    /// The raw bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.data
    }

    /// A tensor from raw little-endian bytes.
    #[cfg(test)]
    pub(crate) fn from_raw(dtype: Dtype, shape: Vec<usize>, data: Vec<u8>) -> Self {
        Tensor { dtype, shape, data }
    }

    pub(crate) fn f64s(shape: Vec<usize>, v: &[f64]) -> Self {
        Tensor {
            dtype: Dtype::F64,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    pub(crate) fn f32s(shape: Vec<usize>, v: &[f32]) -> Self {
        Tensor {
            dtype: Dtype::F32,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    pub(crate) fn u32s(shape: Vec<usize>, v: &[u32]) -> Self {
        Tensor {
            dtype: Dtype::U32,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    pub(crate) fn u16s(shape: Vec<usize>, v: &[u16]) -> Self {
        Tensor {
            dtype: Dtype::U16,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    pub(crate) fn i32s(shape: Vec<usize>, v: &[i32]) -> Self {
        Tensor {
            dtype: Dtype::I32,
            shape,
            data: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }

    pub(crate) fn u8s(bytes: Vec<u8>) -> Self {
        Tensor {
            dtype: Dtype::U8,
            shape: vec![bytes.len()],
            data: bytes,
        }
    }
}

/// SHA-256 over every tensor (sorted by name: the name's UTF-8 bytes, then the tensor's raw
/// bytes) followed by the metadata JSON. Python: `hashlib.sha256()` updated the same way.
pub(crate) fn checksum<'a>(
    tensors: impl Iterator<Item = (&'a str, &'a [u8])>,
    meta: &str,
) -> String {
    let mut t: Vec<(&str, &[u8])> = tensors.collect();
    t.sort_by(|a, b| a.0.cmp(b.0));
    let mut h = Sha256::new();
    for (name, data) in t {
        h.update(name.as_bytes());
        h.update(data);
    }
    h.update(meta.as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads typed tensors out of a parsed file, naming the file and tensor in every error.
pub(crate) struct Reader<'a> {
    pub(crate) st: &'a SafeTensors<'a>,
    pub(crate) path: &'a Path,
}

impl Reader<'_> {
    fn bad(&self, name: &str, msg: String) -> Error {
        Error::format(
            self.path,
            Location::Element(format!("tensor {name}")),
            msg,
            "the database is damaged or was not written by populace; run `populace analyze` again",
        )
    }

    /// The raw tensor of `name` with `dtype`, checking the shape against `shape` (`None`
    /// entries are free) and returning the actual shape and bytes.
    fn raw(
        &self,
        name: &str,
        dtype: Dtype,
        shape: &[Option<usize>],
    ) -> Result<(Vec<usize>, &[u8])> {
        let t = self
            .st
            .tensor(name)
            .map_err(|_| self.bad(name, "is missing".into()))?;
        if t.dtype() != dtype {
            return Err(self.bad(
                name,
                format!("has type {:?}, expected {dtype:?}", t.dtype()),
            ));
        }
        let s = t.shape();
        let fits =
            s.len() == shape.len() && s.iter().zip(shape).all(|(a, b)| b.is_none_or(|b| *a == b));
        if !fits {
            let want: Vec<String> = shape
                .iter()
                .map(|d| d.map_or("*".into(), |d| d.to_string()))
                .collect();
            return Err(self.bad(
                name,
                format!("has shape {s:?}, expected [{}]", want.join(", ")),
            ));
        }
        Ok((s.to_vec(), t.data()))
    }

    /// Whether tensor `name` exists.
    pub(crate) fn has(&self, name: &str) -> bool {
        self.st.tensor(name).is_ok()
    }

    pub(crate) fn f64s(
        &self,
        name: &str,
        shape: &[Option<usize>],
    ) -> Result<(Vec<usize>, Vec<f64>)> {
        let (s, d) = self.raw(name, Dtype::F64, shape)?;
        let v: Vec<f64> = d
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8-byte chunk")))
            .collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(self.bad(name, format!("value {i} is not finite")));
        }
        Ok((s, v))
    }

    pub(crate) fn u32s(
        &self,
        name: &str,
        shape: &[Option<usize>],
    ) -> Result<(Vec<usize>, Vec<u32>)> {
        let (s, d) = self.raw(name, Dtype::U32, shape)?;
        Ok((
            s,
            d.chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().expect("4-byte chunk")))
                .collect(),
        ))
    }

    pub(crate) fn u8s(&self, name: &str) -> Result<Vec<u8>> {
        Ok(self.raw(name, Dtype::U8, &[None])?.1.to_vec())
    }
}
