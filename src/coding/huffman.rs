//! Huffman code tables (T.81 Annex C) and the bit-level writer and reader
//! with byte stuffing (a 0xFF data byte is followed by 0x00).

use super::CodingError;

/// Canonical Huffman codes for encoding: code and length per symbol.
#[derive(Debug, Clone)]
pub(crate) struct HuffmanEncoder {
    code: [u16; 256],
    size: [u8; 256],
}

/// Generates (symbol, code, length) in canonical order (Annex C, Figures C.1–C.3).
fn canonical_codes(
    bits: &[u8; 16],
    values: &[u8],
    mut f: impl FnMut(u8, u16, u8),
) -> Result<(), CodingError> {
    let total: usize = bits.iter().map(|&b| b as usize).sum();
    if total > 256 || total != values.len() {
        return Err(CodingError::InvalidHuffmanTable);
    }
    let mut code: u32 = 0;
    let mut k = 0;
    for (len_minus_1, &count) in bits.iter().enumerate() {
        let len = len_minus_1 as u32 + 1;
        for _ in 0..count {
            // A code of `len` bits must fit in `len` bits, or the counts
            // describe an impossible (over-subscribed) code.
            if code >= (1 << len) {
                return Err(CodingError::InvalidHuffmanTable);
            }
            f(values[k], code as u16, len as u8);
            k += 1;
            code += 1;
        }
        code <<= 1;
    }
    Ok(())
}

impl HuffmanEncoder {
    /// Builds the encoder for a BITS/HUFFVAL specification.
    pub(crate) fn new(bits: &[u8; 16], values: &[u8]) -> Result<Self, CodingError> {
        let mut enc = Self {
            code: [0; 256],
            size: [0; 256],
        };
        canonical_codes(bits, values, |sym, code, len| {
            enc.code[sym as usize] = code;
            enc.size[sym as usize] = len;
        })?;
        Ok(enc)
    }

    /// Code and length of `symbol`; length 0 means the symbol has no code.
    #[inline]
    pub(crate) fn get(&self, symbol: u8) -> (u32, u32) {
        (
            self.code[symbol as usize] as u32,
            self.size[symbol as usize] as u32,
        )
    }
}

/// Lookahead width of the fast decoding table.
const LOOKAHEAD_BITS: u32 = 9;

/// Huffman decoding tables: a 9-bit lookahead table plus the Annex F.2.2.3
/// MAXCODE / VALPTR / MINCODE tables for longer codes.
#[derive(Debug, Clone)]
pub(crate) struct HuffmanDecoder {
    /// `(length, symbol)` for each 9-bit prefix; length 0 = code is longer.
    lookahead: Vec<(u8, u8)>,
    maxcode: [i32; 18],
    mincode: [i32; 17],
    valptr: [i32; 17],
    values: Vec<u8>,
}

impl HuffmanDecoder {
    /// Builds the decoder for a BITS/HUFFVAL specification.
    pub(crate) fn new(bits: &[u8; 16], values: &[u8]) -> Result<Self, CodingError> {
        let mut dec = Self {
            lookahead: vec![(0, 0); 1 << LOOKAHEAD_BITS],
            maxcode: [-1; 18],
            mincode: [0; 17],
            valptr: [0; 17],
            values: values.to_vec(),
        };
        let mut k = 0i32;
        let mut first_code_of_len = [None::<u16>; 17];
        let mut last_code_of_len = [0u16; 17];
        canonical_codes(bits, values, |sym, code, len| {
            let l = len as usize;
            if first_code_of_len[l].is_none() {
                first_code_of_len[l] = Some(code);
            }
            last_code_of_len[l] = code;
            if len as u32 <= LOOKAHEAD_BITS {
                let shift = LOOKAHEAD_BITS - len as u32;
                let start = (code as usize) << shift;
                for e in &mut dec.lookahead[start..start + (1 << shift)] {
                    *e = (len, sym);
                }
            }
        })?;
        for l in 1..=16 {
            if let Some(first) = first_code_of_len[l] {
                dec.valptr[l] = k;
                dec.mincode[l] = first as i32;
                dec.maxcode[l] = last_code_of_len[l] as i32;
                k += bits[l - 1] as i32;
            }
        }
        // Sentinel so the slow loop terminates at length 17.
        dec.maxcode[17] = i32::MAX;
        Ok(dec)
    }

