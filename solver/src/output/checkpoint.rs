//! Checkpoints: the complete state of a run in an exact binary form, so that a resumed run
//! continues bit for bit as the uninterrupted one would have.
//!
//! A checkpoint is a flat byte string written by a [`StateWriter`] and read back in the same
//! order by a [`StateReader`]. Every `f64` is stored as its IEEE 754 bit pattern (little
//! endian), so NaN payloads, infinities and signed zeros survive, which no decimal form
//! guarantees. Each piece of state starts with a named section tag, so that a reader that
//! gets out of step (a model whose state layout changed) fails with the section's name
//! instead of reading garbage.
//!
//! The file (`RUN/checkpoint.bin`, [`CHECKPOINT_FILE`]) is
//!
//! ```text
//! magic "softjet-checkpoint\n" · format version u32 · payload length u64 · payload ·
//! FNV-1a 64 of the payload
//! ```
//!
//! and is replaced atomically (written to `checkpoint.bin.tmp`, then renamed), so a kill of the
//! process at any moment leaves either the previous checkpoint or the new one, never half of
//! one. The file is not `fsync`ed: that guards against a power loss, not a killed process, and
//! would cost a lumped swim (40 checkpoints in 0.07 s) several times its run time; after a
//! crash of the machine the checksum catches a checkpoint the disk did not keep, and the run is
//! started afresh.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint's file name in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
const MAGIC: &[u8] = b"softjet-checkpoint\n";
/// Bumped whenever the layout of any model's state changes.
pub const CHECKPOINT_VERSION: u32 = 4;

/// A checkpoint could not be written, read or applied.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be read or written.
    #[error("checkpoint {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a checkpoint of this softjet, or it is damaged.
    #[error("checkpoint {}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The state in the file does not fit what reads it.
    #[error("checkpoint state: {0}")]
    Layout(String),
    /// The model cannot be checkpointed.
    #[error("{0}")]
    Unsupported(String),
}

/// Writes state in order (see the module docs).
#[derive(Debug, Default, Clone)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    /// An empty writer.
    pub fn new() -> Self {
        StateWriter::default()
    }

    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Starts a named section (checked by [`StateReader::section`]).
    pub fn section(&mut self, name: &str) {
        self.str(name);
    }

    /// One `f64`, exactly.
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }

    /// One `u64`.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// One `usize` (as u64).
    pub fn usize(&mut self, x: usize) {
        self.u64(x as u64);
    }

    /// One flag.
    pub fn bool(&mut self, x: bool) {
        self.buf.push(u8::from(x));
    }

    /// A length-prefixed slice of `f64`.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.usize(xs.len());
        for &x in xs {
            self.f64(x);
        }
    }

    /// A length-prefixed slice of flags.
    pub fn bools(&mut self, xs: &[bool]) {
        self.usize(xs.len());
        for &x in xs {
            self.bool(x);
        }
    }

    /// An optional `f64`.
    pub fn opt_f64(&mut self, x: Option<f64>) {
        self.bool(x.is_some());
        if let Some(x) = x {
            self.f64(x);
        }
    }

    /// A length-prefixed UTF-8 string.
    pub fn str(&mut self, s: &str) {
        self.usize(s.len());
        self.buf.extend_from_slice(s.as_bytes());
    }
}

