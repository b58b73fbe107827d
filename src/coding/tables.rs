//! Tables of ITU-T T.81 (JPEG): the Annex K luminance quantization table,
//! the zig-zag order, and the Annex K.3 typical Huffman tables for luminance.

use super::CodingError;

/// Annex K, Table K.1: luminance quantization table, natural (row-major) order.
pub const LUMINANCE_QUANT: [u8; 64] = [
    16, 11, 10, 16, 24, 40, 51, 61, //
    12, 12, 14, 19, 26, 58, 60, 55, //
    14, 13, 16, 24, 40, 57, 69, 56, //
    14, 17, 22, 29, 51, 87, 80, 62, //
    18, 22, 37, 56, 68, 109, 103, 77, //
    24, 35, 55, 64, 81, 104, 113, 92, //
    49, 64, 78, 87, 103, 121, 120, 101, //
    72, 92, 95, 98, 112, 100, 103, 99,
];

/// `ZIGZAG[k]` is the natural index (row * 8 + column) of zig-zag position `k`.
pub const ZIGZAG: [u8; 64] = [
    0, 1, 8, 16, 9, 2, 3, 10, 17, 24, 32, 25, 18, 11, 4, 5, //
    12, 19, 26, 33, 40, 48, 41, 34, 27, 20, 13, 6, 7, 14, 21, 28, //
    35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51, //
    58, 59, 52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63,
];

/// Annex K.3, Table K.3: DC luminance code-length counts (lengths 1..=16).
pub const DC_LUMINANCE_BITS: [u8; 16] = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0];
/// Annex K.3, Table K.3: DC luminance symbols (categories 0..=11).
pub const DC_LUMINANCE_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

/// Annex K.3, Table K.5: AC luminance code-length counts (lengths 1..=16).
pub const AC_LUMINANCE_BITS: [u8; 16] = [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d];
/// Annex K.3, Table K.5: AC luminance symbols (run << 4 | size), in code order.
pub const AC_LUMINANCE_VALUES: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

/// The luminance table scaled to `quality` (1..=100) with the IJG (libjpeg)
/// formula: scale = 5000/q below 50, 200 − 2q from 50; entries
/// `(base · scale + 50) / 100` clamped to 1..=255 (8-bit baseline tables).
/// Quality 50 is the Annex K table itself; 100 gives all ones.
pub fn scaled_luminance_table(quality: u8) -> Result<[u8; 64], CodingError> {
    if !(1..=100).contains(&quality) {
        return Err(CodingError::Quality(quality));
    }
    let q = quality as u32;
    let scale = if q < 50 { 5000 / q } else { 200 - 2 * q };
    let mut out = [0u8; 64];
    for (o, &b) in out.iter_mut().zip(LUMINANCE_QUANT.iter()) {
        *o = ((b as u32 * scale + 50) / 100).clamp(1, 255) as u8;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zigzag_walks_the_anti_diagonals() {
        let mut seen = [false; 64];
        let mut prev_diag = 0;
        for (k, &idx) in ZIGZAG.iter().enumerate() {
            assert!(!seen[idx as usize], "duplicate at {k}");
            seen[idx as usize] = true;
            let (row, col) = (idx / 8, idx % 8);
            let diag = row + col;
            assert!(diag == prev_diag || diag == prev_diag + 1);
            prev_diag = diag;
            if k > 0 {
                // Within an anti-diagonal the direction alternates: even
                // diagonals run up-right (row decreasing), odd ones down-left.
                let p = ZIGZAG[k - 1];
                if p / 8 + p % 8 == diag {
                    if diag % 2 == 0 {
                        assert_eq!(row + 1, p / 8);
                    } else {
                        assert_eq!(row, p / 8 + 1);
                    }
                }
            }
        }
    }

    #[test]
    fn huffman_specs_are_consistent() {
        let dc: u32 = DC_LUMINANCE_BITS.iter().map(|&b| b as u32).sum();
        let ac: u32 = AC_LUMINANCE_BITS.iter().map(|&b| b as u32).sum();
        assert_eq!(dc as usize, DC_LUMINANCE_VALUES.len());
        assert_eq!(ac as usize, AC_LUMINANCE_VALUES.len());
    }

    #[test]
    fn ijg_scaling() {
        assert_eq!(scaled_luminance_table(50).unwrap(), LUMINANCE_QUANT);
        assert!(scaled_luminance_table(100).unwrap().iter().all(|&q| q == 1));
        let q90 = scaled_luminance_table(90).unwrap();
        // 16 * 20 / 100 = 3.2 -> 3 (+0.5 rounding), 99 * 20 / 100 = 19.8 -> 20.
        assert_eq!(q90[0], 3);
        assert_eq!(q90[63], 20);
        let q1 = scaled_luminance_table(1).unwrap();
        assert!(q1.iter().all(|&q| q == 255));
        assert!(scaled_luminance_table(0).is_err());
        assert!(scaled_luminance_table(101).is_err());
    }
}