    /// Decodes one symbol.
    #[inline]
    pub(crate) fn decode(&self, reader: &mut BitReader) -> Result<u8, CodingError> {
        reader.fill();
        let peek = reader.peek(LOOKAHEAD_BITS) as usize;
        let (len, sym) = self.lookahead[peek];
        if len > 0 {
            reader.consume(len as u32);
            return Ok(sym);
        }
        // Slow path (T.81 Figure F.16) for codes longer than the lookahead.
        let wide = reader.peek(16) as i32;
        for l in (LOOKAHEAD_BITS as usize + 1)..=16 {
            let code = wide >> (16 - l);
            if code <= self.maxcode[l] {
                let idx = self.valptr[l] + code - self.mincode[l];
                let sym = *self
                    .values
                    .get(idx as usize)
                    .ok_or(CodingError::InvalidHuffmanCode)?;
                reader.consume(l as u32);
                return Ok(sym);
            }
        }
        Err(CodingError::InvalidHuffmanCode)
    }
}

/// MSB-first bit writer with JPEG byte stuffing.
pub(crate) struct BitWriter<'a> {
    out: &'a mut Vec<u8>,
    acc: u64,
    nbits: u32,
}

impl<'a> BitWriter<'a> {
    pub(crate) fn new(out: &'a mut Vec<u8>) -> Self {
        Self {
            out,
            acc: 0,
            nbits: 0,
        }
    }

    /// Appends the low `len` bits of `bits` (len <= 32).
    #[inline]
    pub(crate) fn put(&mut self, bits: u32, len: u32) {
        if len == 0 {
            return;
        }
        self.acc = (self.acc << len) | (bits as u64 & ((1u64 << len) - 1));
        self.nbits += len;
        while self.nbits >= 8 {
            self.nbits -= 8;
            let byte = (self.acc >> self.nbits) as u8;
            self.out.push(byte);
            if byte == 0xFF {
                self.out.push(0x00);
            }
        }
    }

    /// Pads the last byte with 1-bits (T.81 F.1.2.3) so no marker is faked.
    fn pad(&mut self) {
        if self.nbits > 0 {
            let pad = 8 - self.nbits;
            self.put((1 << pad) - 1, pad);
        }
    }

    /// Pads, ends the segment.
    pub(crate) fn finish(mut self) {
        self.pad();
    }

    /// Pads, appends restart marker RSTn (n in 0..8) and continues after it.
    pub(crate) fn restart(mut self, n: u8) -> Self {
        self.pad();
        self.out.extend_from_slice(&[0xFF, 0xD0 + (n & 7)]);
        self
    }
}

/// MSB-first bit reader over entropy-coded data: removes stuffing, stops at
/// a marker and then feeds zero bits (counted, so truncation is detected).
pub(crate) struct BitReader<'a> {
    data: &'a [u8],
    pos: usize,
    acc: u64,
    nbits: u32,
    /// Reader reached a marker or the end; `pos` points at the marker.
    stopped: bool,
    /// Zero bits fed after stopping that are still in or have left `acc`.
    fake_bits: u32,
}

impl<'a> BitReader<'a> {
    pub(crate) fn new(data: &'a [u8], pos: usize) -> Self {
        Self {
            data,
            pos,
            acc: 0,
            nbits: 0,
            stopped: false,
            fake_bits: 0,
        }
    }

    /// Tops the accumulator up to at least 57 bits.
    #[inline]
    pub(crate) fn fill(&mut self) {
        while self.nbits <= 56 {
            let byte = if self.stopped {
                self.fake_bits += 8;
                0
            } else {
                match self.data.get(self.pos) {
                    Some(&0xFF) if self.data.get(self.pos + 1) == Some(&0x00) => {
                        // Stuffed 0xFF 0x00: one data byte 0xFF.
                        self.pos += 2;
                        0xFF
                    }
                    // End of data, or a marker: feed zero bits from here on.
                    None | Some(&0xFF) => {
                        self.stopped = true;
                        self.fake_bits += 8;
                        0
                    }
                    Some(&b) => {
                        self.pos += 1;
                        b
                    }
                }
            };
            self.acc |= (byte as u64) << (56 - self.nbits);
            self.nbits += 8;
        }
    }

    /// The next `n` bits (n <= 16) without consuming them; call `fill` first.
    #[inline]
    pub(crate) fn peek(&self, n: u32) -> u32 {
        (self.acc >> (64 - n)) as u32
    }

    #[inline]
    pub(crate) fn consume(&mut self, n: u32) {
        self.acc <<= n;
        self.nbits -= n;
    }

    /// Reads `n` bits (n <= 16) as an unsigned value.
    #[inline]
    pub(crate) fn bits(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        self.fill();
        let v = self.peek(n);
        self.consume(n);
        v
    }

    /// Whether bits beyond the real data have been consumed (truncated stream).
    pub(crate) fn overran(&self) -> bool {
        // The fake bits are the last `fake_bits` bits fed; those still in the
        // accumulator are unconsumed.
        self.fake_bits > self.nbits
    }

