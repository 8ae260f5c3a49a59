//! Reading the files a user names: scenes, meshes, textures, glTF buffers, images to compare and
//! pieces to merge.

use std::path::Path;

/// The contents of the file `path`, which must be a regular file: a device or a FIFO (say
/// `/dev/zero`) could be read without end, or block forever.
pub fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    std::fs::read(path)
}
