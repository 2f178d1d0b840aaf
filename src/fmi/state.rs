//! Saved FMU states and their serialized form.
//!
//! Serialized layout, all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `RBFMUST\0` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 4 | length `n` of the instantiation token |
//! | n | the token (UTF-8); a state is only accepted by the unit that wrote it |
//! | 1 | machine state code |
//! | 8 × 3 | time, start time, stop time (f64 bits) |
//! | 1 | stop time defined (0/1) |
//! | 8 | length `p` of the model payload |
//! | p | the model's own bytes ([`crate::fmi::FmuModel::save_state`]) |
//! | 8 | FNV-1a 64 checksum of everything before it |
//!
//! Deserialization checks the total length first, then magic, version, token, lengths and checksum,
//! so a short, long or corrupted buffer gives an error and never a read out of bounds.

use std::fmt;

/// Magic at the start of every serialized state.
pub const MAGIC: [u8; 8] = *b"RBFMUST\0";
/// Version of the serialized layout; bump it when the layout changes.
pub const FORMAT_VERSION: u32 = 1;

/// The states of the Co-Simulation state machine that this layer supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MachineState {
    /// After instantiation or reset.
    Instantiated,
    /// Between `fmi3EnterInitializationMode` and `fmi3ExitInitializationMode`.
    InitializationMode,
    /// Stepping.
    StepMode,
    /// After `fmi3Terminate`.
    Terminated,
    /// After a call returned fmi3Error: only Reset, SetFMUState, FreeInstance and diagnostics remain.
    Error,
    /// After a model panicked: only FreeInstance remains.
    Fatal,
}

impl MachineState {
    fn code(self) -> u8 {
        match self {
            MachineState::Instantiated => 0,
            MachineState::InitializationMode => 1,
            MachineState::StepMode => 2,
            MachineState::Terminated => 3,
            MachineState::Error => 4,
            MachineState::Fatal => 5,
        }
    }

    fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            0 => MachineState::Instantiated,
            1 => MachineState::InitializationMode,
            2 => MachineState::StepMode,
            3 => MachineState::Terminated,
            _ => return None,
        })
    }
}

impl fmt::Display for MachineState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            MachineState::Instantiated => "Instantiated",
            MachineState::InitializationMode => "InitializationMode",
            MachineState::StepMode => "StepMode",
            MachineState::Terminated => "Terminated",
            MachineState::Error => "Error",
            MachineState::Fatal => "Fatal",
        };
        f.write_str(s)
    }
}

/// A saved FMU state: the layer's part (state machine, times) and the model's bytes.
///
/// A state made by `fmi3GetFMUState` carries an identity, unique in the process and never reused,
/// that it passed to the model when the model wrote its bytes ([`crate::fmi::FmuModel::save_state_keyed`]);
/// a clone keeps it (the same bytes). The bytes cannot be changed in place: a state with other bytes
/// ([`Snapshot::with_model`]), a deserialized one or one made by [`Snapshot::new`] has no identity. So
/// a model told the identity on a restore knows that the bytes are those it wrote for it, without
/// comparing them. Equality compares the content only.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Token of the unit that saved it.
    pub token: String,
    /// Machine state when saved (never Error or Fatal: those cannot be saved).
    pub machine: MachineState,
    /// Current communication point, s.
    pub time: f64,
    /// Start time, s.
    pub start_time: f64,
    /// Stop time, s, if defined.
    pub stop_time: Option<f64>,
    /// The model's own bytes.
    model: Vec<u8>,
    /// The identity given by [`Snapshot::next_tag`], if the layer made it.
    tag: Option<u64>,
}

impl PartialEq for Snapshot {
    fn eq(&self, o: &Self) -> bool {
        (&self.token, self.machine, self.time, self.start_time, self.stop_time, &self.model) == (&o.token, o.machine, o.time, o.start_time, o.stop_time, &o.model)
    }
}

/// The identities handed out so far ([`Snapshot::next_tag`]).
static TAGS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// How a model that keeps the state it saved knows a restore of it: by the identity of the layer's
/// state it was saved for (no copy of the bytes is needed: the layer hands that identity only with
/// those bytes, see [`Snapshot`]), or, for a save through the model's own calls, by its bytes.
#[derive(Debug, Clone)]
pub enum StateKey {
    /// Saved for the layer's state of this identity ([`crate::fmi::FmuModel::save_state_keyed`]).
    Tag(u64),
    /// Saved as these bytes.
    Bytes(Vec<u8>),
}

impl StateKey {
    /// The key of a save with the identity `tag` (if any) that wrote `bytes`.
    pub fn new(tag: Option<u64>, bytes: &[u8]) -> Self {
        tag.map_or_else(|| StateKey::Bytes(bytes.to_vec()), StateKey::Tag)
    }

    /// A restore of `bytes` with the identity `tag` is of the state saved under this key.
    pub fn matches(&self, bytes: &[u8], tag: Option<u64>) -> bool {
        match self {
            StateKey::Tag(t) => tag == Some(*t),
            StateKey::Bytes(b) => b == bytes,
        }
    }
}

