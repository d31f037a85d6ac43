//! The checkpoint file format: a fixed header, then the payload in bincode (serde, standard
//! configuration: little-endian, variable-length integers, floats and f32 blocks as raw bytes).
//!
//! ```text
//! offset  size  field
//!      0     8  magic "C2HRLCKP"
//!      8     4  format version (u32 LE)
//!     12     8  payload length in bytes (u64 LE)
//!     20     4  CRC-32 (IEEE) of the payload (u32 LE)
//!     24     …  payload
//! ```
//!
//! A file is written atomically (`crate::files`), so a reader sees a complete file or none. Reading checks magic, version, length and checksum
//! *before* decoding anything, so a truncated or corrupt file is reported and never
//! half-loaded (nor can a corrupt length field make the decoder allocate gigabytes).

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

const MAGIC: &[u8; 8] = b"C2HRLCKP";
const HEADER: usize = 24;

/// The version of the format *and* of every serialised state in it: bump it whenever a state
/// type changes shape (a field added, removed or reordered), so that old files are refused
/// with a clear message instead of misread.
pub const FORMAT_VERSION: u32 = 4;

/// Why a checkpoint file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {reason}", path.display())]
    Invalid { path: PathBuf, reason: String },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> FileError + '_ {
    move |source| FileError::Io { path: path.to_owned(), source }
}

fn invalid(path: &Path, reason: impl Into<String>) -> FileError {
    FileError::Invalid { path: path.to_owned(), reason: reason.into() }
}

/// Counts and checksums what goes through it.
struct Summing<W> {
    inner: W,
    crc: crc32fast::Hasher,
    bytes: u64,
}

impl<W: Write> Write for Summing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `value` to `path` atomically ([`crate::files::write_atomically_with`]); returns the
/// file's size in bytes.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<u64, FileError> {
    let mut failure = None;
    let written = crate::files::write_atomically_with(path, |file| {
        write_to(file, value, path).map_err(|e| {
            failure = Some(e);
            std::io::Error::other("checkpoint not written")
        })
    });
    match (written, failure) {
        (_, Some(error)) => Err(error),
        (Ok(size), None) => Ok(size),
        (Err(source), None) => Err(FileError::Io { path: path.to_owned(), source }),
    }
}

/// The header and the payload into `file` (at its start; it becomes `path`, which errors name).
fn write_to<T: Serialize>(file: &mut File, value: &T, path: &Path) -> Result<u64, FileError> {
    let temp = path;
    file.write_all(&[0; HEADER]).map_err(io(temp))?;
    // Buffered above the checksum, so the CRC runs over 1 MiB blocks, not 4-byte floats.
    let mut out = BufWriter::with_capacity(
        1 << 20,
        Summing { inner: &mut *file, crc: crc32fast::Hasher::new(), bytes: 0 },
    );
    bincode::serde::encode_into_std_write(value, &mut out, bincode::config::standard())
        .map_err(|e| invalid(temp, format!("cannot encode the state: {e}")))?;
    let summing =
        out.into_inner().map_err(|e| FileError::Io { path: temp.to_owned(), source: e.into_error() })?;
    let (crc, bytes) = (summing.crc.finalize(), summing.bytes);
    let mut header = Vec::with_capacity(HEADER);
    header.extend_from_slice(MAGIC);
    header.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    header.extend_from_slice(&bytes.to_le_bytes());
    header.extend_from_slice(&crc.to_le_bytes());
    file.seek(SeekFrom::Start(0)).map_err(io(temp))?;
    file.write_all(&header).map_err(io(temp))?;
    Ok(HEADER as u64 + bytes)
}

/// Reads a file written by [`write`], verified first.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, FileError> {
    let mut file = File::open(path).map_err(io(path))?;
    let size = file.metadata().map_err(io(path))?.len();
    let mut header = [0u8; HEADER];
    if size < HEADER as u64 {
        return Err(invalid(path, format!("truncated: {size} bytes, shorter than the {HEADER}-byte header")));
    }
    file.read_exact(&mut header).map_err(io(path))?;
    if &header[..8] != MAGIC {
        return Err(invalid(path, "not a c2hrl checkpoint (wrong magic bytes)"));
    }
    let field = |range: std::ops::Range<usize>| {
        header[range].iter().rev().fold(0u64, |v, &b| (v << 8) | u64::from(b))
    };
    let version = field(8..12) as u32;
    if version != FORMAT_VERSION {
        return Err(invalid(
            path,
            format!("written in checkpoint format {version}; this build reads format {FORMAT_VERSION}"),
        ));
    }
    let (length, crc) = (field(12..20), field(20..24) as u32);
    if size != HEADER as u64 + length {
        return Err(invalid(
            path,
            format!(
                "truncated or padded: {} payload bytes where the header says {length}",
                size - HEADER as u64
            ),
        ));
    }
    // Pass 1: the checksum.
    let mut hasher = crc32fast::Hasher::new();
    let mut buffer = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut buffer).map_err(io(path))?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    if hasher.finalize() != crc {
        return Err(invalid(path, "checksum mismatch: the file is corrupt"));
    }
    // Pass 2: decode, never reading past the payload.
    file.seek(SeekFrom::Start(HEADER as u64)).map_err(io(path))?;
    let mut payload = BufReader::with_capacity(1 << 20, file.take(length));
    bincode::serde::decode_from_std_read(&mut payload, bincode::config::standard())
        .map_err(|e| invalid(path, format!("cannot decode the state: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Vec<f32>, String, u64) {
        ((0..1_000).map(|i| i as f32 * 0.5).collect(), "state".into(), 42)
    }

    fn written() -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("step-1.ckpt");
        let size = write(&path, &sample()).unwrap();
        assert_eq!(size, std::fs::metadata(&path).unwrap().len());
        (dir, path)
    }

    fn reason(path: &Path) -> String {
        match read::<(Vec<f32>, String, u64)>(path) {
            Err(FileError::Invalid { reason, .. }) => reason,
            other => panic!("expected an invalid file, got {other:?}"),
        }
    }

    #[test]
    fn a_checkpoint_reads_back_exactly_and_leaves_no_partial_file() {
        let (dir, path) = written();
        assert_eq!(read::<(Vec<f32>, String, u64)>(&path).unwrap(), sample());
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("step-1.ckpt")]);
    }

    #[test]
    fn truncated_or_flipped_files_are_refused_before_decoding() {
        let (_dir, path) = written();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
        assert!(reason(&path).contains("truncated"), "{}", reason(&path));
        std::fs::write(&path, &bytes[..10]).unwrap();
        assert!(reason(&path).contains("shorter than the 24-byte header"));
        let mut flipped = bytes.clone();
        flipped[HEADER + 100] ^= 0x01;
        std::fs::write(&path, &flipped).unwrap();
        assert!(reason(&path).contains("checksum mismatch"));
    }

    #[test]
    fn another_format_version_or_a_foreign_file_is_refused() {
        let (_dir, path) = written();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let why = reason(&path);
        assert!(
            why.contains(&format!("format {}", FORMAT_VERSION + 1)) && why.contains("reads format"),
            "{why}"
        );
        bytes[..8].copy_from_slice(b"PAR1PAR1");
        std::fs::write(&path, &bytes).unwrap();
        assert!(reason(&path).contains("not a c2hrl checkpoint"));
    }
}
