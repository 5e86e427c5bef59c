//! A bounds-checked little-endian reader over a datagram: every read returns a
//! [`NatnetError`] naming the field and offset instead of panicking.

use crate::NatnetError;

/// Reads little-endian fields from `bytes[pos..end]`; offsets are absolute.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    end: usize,
}

impl<'a> ByteReader<'a> {
    /// A reader over all of `bytes`, starting at `pos`.
    pub(crate) fn new(bytes: &'a [u8], pos: usize) -> Self {
        Self { bytes, pos: pos.min(bytes.len()), end: bytes.len() }
    }

    /// Current absolute offset.
    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    /// Bytes left before the end.
    pub(crate) fn remaining(&self) -> usize {
        self.end - self.pos
    }

    /// Takes `n` bytes.
    pub(crate) fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], NatnetError> {
        if n > self.remaining() {
            return Err(NatnetError::Truncated { field, offset: self.pos, needed: n, available: self.remaining() });
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], NatnetError> {
        let s = self.take(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub(crate) fn u8(&mut self, field: &'static str) -> Result<u8, NatnetError> {
        Ok(self.array::<1>(field)?[0])
    }
    pub(crate) fn u16(&mut self, field: &'static str) -> Result<u16, NatnetError> {
        Ok(u16::from_le_bytes(self.array(field)?))
    }
    pub(crate) fn i32(&mut self, field: &'static str) -> Result<i32, NatnetError> {
        Ok(i32::from_le_bytes(self.array(field)?))
    }
    pub(crate) fn u64(&mut self, field: &'static str) -> Result<u64, NatnetError> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }
    pub(crate) fn f32(&mut self, field: &'static str) -> Result<f32, NatnetError> {
        Ok(f32::from_le_bytes(self.array(field)?))
    }
    pub(crate) fn f64(&mut self, field: &'static str) -> Result<f64, NatnetError> {
        Ok(f64::from_le_bytes(self.array(field)?))
    }

    /// Skips `n` bytes.
    pub(crate) fn skip(&mut self, n: usize, field: &'static str) -> Result<(), NatnetError> {
        self.take(n, field).map(|_| ())
    }

    /// An i32 count of entries of at least `min_entry` bytes each, checked against the
    /// bytes left (so that no garbage count makes us loop or allocate for long).
    pub(crate) fn count(&mut self, field: &'static str, min_entry: usize) -> Result<usize, NatnetError> {
        let offset = self.pos;
        let raw = self.i32(field)?;
        let available = self.remaining();
        match usize::try_from(raw) {
            Ok(n) if n.saturating_mul(min_entry.max(1)) <= available => Ok(n),
            _ => Err(NatnetError::BadCount { field, offset, count: i64::from(raw), available }),
        }
    }

    /// An i32 byte size of what follows, checked against the bytes left.
    pub(crate) fn size(&mut self, field: &'static str) -> Result<(usize, usize), NatnetError> {
        let offset = self.pos;
        let raw = self.i32(field)?;
        let available = self.remaining();
        match usize::try_from(raw) {
            Ok(n) if n <= available => Ok((offset, n)),
            _ => Err(NatnetError::BadCount { field, offset, count: i64::from(raw), available }),
        }
    }

    /// A reader over the next `n` bytes (and this one moved past them).
    pub(crate) fn sub(&mut self, n: usize, field: &'static str) -> Result<ByteReader<'a>, NatnetError> {
        let start = self.pos;
        self.take(n, field)?;
        Ok(ByteReader { bytes: self.bytes, pos: start, end: start + n })
    }

    /// A NUL-terminated string (lossy UTF-8).
    pub(crate) fn cstr(&mut self, field: &'static str) -> Result<String, NatnetError> {
        let offset = self.pos;
        let rest = &self.bytes[self.pos..self.end];
        let len = rest.iter().position(|&b| b == 0).ok_or(NatnetError::UnterminatedString { field, offset })?;
        let text = String::from_utf8_lossy(&rest[..len]).into_owned();
        self.pos += len + 1;
        Ok(text)
    }

    /// A fixed-width string field, cut at its first NUL.
    pub(crate) fn fixed_str(&mut self, width: usize, field: &'static str) -> Result<String, NatnetError> {
        let s = self.take(width, field)?;
        let len = s.iter().position(|&b| b == 0).unwrap_or(width);
        Ok(String::from_utf8_lossy(&s[..len]).into_owned())
    }
}