/// Reads state in the order it was written.
#[derive(Debug, Clone)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    /// A reader over a payload.
    pub fn new(buf: &'a [u8]) -> Self {
        StateReader { buf, pos: 0 }
    }

    /// Whether every byte was read.
    pub fn at_end(&self) -> bool {
        self.pos == self.buf.len()
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CheckpointError> {
        if self.buf.len() - self.pos < n {
            return Err(CheckpointError::Layout(format!(
                "ends early at byte {} (wanted {n} more)",
                self.pos
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Expects the section `name` next.
    pub fn section(&mut self, name: &str) -> Result<(), CheckpointError> {
        let found = self.str()?;
        if found != name {
            return Err(CheckpointError::Layout(format!(
                "expected section `{name}`, found `{found}`"
            )));
        }
        Ok(())
    }

    /// One `f64`.
    pub fn f64(&mut self) -> Result<f64, CheckpointError> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// One `u64`.
    pub fn u64(&mut self) -> Result<u64, CheckpointError> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    /// One `usize`.
    pub fn usize(&mut self) -> Result<usize, CheckpointError> {
        let x = self.u64()?;
        usize::try_from(x).map_err(|_| CheckpointError::Layout(format!("count {x} too large")))
    }

    /// One flag.
    pub fn bool(&mut self) -> Result<bool, CheckpointError> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(CheckpointError::Layout(format!(
                "flag byte {b} at {}",
                self.pos - 1
            ))),
        }
    }

    /// A length-prefixed slice of `f64`.
    pub fn f64s(&mut self) -> Result<Vec<f64>, CheckpointError> {
        let n = self.usize()?;
        if n > (self.buf.len() - self.pos) / 8 {
            return Err(CheckpointError::Layout(format!("{n} values do not fit")));
        }
        (0..n).map(|_| self.f64()).collect()
    }

    /// A length-prefixed slice of flags.
    pub fn bools(&mut self) -> Result<Vec<bool>, CheckpointError> {
        let n = self.usize()?;
        if n > self.buf.len() - self.pos {
            return Err(CheckpointError::Layout(format!("{n} flags do not fit")));
        }
        (0..n).map(|_| self.bool()).collect()
    }

    /// An optional `f64`.
    pub fn opt_f64(&mut self) -> Result<Option<f64>, CheckpointError> {
        Ok(if self.bool()? {
            Some(self.f64()?)
        } else {
            None
        })
    }

    /// A length-prefixed UTF-8 string.
    pub fn str(&mut self) -> Result<String, CheckpointError> {
        let n = self.usize()?;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec())
            .map_err(|_| CheckpointError::Layout("a string is not UTF-8".into()))
    }
}

/// State that can be saved into a checkpoint and restored from it, exactly.
pub trait Checkpoint {
    /// Appends the complete state.
    fn save(&self, w: &mut StateWriter);
    /// Replaces the state with what [`Checkpoint::save`] wrote.
    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), CheckpointError>;
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes `payload` as the checkpoint of the run folder `dir`, atomically.
pub fn write_checkpoint(dir: &Path, payload: &[u8]) -> Result<PathBuf, CheckpointError> {
    let path = dir.join(CHECKPOINT_FILE);
    let tmp = dir.join(format!("{CHECKPOINT_FILE}.tmp"));
    let io = |source| CheckpointError::Io {
        path: tmp.clone(),
        source,
    };
    let mut file = std::fs::File::create(&tmp).map_err(io)?;
    let mut bytes = Vec::with_capacity(payload.len() + 48);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(payload);
    bytes.extend_from_slice(&fnv1a64(payload).to_le_bytes());
    file.write_all(&bytes).map_err(io)?;
    drop(file);
    std::fs::rename(&tmp, &path).map_err(|source| CheckpointError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Reads the payload of the checkpoint file at `path`, checking magic, version and checksum.
pub fn read_checkpoint(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let corrupt = |reason: &str| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let rest = bytes
        .strip_prefix(MAGIC)
        .ok_or_else(|| corrupt("not a softjet checkpoint"))?;
    if rest.len() < 20 {
        return Err(corrupt("truncated header"));
    }
    let version = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes"));
    if version != CHECKPOINT_VERSION {
        return Err(corrupt(&format!(
            "format version {version}, this softjet reads {CHECKPOINT_VERSION}"
        )));
    }
    let n = u64::from_le_bytes(rest[4..12].try_into().expect("8 bytes")) as usize;
    let rest = &rest[12..];
    if rest.len() != n + 8 {
        return Err(corrupt("truncated (length does not match)"));
    }
    let (payload, sum) = rest.split_at(n);
    if fnv1a64(payload) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
        return Err(corrupt("checksum mismatch (damaged file)"));
    }
    Ok(payload.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_round_trips_bit_for_bit() {
        let xs = [
            0.1,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::from_bits(0x7ff8_0000_dead_beef),
            f64::MIN_POSITIVE / 3.0,
            std::f64::consts::PI,
        ];
        let mut w = StateWriter::new();
        w.section("values");
        w.f64s(&xs);
        w.bools(&[true, false]);
        w.opt_f64(None);
        w.opt_f64(Some(2.5));
        w.usize(7);
        w.str("naïve");
        let bytes = w.into_bytes();
        let mut r = StateReader::new(&bytes);
        r.section("values").unwrap();
        let ys = r.f64s().unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ys), bits(&xs));
        assert_eq!(r.bools().unwrap(), [true, false]);
        assert_eq!(r.opt_f64().unwrap(), None);
        assert_eq!(r.opt_f64().unwrap(), Some(2.5));
        assert_eq!(r.usize().unwrap(), 7);
        assert_eq!(r.str().unwrap(), "naïve");
        assert!(r.at_end());
    }

    #[test]
    fn a_reader_out_of_step_names_the_section_and_a_short_payload_fails() {
        let mut w = StateWriter::new();
        w.section("coupled");
        w.f64(1.0);
        let bytes = w.into_bytes();
        let e = StateReader::new(&bytes).section("lumped").unwrap_err();
        assert!(e.to_string().contains("`lumped`"), "{e}");
        let mut r = StateReader::new(&bytes[..bytes.len() - 1]);
        r.section("coupled").unwrap();
        assert!(r.f64().is_err());
    }

    #[test]
    fn the_file_is_checked_for_magic_version_length_and_checksum() {
        let dir = std::env::temp_dir().join(format!("softjet-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = write_checkpoint(&dir, b"payload bytes").unwrap();
        assert_eq!(read_checkpoint(&path).unwrap(), b"payload bytes");
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        bytes[n - 12] ^= 1; // a payload byte
        std::fs::write(&path, &bytes).unwrap();
        let e = read_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("checksum"), "{e}");
        std::fs::write(&path, &bytes[..n - 3]).unwrap();
        let e = read_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        std::fs::write(&path, b"not a checkpoint at all, just text").unwrap();
        let e = read_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("not a softjet checkpoint"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
