//! Baseline JPEG encoder for 8-bit grayscale (T.81 sequential DCT, Huffman).
//!
//! Stream layout: SOI, APP0 (JFIF 1.01), DQT (one 8-bit table), SOF0 (one
//! component, 1x1 sampling), DHT (Annex K luminance DC and AC tables), SOS,
//! entropy-coded data with byte stuffing, EOI — readable by any JPEG viewer.

use super::CodingError;
use super::dct::{Dct8, FORWARD_AXIS_SCALE};
use super::huffman::{BitWriter, HuffmanEncoder, magnitude};
use super::tables::{
    AC_LUMINANCE_BITS, AC_LUMINANCE_VALUES, DC_LUMINANCE_BITS, DC_LUMINANCE_VALUES, ZIGZAG,
    scaled_luminance_table,
};
use crate::imaging::GrayView;
use crate::imaging::signed_to_offset_u8;

/// Size figures of one encoded frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncodeStats {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Whole file (headers + entropy-coded data) in bytes.
    pub total_bytes: usize,
    /// Entropy-coded segment in bytes (after stuffing), the part that scales
    /// with content; the headers are a fixed ~330 bytes.
    pub entropy_bytes: usize,
    /// Bits per frame: 8 · total_bytes.
    pub bits_per_frame: usize,
    /// Bits per pixel of the whole file.
    pub bits_per_pixel: f64,
    /// Raw 8 bits/pixel divided by the file's bits per pixel.
    pub compression_ratio: f64,
    /// Raw size divided by the entropy-coded size (headers excluded).
    pub entropy_compression_ratio: f64,
}

/// A reusable encoder: the DCT plan, tables and buffers are built once.
#[derive(Debug, Clone)]
pub struct JpegEncoder {
    quality: u8,
    /// Quantization table, natural order (row = vertical frequency).
    quant: [u8; 64],
    /// DCT scale / Q in natural order (what [`Dct8::forward_raw`] produces).
    forward_scale: [f32; 64],
    /// The same factors in the transposed layout of the reference path.
    forward_scale_transposed: [f32; 64],
    /// Zig-zag position -> transposed index (reference path).
    zigzag_transposed: [u8; 64],
    dct: Dct8,
    dc: HuffmanEncoder,
    ac: HuffmanEncoder,
    offset_scratch: Vec<u8>,
    /// MCUs (blocks) between restart markers; 0 = none.
    restart_interval: u16,
}

/// Index in the transposed layout (u * 8 + v) of natural index v * 8 + u.
#[inline]
pub(crate) fn transposed(natural: usize) -> usize {
    (natural % 8) * 8 + natural / 8
}

/// Rounds half away from zero (the JPEG quantizer convention) and clamps to
/// ±`limit`. Branch-free so the 64-coefficient loop vectorises: add ±0.5,
/// clamp (a NaN becomes −limit, since `max` returns the non-NaN operand),
/// truncate.
#[inline]
fn quantize(x: f32, limit: f32) -> i32 {
    let clamped = (x + 0.5f32.copysign(x)).max(-limit).min(limit);
    // SAFETY: `clamped` is finite and within ±limit (<= 1024): `max` maps
    // NaN to −limit and the clamp bounds the rest, so the truncating
    // conversion is defined. (`as i32` would add per-lane saturation checks
    // that stop the loop from vectorising.)
    unsafe { clamped.to_int_unchecked::<i32>() }
}

/// Scales the natural-order coefficients by `scale` (DCT scale / Q), rounds
/// and clamps them (DC to −1024..=1023, AC to ±1023) and writes them in
/// zig-zag order: the quantizer of [`quantize_zigzag_reference`] without
/// zero-filling a buffer it then overwrites.
#[inline]
fn quantize_zigzag(coefficients: &[f32; 64], scale: &[f32; 64], zigzag_out: &mut [i16; 64]) {
    let mut q: [i32; 64] = std::array::from_fn(|i| quantize(coefficients[i] * scale[i], 1023.0));
    // DC may reach -1024 (an all-black block at Q = 1).
    q[0] = quantize(coefficients[0] * scale[0], 1024.0).min(1023);
    for (o, &z) in zigzag_out.iter_mut().zip(ZIGZAG.iter()) {
        // `& 63` proves the index in range (entries are < 64), so no bounds check.
        *o = q[z as usize & 63] as i16;
    }
}

