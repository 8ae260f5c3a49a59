//! Reading the files a user names: scenes, meshes, textures, glTF buffers, images to compare and
//! pieces to merge; and whether an output can be written before any work.

use std::path::Path;

/// The contents of the file `path`, which must be a regular file: a device or a FIFO (say
/// `/dev/zero`) could be read without end, or block forever.
pub fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(std::io::Error::other("it is a directory"));
    }
    if !meta.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    std::fs::read(path)
}

/// Whether `output` can be written: it is no directory, and its directory exists and takes a
/// file. Checked before any work, so that none ends in "cannot write"; the message names both.
pub fn writable(output: &Path) -> Result<(), String> {
    if !output.is_dir() && output.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return Err(format!(
            "{}: names a directory, which does not exist: name the file, as in {}out.png",
            output.display(),
            output.display()
        ));
    }
    // A device or FIFO is written in place; a link, where it leads.
    let target = match crate::outputs::destination(output) {
        crate::outputs::Destination::Stream(_) => return Ok(()),
        crate::outputs::Destination::File(target) => target,
        crate::outputs::Destination::Nowhere => {
            return Err(format!(
                "{}: cannot write: {}",
                output.display(),
                crate::outputs::links_loop()
            ))
        }
    };
    let output = target.as_path();
    if output.is_dir() {
        return Err(format!(
            "{}: cannot write: it is a directory",
            output.display()
        ));
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        let what = if dir.exists() {
            "is not a directory"
        } else {
            "does not exist"
        };
        return Err(format!(
            "{}: cannot write: {} {what}",
            output.display(),
            dir.display()
        ));
    }
    // As long a name as the output's, so that one the file system refuses for its length
    // fails here rather than after the work.
    let mut name = format!(".traco-write-test.{}", std::process::id());
    let length = output.file_name().map_or(0, |n| n.len());
    name.extend(std::iter::repeat_n('x', length.saturating_sub(name.len())));
    let probe = dir.join(name);
    match crate::outputs::can_create(&probe) {
        Ok(()) => Ok(()),
        // A directory that is there but takes no new files (/proc): the system's "No such file
        // or directory" alone would read as though it were missing.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!(
            "{}: cannot write in {}: it takes no new files ({e})",
            output.display(),
            dir.display()
        )),
        Err(e) => Err(format!(
            "{}: cannot write in {}: {e}",
            output.display(),
            dir.display()
        )),
    }
}

/// Whether the allocator grants `bytes` now: asked before work whose buffers would otherwise
/// abort the process where they are made (a film, a decoded texture, a glTF accessor).
pub fn can_allocate(bytes: u64) -> bool {
    usize::try_from(bytes)
        .ok()
        .is_some_and(|n| Vec::<u8>::new().try_reserve_exact(n).is_ok())
}

/// What the scene asks of this machine's memory beyond what it grants: the render's caller
/// names the scene file before it, as for every other refusal of the scene.
#[derive(Debug)]
pub struct Unaffordable(pub String);

impl std::fmt::Display for Unaffordable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Unaffordable {}

/// `bytes` in GiB, to a tenth, for the messages of what cannot be allocated.
pub fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
}

/// The image decoder's limits for an input of at most `side` pixels a side: the side is the
/// rule, not the decoder's default allowance of 512 MiB (an 8192² RGB EXR needs more).
pub fn image_limits(side: u32) -> image::Limits {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(side);
    limits.max_image_height = Some(side);
    limits.max_alloc = None;
    limits
}

/// An empty file, refused as one before any decoder names it by what it lacks.
pub fn not_empty(bytes: &[u8]) -> Result<(), String> {
    match bytes.is_empty() {
        true => Err("the file is empty".to_string()),
        false => Ok(()),
    }
}

/// An EXR decoder's fault in words: an EXR (by its magic number) whose pixels reach past its
/// end, a copy that stopped or a damaged offset table, said as such, not as the decoder's
/// "reference to missing bytes"; any other fault in the decoder's words.
pub fn exr_fault(e: impl std::fmt::Display, bytes: &[u8]) -> String {
    let said = e.to_string();
    let exr = bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]);
    match exr && (said.contains("missing bytes") || said.contains("fill whole buffer")) {
        true => format!(
            "cut short or damaged: its {} bytes end before its pixels do",
            bytes.len()
        ),
        false => said,
    }
}

/// Whether every layer of the EXR file `bytes` is at most `side` pixels a side, and its largest
/// one's f32 RGB pixels can be decoded, read from its headers alone: its decoder allocates a
/// layer's pixels as soon as it has read them, so a header of a few bytes could ask for more
/// memory than there is. Headers that do not parse pass, for the decoder to say why. The
/// headers, where they parse, for the caller to read further.
pub fn exr_within(bytes: &[u8], side: usize) -> Result<Option<exr::meta::MetaData>, String> {
    let Ok(meta) = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
    else {
        return Ok(None);
    };
    let sizes = || meta.headers.iter().map(|h| h.layer_size);
    if let Some(s) = sizes().find(|s| s.width() > side || s.height() > side) {
        return Err(format!(
            "a layer of {}x{} pixels, beyond {side} a side",
            s.width(),
            s.height()
        ));
    }
    // Twice the f32 RGB pixels: the decoder's own buffers beside them (a 4096×2048 piece under
    // `ulimit -v 400000` was granted its 12 bytes a pixel, then aborted while decoding).
    match sizes().max_by_key(|s| s.area()) {
        Some(s) if !can_allocate(s.area() as u64 * 24) => Err(format!(
            "a layer of {}x{} pixels needs about {} to read, which this machine cannot allocate",
            s.width(),
            s.height(),
            gib(s.area() as u64 * 24)
        )),
        _ => Ok(Some(meta)),
    }
}

/// What tells the file at `path` from every other, through symbolic and hard links and `..`;
/// None where it does not exist.
pub fn file_id(path: &Path) -> Option<FileId> {
    // By device and inode where there are such, so that a hard link counts too.
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path).ok()?;
        Some(FileId::Inode(m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    path.canonicalize().ok().map(FileId::Path)
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum FileId {
    Inode(u64, u64),
    Path(std::path::PathBuf),
}

/// Whether `a` and `b` name one file that exists (`file_id`).
pub fn same_file(a: &Path, b: &Path) -> bool {
    file_id(a).is_some_and(|id| file_id(b) == Some(id))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_exr_that_ends_before_its_pixels_is_said_to_be_cut_short() {
        let magic = [0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0];
        let missing = "invalid: reference to missing bytes";
        assert_eq!(
            exr_fault(missing, &magic),
            "cut short or damaged: its 8 bytes end before its pixels do"
        );
        // Not an EXR by its first bytes (two bytes named .exr), or another fault: the
        // decoder's words.
        assert_eq!(
            exr_fault("failed to fill whole buffer", b"ab"),
            "failed to fill whole buffer"
        );
        assert_eq!(
            exr_fault("invalid: channel name", &magic),
            "invalid: channel name"
        );
        assert_eq!(not_empty(b""), Err("the file is empty".to_string()));
        assert_eq!(not_empty(b"x"), Ok(()));
    }
}
