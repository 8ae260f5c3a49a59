//! How the packed scene's arrays and the ray counters are bound (uniform, storage, or a storage
//! array in parts), checked against the adapter's limits before any GPU allocation.

use super::interface::{
    ArrayBinding, MAX_PARTS, SCENE_ARRAYS, SCENE_ARRAY_COUNT, TILE_COUNTER_BYTES,
};
use super::pack::PackedScene;
use anyhow::Result;

/// A scene array as the kernel binds it, and where each of its bindings' bytes lie in the
/// packed array: ranges of it rather than copies, since ten million triangles or an 8192²
/// texture are hundreds of MiB.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundArray {
    pub binding: ArrayBinding,
    /// One entry unless split; never empty (wgpu cannot bind an empty buffer).
    pub parts: Vec<Part>,
}

/// One binding of a scene array: a range of the packed bytes, padded with zeros to `size`.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub range: std::ops::Range<usize>,
    pub size: u64,
}

impl Part {
    /// The binding's bytes, of the packed array's `bytes`: borrowed unless padded (a uniform
    /// array to a power of two, an empty one to one element: small either way).
    pub fn bytes<'a>(&self, bytes: &'a [u8]) -> std::borrow::Cow<'a, [u8]> {
        let data = &bytes[self.range.clone()];
        match self.size as usize == data.len() {
            true => std::borrow::Cow::Borrowed(data),
            false => {
                let mut padded = data.to_vec();
                padded.resize(self.size as usize, 0);
                std::borrow::Cow::Owned(padded)
            }
        }
    }
}

pub fn counter_bytes(tiles: usize) -> u64 {
    tiles as u64 * TILE_COUNTER_BYTES
}

/// A scene array of `len` bytes as the kernel binds it: a uniform array (padded to a power of
/// two, so that few kernel variants exist) when it fits the uniform limit, else a storage
/// array, in parts of at most `part_limit` bytes when it is splittable.
fn bind_array(
    len: usize,
    element: usize,
    uniform_limit: u64,
    part_limit: Option<u64>,
) -> BoundArray {
    // An empty array is bound as one zeroed element.
    let length = (len / element).max(1).next_power_of_two();
    if (length * element) as u64 <= uniform_limit {
        return BoundArray {
            binding: ArrayBinding::Uniform(length as u32),
            parts: vec![Part {
                range: 0..len,
                size: (length * element) as u64,
            }],
        };
    }
    let chunk = part_limit.map_or(usize::MAX, |l| (l as usize / element).max(1));
    let step = chunk.saturating_mul(element);
    let parts: Vec<Part> = match len {
        0 => vec![Part {
            range: 0..0,
            size: element as u64,
        }],
        _ => (0..len)
            .step_by(step)
            .map(|start| {
                let range = start..len.min(start.saturating_add(step));
                let size = range.len() as u64;
                Part { range, size }
            })
            .collect(),
    };
    BoundArray {
        binding: match parts.len() {
            1 => ArrayBinding::Storage,
            n => ArrayBinding::Split {
                chunk: chunk as u32,
                parts: n as u32,
            },
        },
        parts,
    }
}

/// Every scene array bound. `part_limit`: the most bytes of one part of a splittable array,
/// which is uniform only when it fits that too.
pub fn bind_arrays(
    packed: &PackedScene,
    uniform_limit: u64,
    part_limit: u64,
) -> [BoundArray; SCENE_ARRAY_COUNT] {
    let bytes = packed.arrays.bytes();
    std::array::from_fn(|i| {
        let a = &SCENE_ARRAYS[i];
        let part = a.split_accessor.map(|_| part_limit);
        let uniform = part.map_or(uniform_limit, |p| p.min(uniform_limit));
        bind_array(bytes[i].len(), a.element_size, uniform, part)
    })
}

/// The most bytes one storage binding may hold on this adapter.
pub fn binding_limit(limits: &wgpu::Limits) -> u64 {
    limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size)
}

/// A scene or setting beyond what the adapter offers (its limits, f32, ray queries): bad input
/// (exit status 2), not a failure of traco's.
#[derive(Debug, thiserror::Error)]
// The message alone: the way to the CPU path is the command's to say (`in_file`).
#[error("{message}")]
pub struct BeyondAdapter {
    pub message: String,
    /// Beyond the GPU path's f32, which the scene alone decides (not the adapter, not the
    /// piece): `auto` may then take the CPU path, every piece of a frame alike.
    pub beyond_f32: bool,
    /// The scene file's line and column of what goes beyond, where one thing does (a mesh).
    pub place: Option<(usize, usize)>,
}

impl BeyondAdapter {
    pub fn limit(message: String) -> Self {
        BeyondAdapter {
            message,
            beyond_f32: false,
            place: None,
        }
    }

    /// One line for the scene file `file`: at the place where there is one, as load errors are,
    /// with `cpu`, the command's way to the CPU path, where that path renders it.
    pub fn in_file(&self, file: &std::path::Path, cpu: &str) -> String {
        let at = match self.place {
            Some((line, column)) => format!("{}:{line}:{column}", file.display()),
            None => file.display().to_string(),
        };
        let hint = match self.beyond_f32 {
            true => format!("; use {cpu}"),
            false => String::new(),
        };
        format!("{at}: {}{hint}", self.message)
    }
}

/// Returns the error of a limit the scene goes beyond.
macro_rules! beyond {
    ($($arg:tt)*) => {
        return Err(BeyondAdapter::limit(format!($($arg)*)).into())
    };
}