/// Scales the coefficients by `scale` (DCT scale / Q, same layout), rounds
/// and clamps them (DC to −1024..=1023, AC to ±1023) and writes them in
/// zig-zag order: `zigzag_out[k] = q[order[k]]`. The reference path's
/// quantizer, as first implemented.
#[inline]
fn quantize_zigzag_reference(
    coefficients: &[f32; 64],
    scale: &[f32; 64],
    order: &[u8; 64],
    zigzag_out: &mut [i16; 64],
) {
    let mut q = [0i32; 64];
    for ((o, &c), &s) in q.iter_mut().zip(coefficients.iter()).zip(scale.iter()) {
        *o = quantize(c * s, 1023.0);
    }
    // DC may reach -1024 (an all-black block at Q = 1).
    q[0] = quantize(coefficients[0] * scale[0], 1024.0).min(1023);
    for (o, &t) in zigzag_out.iter_mut().zip(order.iter()) {
        // `& 63` proves the index in range (entries are < 64), so no bounds check.
        *o = q[t as usize & 63] as i16;
    }
}

impl JpegEncoder {
    /// An encoder at `quality` 1..=100 (IJG scaling of the Annex K table).
    pub fn new(quality: u8) -> Result<Self, CodingError> {
        let quant = scaled_luminance_table(quality)?;
        let mut forward_scale = [0f32; 64];
        let mut forward_scale_transposed = [0f32; 64];
        for v in 0..8 {
            for u in 0..8 {
                let s = FORWARD_AXIS_SCALE[u] * FORWARD_AXIS_SCALE[v] / quant[v * 8 + u] as f32;
                forward_scale[v * 8 + u] = s;
                forward_scale_transposed[u * 8 + v] = s;
            }
        }
        let mut zigzag_transposed = [0u8; 64];
        for (k, &nat) in ZIGZAG.iter().enumerate() {
            zigzag_transposed[k] = transposed(nat as usize) as u8;
        }
        Ok(Self {
            quality,
            quant,
            forward_scale,
            forward_scale_transposed,
            zigzag_transposed,
            dct: Dct8::new(),
            dc: HuffmanEncoder::new(&DC_LUMINANCE_BITS, &DC_LUMINANCE_VALUES)?,
            ac: HuffmanEncoder::new(&AC_LUMINANCE_BITS, &AC_LUMINANCE_VALUES)?,
            offset_scratch: Vec::new(),
            restart_interval: 0,
        })
    }

    /// Emits a restart marker (RSTn, with a DRI segment in the header) every
    /// `blocks` blocks; 0 disables them (the default). Restarts bound the
    /// damage of a transmission error to one interval, for a few bytes each.
    pub fn with_restart_interval(mut self, blocks: u16) -> Self {
        self.restart_interval = blocks;
        self
    }

    /// The quality setting.
    pub fn quality(&self) -> u8 {
        self.quality
    }

    /// The quantization table in natural order.
    pub fn quant_table(&self) -> &[u8; 64] {
        &self.quant
    }

    /// Level-shifted 8x8 block (`f - 128`, natural order) to quantized
    /// coefficients in zig-zag order: DCT-II, scale, divide by Q, round half
    /// away from zero. DC is clamped to −1024..=1023 and AC to ±1023, the
    /// ranges the baseline Huffman categories cover. `block` is scratch: it
    /// holds the unscaled coefficients (natural order) afterwards.
    pub fn transform_quantize(&mut self, block: &mut [f32; 64], zigzag_out: &mut [i16; 64]) {
        // The coefficients come out in natural order, so the zig-zag table
        // indexes them directly.
        self.dct.forward_raw(block);
        quantize_zigzag(block, &self.forward_scale, zigzag_out);
    }

    /// [`JpegEncoder::transform_quantize`] as first implemented: one scalar
    /// rustdct butterfly call per row (coefficients in transposed layout).
    /// Same output, bit for bit; kept as the baseline the equivalence tests
    /// and the coding bench compare against.
    #[doc(hidden)]
    pub fn transform_quantize_reference(
        &mut self,
        block: &mut [f32; 64],
        zigzag_out: &mut [i16; 64],
    ) {
        self.dct.forward_raw_transposed(block);
        quantize_zigzag_reference(
            block,
            &self.forward_scale_transposed,
            &self.zigzag_transposed,
            zigzag_out,
        );
    }