    /// Position of the marker the reader stopped at, scanning forward if the
    /// accumulator had not reached it yet.
    pub(crate) fn marker_position(&self) -> usize {
        let mut p = self.pos;
        while p + 1 < self.data.len() {
            if self.data[p] == 0xFF && self.data[p + 1] != 0x00 {
                return p;
            }
            p += 1;
        }
        self.data.len()
    }

    /// Handles a restart marker: drops the byte-alignment padding, expects
    /// RSTn with `n = expected % 8` and resets the reader after it.
    pub(crate) fn restart(&mut self, expected: u32) -> Result<(), CodingError> {
        let p = self.marker_position();
        let want = 0xD0 + (expected % 8) as u8;
        if self.data.get(p + 1) != Some(&want) {
            return Err(CodingError::MissingRestart);
        }
        self.pos = p + 2;
        self.acc = 0;
        self.nbits = 0;
        self.stopped = false;
        self.fake_bits = 0;
        Ok(())
    }
}

/// Magnitude category and appended bits of a coefficient (T.81 F.1.2.1):
/// category = bit length of |v|; negative values send v − 1 in that many bits.
#[inline]
pub(crate) fn magnitude(v: i32) -> (u32, u32) {
    let a = v.unsigned_abs();
    let cat = 32 - a.leading_zeros();
    let bits = if v < 0 { (v - 1) as u32 } else { v as u32 };
    (cat, bits & ((1u32 << cat) - 1))
}

/// Inverse of [`magnitude`] (T.81 F.2.2.1 EXTEND).
#[inline]
pub(crate) fn extend(bits: u32, cat: u32) -> i32 {
    if cat == 0 {
        return 0;
    }
    if bits < (1 << (cat - 1)) {
        bits as i32 - (1 << cat) + 1
    } else {
        bits as i32
    }
}

#[cfg(test)]
mod tests {
    use super::super::tables::*;
    use super::*;

    #[test]
    fn magnitude_round_trips() {
        for v in -2047..=2047 {
            let (cat, bits) = magnitude(v);
            assert_eq!(extend(bits, cat), v, "v = {v}");
        }
        assert_eq!(magnitude(0), (0, 0));
        assert_eq!(magnitude(-1), (1, 0));
        assert_eq!(magnitude(5), (3, 5));
    }

    #[test]
    fn standard_dc_codes() {
        // T.81 Table K.3: category 0 = 00, 1 = 010, 5 = 110, 11 = 111111110.
        let e = HuffmanEncoder::new(&DC_LUMINANCE_BITS, &DC_LUMINANCE_VALUES).unwrap();
        assert_eq!(e.get(0), (0b00, 2));
        assert_eq!(e.get(1), (0b010, 3));
        assert_eq!(e.get(5), (0b110, 3));
        assert_eq!(e.get(11), (0b1_1111_1110, 9));
        // Table K.5: EOB = 1010, ZRL = 11111111001, 0/1 = 00.
        let a = HuffmanEncoder::new(&AC_LUMINANCE_BITS, &AC_LUMINANCE_VALUES).unwrap();
        assert_eq!(a.get(0x00), (0b1010, 4));
        assert_eq!(a.get(0xF0), (0b111_1111_1001, 11));
        assert_eq!(a.get(0x01), (0b00, 2));
    }

    #[test]
    fn every_ac_symbol_round_trips_with_stuffing() {
        let e = HuffmanEncoder::new(&AC_LUMINANCE_BITS, &AC_LUMINANCE_VALUES).unwrap();
        let d = HuffmanDecoder::new(&AC_LUMINANCE_BITS, &AC_LUMINANCE_VALUES).unwrap();
        let mut out = Vec::new();
        let mut w = BitWriter::new(&mut out);
        for &s in AC_LUMINANCE_VALUES
            .iter()
            .chain(AC_LUMINANCE_VALUES.iter().rev())
        {
            let (c, l) = e.get(s);
            w.put(c, l);
            w.put(0xFFFF, 7); // appended bits of all ones provoke 0xFF bytes
        }
        w.finish();
        assert!(out.windows(2).any(|p| p == [0xFF, 0x00]));
        let mut r = BitReader::new(&out, 0);
        for &s in AC_LUMINANCE_VALUES
            .iter()
            .chain(AC_LUMINANCE_VALUES.iter().rev())
        {
            assert_eq!(d.decode(&mut r).unwrap(), s);
            assert_eq!(r.bits(7), 0x7F);
        }
        assert!(!r.overran());
    }

    #[test]
    fn rejects_oversubscribed_table() {
        let mut bits = [0u8; 16];
        bits[0] = 3; // three 1-bit codes cannot exist
        assert!(HuffmanEncoder::new(&bits, &[0, 1, 2]).is_err());
    }
}
