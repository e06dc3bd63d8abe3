//! A reader of fixed-size fields from a fuzzer's bytes: each field takes
//! the next bytes (zeros once they run out), so every input decodes and a
//! small change of the bytes is a small change of the fields.

/// Reads fields from the front of a byte slice.
#[derive(Debug, Clone)]
pub struct ByteReader<'a> {
    rest: &'a [u8],
}

impl<'a> ByteReader<'a> {
    /// A reader at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { rest: data }
    }

    /// The next `N` bytes, zero-padded past the end.
    pub fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        let taken = N.min(self.rest.len());
        out[..taken].copy_from_slice(&self.rest[..taken]);
        self.rest = &self.rest[taken..];
        out
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        self.array::<1>()[0]
    }

    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }

    /// The next four bytes as an `f32` (any bit pattern: NaN, infinities).
    pub fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.array())
    }

    /// The next eight bytes as an `f64` (any bit pattern).
    pub fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.array())
    }

    /// Whatever is left.
    pub fn rest(self) -> &'a [u8] {
        self.rest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_come_in_order_and_pad_with_zeros() {
        let mut reader = ByteReader::new(&[1, 2, 3]);
        assert_eq!(reader.u8(), 1);
        assert_eq!(reader.u16(), 0x0302);
        assert_eq!(reader.u16(), 0);
        assert_eq!(reader.f64().to_bits(), 0);
        assert!(reader.rest().is_empty());
    }
}