/// Why a serialized state was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Fewer bytes than the layout needs.
    #[error("serialized state too short: expected at least {expected} bytes but got {actual}")]
    TooShort {
        /// Bytes needed so far.
        expected: usize,
        /// Bytes given.
        actual: usize,
    },
    /// Wrong magic.
    #[error("serialized state has the wrong magic: expected {expected:?} but got {actual:?}")]
    Magic {
        /// Expected bytes.
        expected: [u8; 8],
        /// Bytes found.
        actual: Vec<u8>,
    },
    /// Unknown layout version.
    #[error("serialized state has format version {actual}, expected {expected}")]
    Version {
        /// Version this build reads.
        expected: u32,
        /// Version found.
        actual: u32,
    },
    /// Saved by another unit.
    #[error("serialized state belongs to instantiationToken {actual:?}, expected {expected:?}")]
    Token {
        /// This unit's token.
        expected: String,
        /// Token found.
        actual: String,
    },
    /// Length fields disagree with the buffer.
    #[error("serialized state length mismatch: the header implies {expected} bytes but the buffer has {actual}")]
    Length {
        /// Length implied by the header.
        expected: usize,
        /// Length given.
        actual: usize,
    },
    /// Checksum mismatch.
    #[error("serialized state checksum mismatch: expected {expected:#018x} but computed {actual:#018x}")]
    Checksum {
        /// Stored checksum.
        expected: u64,
        /// Checksum of the bytes.
        actual: u64,
    },
    /// A field has an impossible value.
    #[error("serialized state field {field} is invalid: {detail}")]
    Field {
        /// Field name.
        field: &'static str,
        /// What is wrong.
        detail: String,
    },
}

/// FNV-1a, 64 bit: detects corruption (not tampering).
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Snapshot {
    /// A state without identity.
    pub fn new(token: String, machine: MachineState, time: f64, start_time: f64, stop_time: Option<f64>, model: Vec<u8>) -> Self {
        Snapshot { token, machine, time, start_time, stop_time, model, tag: None }
    }

    /// A new identity, never given before in this process.
    pub(crate) fn next_tag() -> u64 {
        TAGS.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1
    }

    /// A state with the identity `tag` that the model's bytes `model` were written for.
    pub(crate) fn tagged(token: String, machine: MachineState, time: f64, start_time: f64, stop_time: Option<f64>, model: Vec<u8>, tag: u64) -> Self {
        Snapshot { token, machine, time, start_time, stop_time, model, tag: Some(tag) }
    }

    /// The same state with other model bytes (and so without identity).
    pub fn with_model(&self, model: Vec<u8>) -> Self {
        Snapshot { model, tag: None, ..self.clone() }
    }

    /// The model's own bytes.
    pub fn model(&self) -> &[u8] {
        &self.model
    }

    /// The identity, if the layer made this state (see the type's notes).
    pub(crate) fn tag(&self) -> Option<u64> {
        self.tag
    }

    /// Length of [`Snapshot::serialize`]'s output, without serializing.
    pub fn serialized_len(&self) -> usize {
        8 + 4 + 4 + self.token.len() + 1 + 3 * 8 + 1 + 8 + self.model.len() + 8
    }

    /// The serialized bytes (layout in the module docs).
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        w.bytes(&MAGIC);
        w.u32(FORMAT_VERSION);
        w.u32(self.token.len() as u32);
        w.bytes(self.token.as_bytes());
        w.u8(self.machine.code());
        w.f64(self.time);
        w.f64(self.start_time);
        w.f64(self.stop_time.unwrap_or(0.0));
        w.bool(self.stop_time.is_some());
        w.u64(self.model.len() as u64);
        w.bytes(&self.model);
        let sum = checksum(&w.buf);
        w.u64(sum);
        w.buf
    }

    /// Parse serialized bytes written by the unit with token `token`.
    pub fn deserialize(bytes: &[u8], token: &str) -> Result<Snapshot, StateError> {
        let mut r = ByteReader::new(bytes);
        let magic = r.take(8)?;
        if magic != MAGIC {
            return Err(StateError::Magic { expected: MAGIC, actual: magic.to_vec() });
        }
        let version = r.u32()?;
        if version != FORMAT_VERSION {
            return Err(StateError::Version { expected: FORMAT_VERSION, actual: version });
        }
        let n = r.u32()? as usize;
        let tok = r.take(n)?;
        if tok != token.as_bytes() {
            return Err(StateError::Token {
                expected: token.to_string(),
                actual: String::from_utf8_lossy(tok).into_owned(),
            });
        }
        let code = r.u8()?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        let stop = r.f64()?;
        let stop_defined = r.u8()?;
        let p = r.u64()?;
        // The rest must be exactly the payload and the checksum.
        let rest = bytes.len() - r.pos;
        let expected_total = (p as u128) + 8;
        if expected_total != rest as u128 {
            let implied = (r.pos as u128 + expected_total).min(usize::MAX as u128) as usize;
            return Err(StateError::Length { expected: implied, actual: bytes.len() });
        }
        let model = r.take(p as usize)?.to_vec();
        let body_len = r.pos;
        let stored = r.u64()?;
        let actual = checksum(&bytes[..body_len]);
        if stored != actual {
            return Err(StateError::Checksum { expected: stored, actual });
        }
        let machine = MachineState::from_code(code)
            .ok_or_else(|| StateError::Field { field: "machine state", detail: format!("code {code}") })?;
        let stop_time = match stop_defined {
            0 => None,
            1 => Some(stop),
            other => return Err(StateError::Field { field: "stop time defined", detail: format!("byte {other}") }),
        };
        if !time.is_finite() || !start_time.is_finite() || !stop.is_finite() {
            return Err(StateError::Field { field: "time", detail: format!("{time}, {start_time}, {stop}") });
        }
        Ok(Snapshot::new(token.to_string(), machine, time, start_time, stop_time, model))
    }
}

