//! Adapters over the simulator crate's readers, so that the rest of the study does not depend
//! on their exact signatures (they were written concurrently with this crate).

use std::path::Path;
use suspension::frame::Frame;

/// Frames of an LF_DEM output folder (`par_*` + `int_*`), via `suspension::lfdem`.
pub fn read_lfdem(dir: &Path) -> Result<Vec<Frame>, String> {
    suspension::lfdem::read_folder(dir).map_err(|e| e.to_string())
}

/// The frames folder of a run folder: `RUN/frames` when it exists, else `RUN` itself.
pub fn frames_dir(dir: &Path) -> std::path::PathBuf {
    let sub = dir.join(suspension::frames_io::FRAMES_SUBDIR);
    if sub.is_dir() {
        sub
    } else {
        dir.to_path_buf()
    }
}