/// A clear error, before any GPU allocation, for a scene that does not fit the adapter's limits.
pub fn check_limits(
    limits: &wgpu::Limits,
    device: &str,
    arrays: &[BoundArray; SCENE_ARRAY_COUNT],
    tiles: usize,
    part_limit: u64,
) -> Result<()> {
    let limit = binding_limit(limits);
    // The accumulator and the ray counters.
    let mut bindings = 2;
    for (array, decl) in arrays.iter().zip(&SCENE_ARRAYS) {
        if let ArrayBinding::Uniform(_) = array.binding {
            continue;
        }
        let what = decl.what;
        let size: u64 = array.parts.iter().map(|p| p.size).sum();
        if array.parts.len() as u32 > MAX_PARTS {
            beyond!(
                "the {what} would take {}: more than {MAX_PARTS} storage buffers of {}",
                byte_size(size),
                byte_size(part_limit)
            );
        }
        if array.parts.iter().any(|p| p.size > limit) {
            beyond!(
                "the {what} would take {}, but {device} allows {} per storage buffer",
                byte_size(size),
                byte_size(limit)
            );
        }
        bindings += array.parts.len() as u32;
    }
    let counters = counter_bytes(tiles);
    if counters > limit {
        beyond!(
            "the ray counters would take {}, but {device} allows {} per storage buffer",
            byte_size(counters),
            byte_size(limit)
        );
    }
    if bindings > limits.max_storage_buffers_per_shader_stage {
        beyond!(
            "the scene needs {bindings} storage buffers, but {device} allows {} per shader",
            limits.max_storage_buffers_per_shader_stage
        );
    }
    Ok(())
}

pub fn byte_size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} bytes"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::pack::pack;
    use crate::scene::Scene;

    fn showcase() -> Scene {
        crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap()
    }

    #[test]
    fn a_scene_beyond_the_adapter_limits_is_a_clear_error() {
        let packed = pack(&showcase(), false);
        let limits = wgpu::Limits::default();
        let big = binding_limit(&limits);
        check_limits(&limits, "big", &bind_arrays(&packed, 64 << 10, big), 4, big).unwrap();
        // Every array in storage, in bindings of at most 256 bytes: the instances cannot be split.
        let tiny = wgpu::Limits {
            max_storage_buffer_binding_size: 256,
            ..wgpu::Limits::default()
        };
        let arrays = bind_arrays(&packed, 0, 256);
        assert!(matches!(arrays[1].binding, ArrayBinding::Split { parts, .. } if parts > 1));
        let e = check_limits(&tiny, "tiny", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        let size = std::mem::size_of_val(packed.arrays.instances.as_slice());
        assert_eq!(
            e,
            format!(
                "the instances would take {}, but tiny allows 256 bytes per storage buffer",
                byte_size(size as u64)
            )
        );
        // Vertices split into more parts than the kernel binds.
        let arrays = bind_arrays(&packed, 64 << 10, 256);
        let e = check_limits(&limits, "big", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("the geometry (vertices, normals, uvs, BVH nodes) would take"),
            "{e}"
        );
        assert!(
            e.ends_with("more than 15 storage buffers of 256 bytes"),
            "{e}"
        );
        // More storage bindings than the adapter has.
        let few = wgpu::Limits {
            max_storage_buffers_per_shader_stage: 4,
            ..wgpu::Limits::default()
        };
        let arrays = bind_arrays(&packed, 0, 4096);
        let e = check_limits(&few, "few", &arrays, 4, 4096)
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("storage buffers, but few allows 4 per shader"),
            "{e}"
        );
    }

    #[test]
    fn split_arrays_keep_every_element_in_order() {
        let items: Vec<[f32; 4]> = (0..1000).map(|i| [i as f32; 4]).collect();
        let bytes: &[u8] = bytemuck::cast_slice(&items);
        let a = bind_array(bytes.len(), 16, 0, Some(16 * 300));
        assert_eq!(
            a.binding,
            ArrayBinding::Split {
                chunk: 300,
                parts: 4
            }
        );
        let parts: Vec<_> = a.parts.iter().map(|p| p.bytes(bytes)).collect();
        assert_eq!(parts.concat(), bytes);
        // Borrowed, not copied.
        assert!(parts
            .iter()
            .all(|p| matches!(p, std::borrow::Cow::Borrowed(_))));
        let whole = bind_array(bytes.len(), 16, 0, Some(16 * 1000));
        assert_eq!(
            (whole.binding, whole.parts.len()),
            (ArrayBinding::Storage, 1)
        );
    }

    #[test]
    fn empty_arrays_are_bound_as_one_zeroed_element() {
        let uniform = bind_array(0, 48, 1 << 16, None);
        assert_eq!(uniform.binding, ArrayBinding::Uniform(1));
        assert_eq!(uniform.parts[0].bytes(&[]), vec![0u8; 48]);
        let storage = bind_array(0, 48, 0, None);
        assert_eq!(storage.binding, ArrayBinding::Storage);
        assert_eq!(storage.parts[0].bytes(&[]), vec![0u8; 48]);
        // A uniform array is padded to a power of two of elements.
        let three = bind_array(3 * 16, 16, 1 << 16, None);
        assert_eq!(three.binding, ArrayBinding::Uniform(4));
        let bytes = [7u8; 48];
        assert_eq!(
            three.parts[0].bytes(&bytes),
            [&[7u8; 48][..], &[0; 16]].concat()
        );
    }
}
