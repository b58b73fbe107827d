//! Grey-level histogram and Otsu's threshold.

/// A 256-bin grey-level histogram.
pub type Histogram = [u32; 256];

/// Counts grey levels.
///
/// Frames are mostly flat table, where consecutive equal pixels would make
/// every increment wait for the previous one: a word of 8 equal pixels is
/// counted at once, and mixed words go to four interleaved sub-histograms.
pub fn histogram(pixels: &[u8], hist: &mut Histogram) {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let mut h = [[0u32; 256]; 4];
    let mut chunks = pixels.chunks_exact(8);
    for c in &mut chunks {
        let word = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        if word == (word & 0xFF) * ONES {
            h[0][c[0] as usize] += 8;
        } else {
            for (k, &p) in c.iter().enumerate() {
                h[k & 3][p as usize] += 1;
            }
        }
    }
    for &p in chunks.remainder() {
        h[0][p as usize] += 1;
    }
    for (k, out) in hist.iter_mut().enumerate() {
        *out = h[0][k] + h[1][k] + h[2][k] + h[3][k];
    }
}

/// A split of the histogram into a low class `[0, threshold]` and a high class above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdStats {
    /// Highest grey level of the low class.
    pub threshold: u8,
    /// Mean grey level of the low class.
    pub mean_low: f64,
    /// Mean grey level of the high class.
    pub mean_high: f64,
    /// Fraction of pixels in the high class.
    pub fraction_high: f64,
    /// Otsu's separability η = between-class / total variance, in `[0, 1]`
    /// (about 0.64 for a single Gaussian, near 1 for two well separated modes).
    pub separability: f64,
}

/// Class statistics of the split at `threshold`; `None` if a class is empty.
pub fn split_stats(hist: &Histogram, threshold: u8) -> Option<ThresholdStats> {
    let (mut n0, mut s0, mut n1, mut s1, mut sq) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &c) in hist.iter().enumerate() {
        let c = f64::from(c);
        let v = k as f64;
        sq += c * v * v;
        if k <= threshold as usize {
            n0 += c;
            s0 += c * v;
        } else {
            n1 += c;
            s1 += c * v;
        }
    }
    if n0 == 0.0 || n1 == 0.0 {
        return None;
    }
    let n = n0 + n1;
    let (m0, m1) = (s0 / n0, s1 / n1);
    let mean = (s0 + s1) / n;
    let total_var = sq / n - mean * mean;
    let between = (n0 / n) * (n1 / n) * (m1 - m0) * (m1 - m0);
    Some(ThresholdStats {
        threshold,
        mean_low: m0,
        mean_high: m1,
        fraction_high: n1 / n,
        separability: if total_var > 0.0 {
            (between / total_var).min(1.0)
        } else {
            0.0
        },
    })
}

/// Otsu's threshold: the split maximising the between-class variance.
///
/// When the maximum is a plateau (e.g. a two-level image: every threshold
/// between the levels is equally good) the middle of the plateau is taken, so
/// the split sits halfway between the modes. `None` when the frame has a single
/// grey level.
pub fn otsu(hist: &Histogram) -> Option<ThresholdStats> {
    let total: f64 = hist.iter().map(|&c| f64::from(c)).sum();
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(k, &c)| k as f64 * f64::from(c))
        .sum();
    let (mut w0, mut s0) = (0.0, 0.0);
    let mut best = -1.0;
    let (mut first, mut last) = (0usize, 0usize);
    for (t, &count) in hist.iter().enumerate().take(255) {
        w0 += f64::from(count);
        s0 += t as f64 * f64::from(count);
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let d = s0 / w0 - (sum_all - s0) / w1;
        let between = w0 * w1 * d * d;
        // Relative tolerance: exact plateaus are computed with rounding noise.
        if between > best * (1.0 + 1e-12) {
            best = between;
            first = t;
            last = t;
        } else if between >= best * (1.0 - 1e-12) {
            last = t;
        }
    }
    if best < 0.0 {
        return None;
    }
    split_stats(hist, ((first + last) / 2) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_pixel_flat_or_mixed() {
        let mut pixels = vec![60u8; 1003];
        for (i, p) in pixels.iter_mut().enumerate().skip(500).take(37) {
            *p = (i % 7) as u8 * 30;
        }
        let mut hist = [0u32; 256];
        histogram(&pixels, &mut hist);
        let mut naive = [0u32; 256];
        for &p in &pixels {
            naive[p as usize] += 1;
        }
        assert_eq!(hist, naive);
    }

    #[test]
    fn otsu_splits_two_levels_halfway() {
        let mut hist = [0u32; 256];
        hist[60] = 700;
        hist[210] = 300;
        let s = otsu(&hist).unwrap();
        assert_eq!(s.threshold, 134);
        assert!((s.mean_low - 60.0).abs() < 1e-12 && (s.mean_high - 210.0).abs() < 1e-12);
        assert!((s.separability - 1.0).abs() < 1e-12);
        hist[210] = 0;
        assert!(otsu(&hist).is_none());
    }
}
