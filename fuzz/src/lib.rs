//! Helpers shared by the fuzz targets: turning libFuzzer's bytes into numbers that reach
//! every regime (raw bit patterns, everyday values, the edge cases), and applying a byte-level
//! edit script to a valid file so that mutations start from something the reader accepts.

/// Reads fuzz input bytes front to back; past the end every read gives zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    /// A reader over `data`.
    #[must_use]
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// Whether every byte has been read.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next `N` bytes, zero-padded past the end.
    pub fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for b in &mut out {
            *b = self.u8();
        }
        out
    }

    /// The next little-endian u16.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }

    /// The next little-endian u32.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }

    /// The bytes not yet read.
    #[must_use]
    pub fn rest(&self) -> &'a [u8] {
        self.data
    }

    /// An f64 from a tag byte that picks the regime, then its payload:
    /// raw IEEE bits (NaN, infinities, subnormals, 1e308), a fixed-point value in
    /// ±32768 with 16 fractional bits, a small fixed-point value in ±128 with 8 fractional
    /// bits, or one of the special values (0, -0, ±π, ±π/2, tiny and huge magnitudes) with an
    /// optional nudge of a few ulps.
    pub fn f64(&mut self) -> f64 {
        match self.u8() % 4 {
            0 => f64::from_bits(u64::from_le_bytes(self.array())),
            1 => f64::from(self.u32() as i32) / 65536.0,
            2 => f64::from(self.u16() as i16) / 256.0,
            _ => {
                let base = SPECIAL[usize::from(self.u8()) % SPECIAL.len()];
                let nudge = i64::from(self.u8() as i8);
                if base.is_finite() && base != 0.0 {
                    let bits = base.to_bits() as i64 + nudge;
                    f64::from_bits(bits as u64)
                } else {
                    base
                }
            }
        }
    }
}

/// Values at the edges of the Reeds-Shepp formulas and of IEEE arithmetic.
const SPECIAL: [f64; 24] = [
    0.0,
    -0.0,
    std::f64::consts::PI,
    -std::f64::consts::PI,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::TAU,
    1.0,
    -1.0,
    2.0,
    4.0,
    1e-300,
    1e-12,
    -1e-12,
    f64::EPSILON,
    f64::MIN_POSITIVE,
    1e100,
    -1e100,
    1e300,
    f64::MAX,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    5e-324,
];

/// Applies an edit script read from `ops` to a copy of `base` and returns the result.
///
/// Each operation is a kind byte, a 16-bit position (taken modulo the current length) and a
/// value byte: flip bits, overwrite, insert, delete a run, truncate, write a little-endian
/// u64 (which reaches length fields such as safetensors' header size), or change the n-th
/// ASCII digit (which reaches the offsets and shapes in a JSON or RON header).
#[must_use]
pub fn edit(base: &[u8], ops: &mut Bytes<'_>) -> Vec<u8> {
    let mut out = base.to_vec();
    let mut count = 0;
    while !ops.is_empty() && count < 16 {
        count += 1;
        let kind = ops.u8();
        let pos = usize::from(ops.u16());
        let val = ops.u8();
        let at = if out.is_empty() { 0 } else { pos % out.len() };
        match kind % 7 {
            0 => {
                if let Some(b) = out.get_mut(at) {
                    *b ^= val.max(1);
                }
            }
            1 => {
                if let Some(b) = out.get_mut(at) {
                    *b = val;
                }
            }
            2 => out.insert(at.min(out.len()), val),
            3 => {
                let end = (at + usize::from(val)).min(out.len());
                out.drain(at.min(end)..end);
            }
            4 => out.truncate(at),
            5 => {
                let word = ops.array::<8>();
                for (i, b) in word.iter().enumerate() {
                    if let Some(slot) = out.get_mut(at + i) {
                        *slot = *b;
                    }
                }
            }
            _ => {
                let digits: Vec<usize> = out
                    .iter()
                    .enumerate()
                    .filter(|(_, b)| b.is_ascii_digit())
                    .map(|(i, _)| i)
                    .collect();
                if !digits.is_empty()
                    && let Some(&i) = digits.get(pos % digits.len())
                    && let Some(b) = out.get_mut(i)
                {
                    *b = b'0' + val % 10;
                }
            }
        }
    }
    out
}