    /// Loads block (bx, by) level-shifted, replicating the last row/column
    /// past the image edge.
    fn load_block(image: &GrayView, bx: usize, by: usize, block: &mut [f32; 64]) {
        let (w, h) = (image.width(), image.height());
        let x0 = bx * 8;
        let y0 = by * 8;
        for y in 0..8 {
            let row = image.row_unchecked((y0 + y).min(h - 1));
            let dst = &mut block[y * 8..y * 8 + 8];
            if x0 + 8 <= w {
                for (d, &s) in dst.iter_mut().zip(&row[x0..x0 + 8]) {
                    *d = s as f32 - 128.0;
                }
            } else {
                for (x, d) in dst.iter_mut().enumerate() {
                    *d = row[(x0 + x).min(w - 1)] as f32 - 128.0;
                }
            }
        }
    }

    /// Encodes `image` as a baseline JPEG, replacing the contents of `out`.
    /// Sizes that are not multiples of 8 are padded by edge replication
    /// (the header carries the true size; decoders crop).
    pub fn encode_into(
        &mut self,
        image: &GrayView,
        out: &mut Vec<u8>,
    ) -> Result<EncodeStats, CodingError> {
        let (w, h) = (image.width(), image.height());
        if w > u16::MAX as usize || h > u16::MAX as usize {
            return Err(CodingError::TooLarge {
                width: w,
                height: h,
            });
        }
        out.clear();
        self.write_headers(w as u16, h as u16, out);
        let entropy_start = out.len();
        let mut writer = BitWriter::new(out);
        let mut block = [0f32; 64];
        let mut zz = [0i16; 64];
        let mut prev_dc = 0i32;
        let interval = self.restart_interval as usize;
        let mut count = 0usize;
        for by in 0..h.div_ceil(8) {
            for bx in 0..w.div_ceil(8) {
                if interval > 0 && count > 0 && count.is_multiple_of(interval) {
                    // Byte-align, emit RSTn (n cycles 0..7), reset the DC predictor.
                    writer = writer.restart(((count / interval - 1) % 8) as u8);
                    prev_dc = 0;
                }
                count += 1;
                Self::load_block(image, bx, by, &mut block);
                self.transform_quantize(&mut block, &mut zz);
                self.encode_block(&zz, &mut prev_dc, &mut writer);
            }
        }
        writer.finish();
        let entropy_bytes = out.len() - entropy_start;
        out.extend_from_slice(&[0xFF, 0xD9]);
        let pixels = (w * h) as f64;
        let total_bytes = out.len();
        Ok(EncodeStats {
            width: w,
            height: h,
            total_bytes,
            entropy_bytes,
            bits_per_frame: total_bytes * 8,
            bits_per_pixel: total_bytes as f64 * 8.0 / pixels,
            compression_ratio: pixels / total_bytes as f64,
            entropy_compression_ratio: pixels / entropy_bytes.max(1) as f64,
        })
    }

    /// Encodes `image` into a new buffer.
    pub fn encode(&mut self, image: &GrayView) -> Result<(Vec<u8>, EncodeStats), CodingError> {
        let mut out = Vec::new();
        let stats = self.encode_into(image, &mut out)?;
        Ok((out, stats))
    }

    /// Encodes a signed error image (e.g. the grasp error G_e, row-major
    /// `width` x `height`) after mapping it to u8 with offset 128:
    /// `clamp(e + 128, 0, 255)`. Zero error is grey 128; errors beyond
    /// −128..=127 saturate. Decode with [`super::JpegDecoder::decode_signed_into`].
    pub fn encode_signed_into(
        &mut self,
        error: &[i16],
        width: usize,
        height: usize,
        out: &mut Vec<u8>,
    ) -> Result<EncodeStats, CodingError> {
        let n = width
            .checked_mul(height)
            .ok_or(CodingError::TooLarge { width, height })?;
        if error.len() != n {
            return Err(CodingError::SizeMismatch {
                expected: n,
                got: error.len(),
            });
        }
        let mut scratch = std::mem::take(&mut self.offset_scratch);
        scratch.resize(n, 0);
        signed_to_offset_u8(error, &mut scratch);
        let result = GrayView::packed(&scratch, width, height)
            .map_err(|_| CodingError::Empty)
            .and_then(|view| self.encode_into(&view, out));
        self.offset_scratch = scratch;
        result
    }

