//! The bytes behind a glTF document: its buffers and its images' encoded files, read and
//! bounds-checked here rather than by the `gltf` crate, which trusts offsets and lengths (an
//! image's view beyond its buffer panics there; an accessor beyond its view reads as absent, so
//! a NORMAL is dropped without a word), reads any file a URI names (`/dev/zero` without end)
//! and panics on a URI that is not UTF-8 once percent-decoded.

use gltf::buffer::Source;
use gltf::Document;
use std::path::{Path, PathBuf};

/// A buffer's or an image's bytes as read, with what names it in messages.
pub struct Bytes {
    pub label: String,
    /// The file a URI named, if it was one.
    pub path: Option<PathBuf>,
    pub data: Vec<u8>,
}

/// Every index that the `gltf` crate's own validation follows without a bounds check: the
/// POSITION accessor of each primitive (it panics on one out of range).
pub fn check_indices(root: &gltf::json::Root) -> Result<(), String> {
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(a) = primitive
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
            {
                if a.value() >= root.accessors.len() {
                    return Err(format!(
                        "mesh {m}, primitive {p}: POSITION is accessor {}, but the file has {}",
                        a.value(),
                        match root.accessors.len() {
                            0 => "no accessors".to_string(),
                            1 => "only accessor 0".to_string(),
                            n => format!("only accessors 0 to {}", n - 1),
                        }
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Every buffer view inside the length its buffer declares, every accessor (and each sparse
/// accessor's indices and values) inside its view. Lengths the file declares may be anything,
/// so the sums are checked too.
pub fn check_extents(doc: &Document) -> Result<(), String> {
    for v in doc.views() {
        let end = v.offset().checked_add(v.length());
        let buffer = v.buffer();
        if end.is_none_or(|end| end > buffer.length()) {
            return Err(format!(
                "buffer view {} ends beyond buffer {}'s {} bytes (offset {}, length {})",
                v.index(),
                buffer.index(),
                buffer.length(),
                v.offset(),
                v.length()
            ));
        }
    }
    let inside = |what: &str, view: &gltf::buffer::View, offset: usize, count: usize, size| {
        // The crate's readers take `count - 1` and split elements at the stride.
        if count == 0 {
            return Err(format!("{what} has no elements (glTF's minimum is 1)"));
        }
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(format!(
                "{what}: buffer view {}'s byteStride {stride} is less than its element's {size} bytes",
                view.index()
            ));
        }
        let end = (count - 1)
            .checked_mul(stride)
            .and_then(|s| s.checked_add(offset))
            .and_then(|s| s.checked_add(size));
        if end.is_none_or(|end| end > view.length()) {
            // Where a stride spaces the elements, the bytes they need by it are said.
            let spacing = match stride == size {
                true => String::new(),
                false => {
                    let need = (count as u128 - 1) * stride as u128 + offset as u128 + size as u128;
                    format!(", {stride} apart by the view's byteStride: {need} bytes")
                }
            };
            let elements = match count {
                1 => "1 element".to_string(),
                n => format!("{n} elements"),
            };
            return Err(format!(
                "{what} ({elements} of {size} bytes from byte {offset}{spacing}) ends \
                 beyond buffer view {}'s {} bytes",
                view.index(),
                view.length()
            ));
        }
        Ok(())
    };
    for a in doc.accessors() {
        let what = format!("accessor {}", a.index());
        if a.count() == 0 {
            return Err(format!("{what} has no elements (glTF's minimum is 1)"));
        }
        if let Some(view) = a.view() {
            inside(&what, &view, a.offset(), a.count(), a.size())?;
        } else {
            // Without a view the accessor is `count` zeros (and its sparse substitutes), all of
            // which the crate's reader makes, and traco copies: a few bytes may ask for TiBs.
            let need = (a.count() as u64).saturating_mul(a.size() as u64 + 24);
            if !crate::files::can_allocate(need) {
                return Err(format!(
                    "{what} has {} elements and no buffer view: about {} to read, which this machine cannot allocate",
                    a.count(),
                    crate::files::gib(need)
                ));
            }
        }
        if let Some(sparse) = a.sparse() {
            let (indices, values) = (sparse.indices(), sparse.values());
            let index_size = indices.index_type().size();
            let count = sparse.count();
            let sparse_what = format!("{what}'s sparse indices");
            inside(
                &sparse_what,
                &indices.view(),
                indices.offset(),
                count,
                index_size,
            )?;
            let sparse_what = format!("{what}'s sparse values");
            inside(
                &sparse_what,
                &values.view(),
                values.offset(),
                count,
                a.size(),
            )?;
        }
    }
    Ok(())
}

/// Each buffer's bytes, at least as many as it declares (a GLB's binary chunk is `blob`).
pub fn buffers(doc: &Document, base: &Path, blob: Option<Vec<u8>>) -> Result<Vec<Bytes>, String> {
    let mut blob = blob;
    let mut out = Vec::new();
    for b in doc.buffers() {
        let label = format!("buffer {}", b.index());
        let bytes = match b.source() {
            Source::Bin => Bytes {
                data: blob
                    .take()
                    .ok_or_else(|| format!("{label} is a binary chunk the file lacks"))?,
                label,
                path: None,
            },
            Source::Uri(uri) => uri_bytes(base, uri, label)?,
        };
        if bytes.data.len() < b.length() {
            // The file that is short, where the buffer is one.
            let file = bytes
                .path
                .as_ref()
                .map_or(String::new(), |p| format!(" ({})", p.display()));
            return Err(format!(
                "{}{file} has {} bytes of the {} it declares",
                bytes.label,
                bytes.data.len(),
                b.length()
            ));
        }
        out.push(bytes);
    }
    Ok(out)
}

/// `len` bytes of `view` from `offset` within it, if its buffer holds them.
fn view_bytes<'b>(
    buffers: &'b [Bytes],
    view: &gltf::buffer::View,
    offset: usize,
    len: usize,
) -> Option<&'b [u8]> {
    let start = view.offset().checked_add(offset)?;
    let b = buffers.get(view.buffer().index())?;
    b.data.get(start..start.checked_add(len)?)
}

/// Every sparse accessor's substitutes no more than its elements, its indices inside their
/// count and strictly increasing (glTF's rule): the crate's reader drops a substitute whose
/// index lies beyond, and matches indices in order, so from the first that does not increase
/// it drops every later substitute, without a word. It reads the indices, so it runs once the
/// buffers are read.
pub fn check_sparse_indices(doc: &Document, buffers: &[Bytes]) -> Result<(), String> {
    use gltf::accessor::sparse::IndexType;
    for a in doc.accessors() {
        let Some(sparse) = a.sparse() else { continue };
        if sparse.count() > a.count() {
            return Err(format!(
                "accessor {}'s sparse substitutes more elements than it has",
                a.index()
            ));
        }
        let indices = sparse.indices();
        let size = indices.index_type().size();
        let len = sparse.count() * size;
        let bytes =
            view_bytes(buffers, &indices.view(), indices.offset(), len).ok_or_else(|| {
                format!(
                    "accessor {}'s sparse indices lie outside their buffer",
                    a.index()
                )
            })?;
        let mut last = None;
        for chunk in bytes.chunks_exact(size) {
            let index = match indices.index_type() {
                IndexType::U8 => chunk[0] as usize,
                IndexType::U16 => u16::from_le_bytes([chunk[0], chunk[1]]) as usize,
                IndexType::U32 => {
                    u32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]) as usize
                }
            };
            if index >= a.count() {
                return Err(format!(
                    "accessor {}'s sparse index {index} is beyond its {} elements",
                    a.index(),
                    a.count()
                ));
            }
            // Out of order, this and every later substitute would be dropped by the reader.
            if let Some(before) = last.filter(|&l| index <= l) {
                return Err(format!(
                    "accessor {}'s sparse indices do not increase: {index} follows {before}",
                    a.index()
                ));
            }
            last = Some(index);
        }
    }
    Ok(())
}

/// Each image's encoded bytes, from its URI or its buffer view (checked by `check_extents`);
/// empty for an image that is not `needed`, which is then not read at all.
/// Read from the JSON: the crate's `Image::source` panics on an image with neither, or with a
/// view and no `mimeType` (which traco does not need: it tells the format by the contents).
pub fn images(
    doc: &Document,
    base: &Path,
    buffers: &[Bytes],
    needed: &dyn Fn(usize) -> bool,
) -> Result<Vec<Bytes>, String> {
    let views: Vec<gltf::buffer::View> = doc.views().collect();
    let root = doc.as_json();
    (root.images.iter().enumerate())
        .map(|(i, image)| {
            let label = format!("image {i}");
            if !needed(i) {
                return Ok(Bytes {
                    label,
                    path: None,
                    data: Vec::new(),
                });
            }
            match (&image.uri, image.buffer_view) {
                (Some(uri), _) => uri_bytes(base, uri, label),
                (None, Some(v)) => {
                    let view = views.get(v.value()).ok_or_else(|| {
                        format!("{label}: buffer view {} does not exist", v.value())
                    })?;
                    let data = view_bytes(buffers, view, 0, view.length())
                        .ok_or_else(|| format!("{label}: its buffer view lies outside its buffer"))?
                        .to_vec();
                    Ok(Bytes {
                        label,
                        path: None,
                        data,
                    })
                }
                (None, None) => Err(format!("{label} has neither a uri nor a bufferView")),
            }
        })
        .collect()
}

/// The bytes `uri` names: a data URI, or a regular file, a relative path (in a `file:` URI
/// too) against `base`, the glTF file's directory, never the working directory.
fn uri_bytes(base: &Path, uri: &str, label: String) -> Result<Bytes, String> {
    if uri.starts_with("data:") {
        // The crate would decode any other data URI as base64 too, and fail in its words.
        if !uri.contains(";base64,") {
            return Err(format!(
                "{label}'s data URI is not base64 (`data:TYPE;base64,…`), the one encoding glTF's are in"
            ));
        }
        // The crate decodes data URIs itself (base64), without touching the file system; its
        // message is a sentence ("Invalid byte 33, offset 0."), said here as a clause.
        let data = gltf::buffer::Data::from_source(Source::Uri(uri), None).map_err(|e| {
            let text = e.to_string();
            let text = text.trim_end_matches('.');
            let mut chars = text.chars();
            let first = chars.next().map(|c| c.to_lowercase().to_string());
            format!(
                "{label}'s data URI: {}{}",
                first.unwrap_or_default(),
                chars.as_str()
            )
        })?;
        return Ok(Bytes {
            label,
            path: None,
            data: data.0,
        });
    }
    let path = match uri.strip_prefix("file://") {
        // After `//` comes the host: none, or this machine's name for itself.
        Some(rest) => match rest.strip_prefix("localhost").unwrap_or(rest) {
            p if p.starts_with('/') => p,
            _ => {
                return Err(format!(
                    "{label}: {uri:?} names a host; only files on this machine are read"
                ))
            }
        },
        None if uri.starts_with("file:") => &uri["file:".len()..],
        None if uri.contains(':') => {
            return Err(format!(
                "{label}: the URI scheme of {uri:?} is not supported"
            ))
        }
        None => uri,
    };
    // `join` keeps an absolute path as it is.
    let path = base.join(percent_decoded(path).map_err(|e| format!("{label}: {e}"))?);
    let cannot =
        |e: &dyn std::fmt::Display| format!("{label}: cannot read {}: {e}", path.display());
    let data = crate::files::read_file(&path).map_err(|e| cannot(&e))?;
    Ok(Bytes {
        label,
        path: Some(path),
        data,
    })
}

/// `%XX` escapes replaced by their bytes, which must then be UTF-8. A `%` not followed by two
/// hex digits stays as it is (`100%.png`), as the `gltf` crate reads it.
fn percent_decoded(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escape = bytes
            .get(i + 1..i + 3)
            .filter(|h| h.iter().all(u8::is_ascii_hexdigit));
        match (bytes[i], escape) {
            (b'%', Some(hex)) => {
                let digit = |c: u8| (c as char).to_digit(16).unwrap_or(0) as u8;
                out.push(digit(hex[0]) * 16 + digit(hex[1]));
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).map_err(|_| format!("{s:?} is not UTF-8 once decoded"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_escapes_decode_and_only_bytes_that_are_not_utf8_are_errors() {
        assert_eq!(percent_decoded("a%20b%2Fc.bin").unwrap(), "a b/c.bin");
        assert_eq!(percent_decoded("plain.png").unwrap(), "plain.png");
        // A % that escapes nothing stays, as the gltf crate keeps it; a sign is no hex digit.
        assert_eq!(percent_decoded("100%.png").unwrap(), "100%.png");
        assert_eq!(percent_decoded("a%2").unwrap(), "a%2");
        assert_eq!(percent_decoded("a%zz").unwrap(), "a%zz");
        assert_eq!(percent_decoded("a%+A").unwrap(), "a%+A");
        // Negative control: bytes that are not UTF-8.
        let e = percent_decoded("a%FF.bin").unwrap_err();
        assert!(e.contains("not UTF-8"), "{e}");
    }

    #[test]
    fn a_relative_file_uri_is_read_beside_the_gltf_file_not_in_the_working_directory() {
        let dir = std::env::temp_dir().join(format!("traco-uri-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/b.bin"), b"abc").unwrap();
        for uri in ["file:sub/b.bin", "sub/b.bin", "sub%2Fb.bin"] {
            let got = uri_bytes(&dir, uri, "buffer 0".into()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(got.data, b"abc", "{uri}");
            assert_eq!(got.path.as_deref(), Some(dir.join("sub/b.bin").as_path()));
        }
        for host in ["", "localhost"] {
            let absolute = format!("file://{host}{}", dir.join("sub/b.bin").display());
            let got = uri_bytes(Path::new("/nowhere"), &absolute, "b".into());
            assert_eq!(got.unwrap().data, b"abc", "{absolute}");
        }
        // Another host is refused, not read as a directory beside the file.
        std::fs::create_dir_all(dir.join("elsewhere/sub")).unwrap();
        std::fs::write(dir.join("elsewhere/sub/b.bin"), b"abc").unwrap();
        let e = uri_bytes(&dir, "file://elsewhere/sub/b.bin", "b".into())
            .err()
            .unwrap();
        assert!(e.contains("names a host"), "{e}");
        // Negative control: against another base the relative URI names nothing.
        let e = uri_bytes(Path::new("/nowhere"), "file:sub/b.bin", "buffer 0".into())
            .err()
            .unwrap();
        assert!(e.contains("cannot read /nowhere/sub/b.bin"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