/// Appends little-endian numbers to a byte buffer; models use it for [`crate::fmi::FmuModel::save_state`].
#[derive(Debug, Default, Clone)]
pub struct ByteWriter {
    /// The bytes written so far.
    pub buf: Vec<u8>,
}

impl ByteWriter {
    /// Raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// A boolean as one byte (0/1).
    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    /// A u32.
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// A u64.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// An f64, bit for bit.
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    /// A slice of f64 with its length in front.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
}

/// Reads what a [`ByteWriter`] wrote, with a bounds check on every read.
#[derive(Debug, Clone)]
pub struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    /// A reader at the start of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        ByteReader { bytes, pos: 0 }
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        if self.remaining() < n {
            return Err(StateError::TooShort { expected: self.pos.saturating_add(n), actual: self.bytes.len() });
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, StateError> {
        Ok(self.take(1)?[0])
    }
    /// A boolean written by [`ByteWriter::bool`].
    pub fn bool(&mut self) -> Result<bool, StateError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(StateError::Field { field: "boolean", detail: format!("byte {b}") }),
        }
    }
    /// A u32.
    pub fn u32(&mut self) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")))
    }
    /// A u64.
    pub fn u64(&mut self) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    /// An f64.
    pub fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A length-prefixed slice of f64.
    pub fn f64s(&mut self) -> Result<Vec<f64>, StateError> {
        let n = self.u64()?;
        if (self.remaining() as u64) / 8 < n {
            return Err(StateError::TooShort {
                expected: self.pos.saturating_add((n as usize).saturating_mul(8)),
                actual: self.bytes.len(),
            });
        }
        (0..n).map(|_| self.f64()).collect()
    }
    /// Error unless every byte was read.
    pub fn finish(&self) -> Result<(), StateError> {
        if self.remaining() != 0 {
            return Err(StateError::Length { expected: self.pos, actual: self.bytes.len() });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot::new("{tok}".into(), MachineState::StepMode, 0.25, 0.0, Some(2.0), (0..40u8).collect())
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let b = s.serialize();
        assert_eq!(b.len(), s.serialized_len());
        assert_eq!(Snapshot::deserialize(&b, "{tok}").unwrap(), s);
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_refused() {
        let b = sample().serialize();
        for n in 0..b.len() {
            assert!(Snapshot::deserialize(&b[..n], "{tok}").is_err(), "prefix of {n} bytes accepted");
        }
        for i in 0..b.len() {
            for bit in 0..8 {
                let mut c = b.clone();
                c[i] ^= 1 << bit;
                assert!(Snapshot::deserialize(&c, "{tok}").is_err(), "flip of bit {bit} in byte {i} accepted");
            }
        }
        let mut longer = b.clone();
        longer.push(0);
        assert!(Snapshot::deserialize(&longer, "{tok}").is_err());
    }

    #[test]
    fn identity_stays_with_its_bytes() {
        let (a, b) = (Snapshot::next_tag(), Snapshot::next_tag());
        assert_ne!(a, b);
        let s = Snapshot::tagged("{tok}".into(), MachineState::StepMode, 0.25, 0.0, None, vec![1, 2], a);
        assert_eq!(s.clone().tag(), Some(a), "a clone holds the same bytes");
        let other = s.with_model(vec![1, 3]);
        assert_eq!((other.tag(), other.model()), (None, &[1u8, 3][..]));
        let back = Snapshot::deserialize(&s.serialize(), "{tok}").unwrap();
        assert_eq!(back.tag(), None);
        assert_eq!(back, s, "equal content, whatever the identity");
    }

    #[test]
    fn other_token_is_refused() {
        let b = sample().serialize();
        let e = Snapshot::deserialize(&b, "{other}").unwrap_err();
        assert!(matches!(e, StateError::Token { .. }), "{e}");
    }

    #[test]
    fn huge_length_fields_do_not_allocate_or_panic() {
        let mut b = sample().serialize();
        // Token length field at offset 12.
        b[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(Snapshot::deserialize(&b, "{tok}").is_err());
        let mut r = ByteReader::new(&[0xff; 8]);
        assert!(r.f64s().is_err());
    }
}
