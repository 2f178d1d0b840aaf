//! Checked reading of data files: trains, bridges, profile tables, aerodynamic tables, recorded
//! accelerograms.
//!
//! This module sits at the bottom of the layers, beside [`crate::interface`]: the physics modules that
//! read files use it, and it uses nothing of the crate. It has three parts:
//! - [`read_text`]: a file's text, refused above [`MAX_FILE_BYTES`] before anything is allocated;
//! - [`Fields`]: checked field readers (finite, positive, within bounds, counts with a limit, non-empty
//!   lists, known names, sizes derived from several fields) whose [`FieldError`] names the file, the key
//!   as a dotted path (`car[2].bogie.mass`, or `line 7` in a table), what was expected and what came;
//! - [`resolve`]: the one rule by which a file named in a parameter or a data file is found
//!   (a *name* only in the resources folder the caller gives, a *path* as given).

pub mod accelerogram;
mod fields;
mod resource;

pub use fields::{dotted, FieldError, Fields};
pub use resource::{is_name, resolve, NotFound, ResourceKind, AERO_TABLES, BRIDGES, TRAINS};

use std::io::Read;
use std::path::Path;

/// Largest data file read, bytes: 64 MiB. The largest shipped data file (the creep table) is 1.4 MB,
/// and a profile, train or bridge file is a few kB; the limit refuses a wrong file (an archive, a
/// device, a log) before its text is held in memory.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// The text of a data file, refused (`InvalidData`) when it is larger than [`MAX_FILE_BYTES`] or is
/// not UTF-8. The size is checked on the open file's metadata and again while reading, so a file that
/// grows (or a device without a size) cannot make the read unbounded.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "expected a file, found a folder"));
    }
    let too_large = |n: u64| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("expected a data file of at most {MAX_FILE_BYTES} bytes, found {n} bytes or more"),
        )
    };
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("expected UTF-8 text, found an invalid byte at offset {}", e.utf8_error().valid_up_to()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_text_refuses_folders_and_binary() {
        let dir = std::env::temp_dir().join(format!("railbridge-datafile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(read_text(&dir).unwrap_err().to_string().contains("folder"));
        let bin = dir.join("bin.dat");
        std::fs::write(&bin, [b'a', b'b', 0xff, b'c']).unwrap();
        let e = read_text(&bin).unwrap_err().to_string();
        assert!(e.contains("UTF-8") && e.contains("offset 2"), "{e}");
        let ok = dir.join("ok.txt");
        std::fs::write(&ok, "x = 1\n").unwrap();
        assert_eq!(read_text(&ok).unwrap(), "x = 1\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
