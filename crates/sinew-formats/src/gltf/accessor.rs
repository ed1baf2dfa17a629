//! Bounds-checked accessor reads: every byte range is checked before it is touched, and a
//! count never allocates more than the buffer it reads could hold.

use gltf::accessor::{DataType, Dimensions};

use super::{GltfError, GltfErrorKind};

/// Largest element count of an accessor without a buffer view (all zeros).
const MAX_ZERO_ACCESSOR: usize = 1 << 20;

/// The bytes of each element of an accessor, and their component type.
type Elements<'s> = (Vec<&'s [u8]>, DataType);

/// Buffer bytes by buffer index.
pub(crate) struct Buffers<'a> {
    pub file: &'a str,
    pub data: &'a [gltf::buffer::Data],
}

fn comp_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn read_comp(t: DataType, normalized: bool, b: &[u8]) -> f32 {
    match t {
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::U8 if normalized => b[0] as f32 / 255.0,
        DataType::I8 if normalized => (b[0] as i8 as f32 / 127.0).max(-1.0),
        DataType::U16 if normalized => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
        DataType::I16 if normalized => {
            (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0)
        }
        DataType::U8 => b[0] as f32,
        DataType::I8 => b[0] as i8 as f32,
        DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f32,
        DataType::I16 => i16::from_le_bytes([b[0], b[1]]) as f32,
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

fn read_uint(t: DataType, b: &[u8]) -> Option<u32> {
    match t {
        DataType::U8 => Some(b[0] as u32),
        DataType::U16 => Some(u16::from_le_bytes([b[0], b[1]]) as u32),
        DataType::U32 => Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => None,
    }
}

impl Buffers<'_> {
    fn err(&self, a: &gltf::Accessor, message: impl Into<String>) -> GltfError {
        GltfError::new(self.file, format!("/accessors/{}", a.index()), message)
    }

    /// The bytes of each element (None for an accessor without a view: zeros).
    fn elements<'s>(
        &'s self,
        a: &gltf::Accessor,
        dims: usize,
    ) -> Result<Option<Elements<'s>>, GltfError> {
        if a.dimensions().multiplicity() != dims {
            return Err(self.err(
                a,
                format!(
                    "expected {dims} components per element, found {:?}",
                    a.dimensions()
                ),
            ));
        }
        let t = a.data_type();
        let elem = comp_size(t) * dims;
        let Some(view) = a.view() else {
            if a.count() > MAX_ZERO_ACCESSOR {
                return Err(GltfError::of(
                    self.file,
                    format!("/accessors/{}", a.index()),
                    GltfErrorKind::Limit(format!(
                        "{} zero elements without a buffer view is more than {MAX_ZERO_ACCESSOR}",
                        a.count()
                    )),
                ));
            }
            return Ok(None);
        };
        let buffer = self
            .data
            .get(view.buffer().index())
            .ok_or_else(|| self.err(a, format!("buffer {} is missing", view.buffer().index())))?;
        let vpath = format!("/bufferViews/{}", view.index());
        let vend = view
            .offset()
            .checked_add(view.length())
            .filter(|e| *e <= buffer.len())
            .ok_or_else(|| {
                GltfError::new(
                    self.file,
                    &vpath,
                    format!(
                        "bytes {}..+{} lie outside buffer {} ({} bytes)",
                        view.offset(),
                        view.length(),
                        view.buffer().index(),
                        buffer.len()
                    ),
                )
            })?;
        let vbytes = &buffer[view.offset()..vend];
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(GltfError::new(
                self.file,
                &vpath,
                format!("byteStride {stride} is smaller than the element size {elem}"),
            ));
        }
        let count = a.count();
        if count > 0 {
            let need = (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(a.offset()))
                .and_then(|x| x.checked_add(elem));
            if need.is_none_or(|n| n > vbytes.len()) {
                return Err(self.err(
                    a,
                    format!("{count} elements of {elem} bytes (stride {stride}) from offset {} do not fit in buffer view {} ({} bytes)", a.offset(), view.index(), vbytes.len()),
                ));
            }
        }
        Ok(Some((
            (0..count)
                .map(|i| &vbytes[a.offset() + i * stride..a.offset() + i * stride + elem])
                .collect(),
            t,
        )))
    }

    /// The bytes of a view's range `offset..offset + len` (checked against view and buffer).
    fn view_bytes(
        &self,
        view: &gltf::buffer::View,
        offset: usize,
        len: usize,
        path: &str,
    ) -> Result<&[u8], GltfError> {
        let buffer = self.data.get(view.buffer().index()).ok_or_else(|| {
            GltfError::new(
                self.file,
                path,
                format!("buffer {} is missing", view.buffer().index()),
            )
        })?;
        let start = view.offset().checked_add(offset);
        let end = start.and_then(|s| s.checked_add(len));
        match (start, end) {
            (Some(s), Some(e))
                if offset.checked_add(len).is_some_and(|x| x <= view.length())
                    && e <= buffer.len() =>
            {
                Ok(&buffer[s..e])
            }
            _ => Err(GltfError::new(
                self.file,
                path,
                format!(
                    "{len} bytes from offset {offset} do not fit in buffer view {} ({} bytes)",
                    view.index(),
                    view.length()
                ),
            )),
        }
    }

    /// The substitutions of a sparse accessor: (element index, element bytes), each index
    /// checked against the accessor's count; empty for a dense accessor.
    fn sparse<'s>(
        &'s self,
        a: &gltf::Accessor,
        elem: usize,
    ) -> Result<Vec<(usize, &'s [u8])>, GltfError> {
        let Some(sp) = a.sparse() else {
            return Ok(Vec::new());
        };
        let path = format!("/accessors/{}/sparse", a.index());
        let count = sp.count();
        if count > a.count() {
            return Err(GltfError::new(
                self.file,
                &path,
                format!("{count} substitutions for {} elements", a.count()),
            ));
        }
        let isize = match sp.indices().index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let ib = self.view_bytes(
            &sp.indices().view(),
            sp.indices().offset(),
            count * isize,
            &format!("{path}/indices"),
        )?;
        let vb = self.view_bytes(
            &sp.values().view(),
            sp.values().offset(),
            count * elem,
            &format!("{path}/values"),
        )?;
        let mut out = Vec::with_capacity(count);
        let mut previous = None;
        for k in 0..count {
            let b = &ib[k * isize..];
            let i = match isize {
                1 => b[0] as usize,
                2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
            };
            if i >= a.count() || previous.is_some_and(|p| i <= p) {
                return Err(GltfError::new(
                    self.file,
                    format!("{path}/indices"),
                    format!(
                        "index {k} is {i}: expected strictly increasing indices below the count {}",
                        a.count()
                    ),
                ));
            }
            previous = Some(i);
            out.push((i, &vb[k * elem..(k + 1) * elem]));
        }
        Ok(out)
    }

    /// Reads an accessor as `N` floats per element (normalised integers mapped per spec).
    pub fn floats<const N: usize>(&self, a: &gltf::Accessor) -> Result<Vec<[f32; N]>, GltfError> {
        let normalized = a.normalized();
        let t = a.data_type();
        if t != DataType::F32 && !normalized {
            return Err(self.err(
                a,
                format!("expected float or normalised integer components, found {t:?}"),
            ));
        }
        let cs = comp_size(t);
        let mut out: Vec<[f32; N]> = match self.elements(a, N)? {
            None => vec![[0.0; N]; a.count()],
            Some((els, t)) => els
                .iter()
                .map(|e| std::array::from_fn(|k| read_comp(t, normalized, &e[k * cs..])))
                .collect(),
        };
        for (i, e) in self.sparse(a, cs * N)? {
            out[i] = std::array::from_fn(|k| read_comp(t, normalized, &e[k * cs..]));
        }
        if let Some(i) = out.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
            return Err(self.err(a, format!("element {i} is not finite")));
        }
        Ok(out)
    }

    /// Reads an accessor of unsigned integers, `N` per element.
    pub fn uints<const N: usize>(&self, a: &gltf::Accessor) -> Result<Vec<[u32; N]>, GltfError> {
        if a.normalized() {
            return Err(self.err(a, "expected unsigned integers, found normalised components"));
        }
        let t = a.data_type();
        let cs = comp_size(t);
        let read = |e: &[u8]| {
            let mut v = [0u32; N];
            for (k, x) in v.iter_mut().enumerate() {
                *x = read_uint(t, &e[k * cs..]).ok_or_else(|| {
                    self.err(a, format!("expected unsigned integers, found {t:?}"))
                })?;
            }
            Ok(v)
        };
        let mut out: Vec<[u32; N]> = match self.elements(a, N)? {
            None => vec![[0; N]; a.count()],
            Some((els, _)) => els.iter().map(|e| read(e)).collect::<Result<_, _>>()?,
        };
        for (i, e) in self.sparse(a, cs * N)? {
            out[i] = read(e)?;
        }
        Ok(out)
    }

    /// Reads a MAT4 float accessor (column-major, as glam stores it).
    pub fn mat4s(&self, a: &gltf::Accessor) -> Result<Vec<glam::Mat4>, GltfError> {
        if a.dimensions() != Dimensions::Mat4 {
            return Err(self.err(a, format!("expected MAT4, found {:?}", a.dimensions())));
        }
        if a.data_type() != DataType::F32 {
            return Err(self.err(
                a,
                format!("expected float matrices, found {:?}", a.data_type()),
            ));
        }
        Ok(self
            .floats::<16>(a)?
            .iter()
            .map(glam::Mat4::from_cols_array)
            .collect())
    }
}