    fn encode_block(&self, zz: &[i16; 64], prev_dc: &mut i32, w: &mut BitWriter) {
        let dc = zz[0] as i32;
        let (cat, bits) = magnitude(dc - *prev_dc);
        *prev_dc = dc;
        let (code, len) = self.dc.get(cat as u8);
        w.put(code, len);
        w.put(bits, cat);
        let mut run = 0u32;
        for &c in &zz[1..] {
            if c == 0 {
                run += 1;
                continue;
            }
            while run > 15 {
                let (code, len) = self.ac.get(0xF0);
                w.put(code, len);
                run -= 16;
            }
            let (cat, bits) = magnitude(c as i32);
            let (code, len) = self.ac.get(((run << 4) | cat) as u8);
            w.put(code, len);
            w.put(bits, cat);
            run = 0;
        }
        if run > 0 {
            let (code, len) = self.ac.get(0x00);
            w.put(code, len);
        }
    }

    fn write_headers(&self, width: u16, height: u16, out: &mut Vec<u8>) {
        // SOI
        out.extend_from_slice(&[0xFF, 0xD8]);
        // APP0 JFIF 1.01, no density units, aspect 1:1, no thumbnail.
        out.extend_from_slice(&[
            0xFF, 0xE0, 0x00, 0x10, b'J', b'F', b'I', b'F', 0x00, 0x01, 0x01, 0x00, 0x00, 0x01,
            0x00, 0x01, 0x00, 0x00,
        ]);
        // DQT: table 0, 8-bit precision, entries in zig-zag order.
        out.extend_from_slice(&[0xFF, 0xDB, 0x00, 0x43, 0x00]);
        out.extend(ZIGZAG.iter().map(|&nat| self.quant[nat as usize]));
        // SOF0: 8-bit, height, width, 1 component (id 1, 1x1, table 0).
        let [hh, hl] = height.to_be_bytes();
        let [wh, wl] = width.to_be_bytes();
        out.extend_from_slice(&[
            0xFF, 0xC0, 0x00, 0x0B, 0x08, hh, hl, wh, wl, 0x01, 0x01, 0x11, 0x00,
        ]);
        // DHT: DC table 0 and AC table 0 in one segment.
        let len = 2 + (1 + 16 + DC_LUMINANCE_VALUES.len()) + (1 + 16 + AC_LUMINANCE_VALUES.len());
        out.extend_from_slice(&[0xFF, 0xC4]);
        out.extend_from_slice(&(len as u16).to_be_bytes());
        out.push(0x00);
        out.extend_from_slice(&DC_LUMINANCE_BITS);
        out.extend_from_slice(&DC_LUMINANCE_VALUES);
        out.push(0x10);
        out.extend_from_slice(&AC_LUMINANCE_BITS);
        out.extend_from_slice(&AC_LUMINANCE_VALUES);
        // DRI: restart interval in MCUs (one block each for one component).
        if self.restart_interval > 0 {
            let [ri_h, ri_l] = self.restart_interval.to_be_bytes();
            out.extend_from_slice(&[0xFF, 0xDD, 0x00, 0x04, ri_h, ri_l]);
        }
        // SOS: 1 component (id 1, DC 0 / AC 0), spectral 0..63, no approximation.
        out.extend_from_slice(&[0xFF, 0xDA, 0x00, 0x08, 0x01, 0x01, 0x00, 0x00, 0x3F, 0x00]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 2048,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// The fast transform + quantization gives exactly the reference
        /// path's coefficients, at any quality (clamps included: quality 100
        /// has Q = 1, where a flat ±128 block reaches the DC limits).
        #[test]
        fn transform_quantize_equals_the_reference(
            quality in 1u8..=100,
            pixels in proptest::collection::vec(
                proptest::prop_oneof![0u8..=255, proptest::sample::select(vec![0u8, 255])],
                64,
            ),
        ) {
            let mut enc = JpegEncoder::new(quality).unwrap();
            let block: [f32; 64] = std::array::from_fn(|i| pixels[i] as f32 - 128.0);
            let (mut a, mut b) = (block, block);
            let (mut za, mut zb) = ([0i16; 64], [0i16; 64]);
            enc.transform_quantize(&mut a, &mut za);
            enc.transform_quantize_reference(&mut b, &mut zb);
            proptest::prop_assert_eq!(za, zb);
        }
    }

    #[test]
    fn flat_extreme_blocks_hit_the_dc_clamps_identically() {
        let mut enc = JpegEncoder::new(100).unwrap();
        for level in [-128.0f32, 127.0] {
            let (mut a, mut b) = ([level; 64], [level; 64]);
            let (mut za, mut zb) = ([0i16; 64], [0i16; 64]);
            enc.transform_quantize(&mut a, &mut za);
            enc.transform_quantize_reference(&mut b, &mut zb);
            assert_eq!(za, zb);
        }
    }
}
