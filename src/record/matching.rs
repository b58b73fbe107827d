//! Each tactile–visual match of the closed loop: the reference, the camera window with the
//! motion vector and block, the MAD cost surface, G_e, its DCT blocks and reconstruction.

use super::*;

impl RerunRecorder {
    /// One tactile–visual match: the tactile reference, the camera window with the motion
    /// vector, the MAD cost surface, G_e, its quantized DCT coefficients and its decoded
    /// reconstruction, and the match's figures as scalars.
    pub(super) fn log_match(&mut self, m: &MatchSnapshot<'_>) -> rerun::RecordingStreamResult<()> {
        self.set_time(m.time_s, self.last_step);
        let rec = &self.rec;
        let f = FINGER_PATHS[m.finger.min(FINGER_COUNT - 1)];
        let (n, w) = (m.block_px as u32, m.window_px as u32);
        // One 2-D space per finger's tab: the window at the origin, the reference and the
        // cost surface to its right, apart (images at one origin hide each other).
        let gap = 4.0;
        let right = w as f32 + gap;
        rec.log(
            format!("matcher/{f}/reference"),
            &[
                &rerun::Image::from_l8(m.reference.to_vec(), [n, n]) as &dyn rerun::AsComponents,
                &rerun::Transform3D::from_translation([right, 0.0, 0.0]),
            ],
        )?;
        rec.log(
            format!("matcher/{f}/window"),
            &rerun::Image::from_l8(m.window.to_vec(), [w, w]),
        )?;
        // The motion vector in window pixels, from the window centre, and the matched block.
        let c = 0.5 * w as f32;
        let p = (w - n) as f32 * 0.5;
        let (dx, dy) = (m.matched.motion_px[0] as f32, m.matched.motion_px[1] as f32);
        rec.log(
            format!("matcher/{f}/window/motion"),
            &rerun::Arrows2D::from_vectors([[dx, dy]])
                .with_origins([[c, c]])
                .with_colors([color([255, 60, 60])]),
        )?;
        rec.log(
            format!("matcher/{f}/window/block"),
            &rerun::Boxes2D::from_mins_and_sizes([[p + dx, p + dy]], [[n as f32, n as f32]])
                .with_colors([color([255, 60, 60])]),
        )?;
        // The SAD surface as an image, darkest at the minimum.
        let side = (m.costs.len() as f64).sqrt().round() as u32;
        if side > 0 && (side * side) as usize == m.costs.len() {
            let (lo, hi) = m
                .costs
                .iter()
                .fold((u32::MAX, 0u32), |(lo, hi), &c| (lo.min(c), hi.max(c)));
            let span = (hi - lo).max(1) as f64;
            let px: Vec<u8> = m
                .costs
                .iter()
                .map(|&c| (255.0 * (c - lo) as f64 / span).round() as u8)
                .collect();
            rec.log(
                format!("matcher/{f}/cost"),
                &[
                    &rerun::Image::from_l8(px, [side, side]) as &dyn rerun::AsComponents,
                    &rerun::Transform3D::from_translation([right, n as f32 + gap, 0.0]),
                ],
            )?;
        }
        rec.log(
            format!("matcher/{f}/mad"),
            &rerun::Scalars::single(m.matched.mad),
        )?;
        rec.log(
            format!("matcher/{f}/motion_px"),
            &rerun::Scalars::new([m.matched.motion_px[0], m.matched.motion_px[1]]),
        )?;
        let offset = |v: &[i16]| -> Vec<u8> {
            v.iter()
                .map(|&e| (e as i32 + 128).clamp(0, 255) as u8)
                .collect()
        };
        rec.log(
            format!("coding/{f}/error"),
            &rerun::Image::from_l8(offset(m.error), [n, n]),
        )?;
        // G_e, its coefficients and the reconstruction side by side.
        let blocks = n.div_ceil(8);
        let side = blocks * 8;
        rec.log(
            format!("coding/{f}/reconstruction"),
            &[
                &rerun::Image::from_l8(offset(m.reconstruction), [n, n])
                    as &dyn rerun::AsComponents,
                &rerun::Transform3D::from_translation([
                    n as f32 + side as f32 + 2.0 * gap,
                    0.0,
                    0.0,
                ]),
            ],
        )?;
        // The quantized coefficients of each 8x8 block, laid out as the blocks are (zig-zag
        // order undone), |c| scaled so the largest is white.
        let zigzag = crate::coding::ZIGZAG;
        let peak = m
            .dct_coefficients
            .iter()
            .map(|c| c.unsigned_abs())
            .max()
            .unwrap_or(0)
            .max(1);
        let mut px = vec![0u8; (side * side) as usize];
        for (k, block) in m.dct_coefficients.chunks_exact(64).enumerate() {
            let (bx, by) = (k as u32 % blocks, k as u32 / blocks);
            for (z, &c) in block.iter().enumerate() {
                let natural = zigzag[z] as u32;
                let (x, y) = (bx * 8 + natural % 8, by * 8 + natural / 8);
                px[(y * side + x) as usize] =
                    (255.0 * c.unsigned_abs() as f64 / peak as f64).round() as u8;
            }
        }
        rec.log(
            format!("coding/{f}/dct"),
            &[
                &rerun::Image::from_l8(px, [side, side]) as &dyn rerun::AsComponents,
                &rerun::Transform3D::from_translation([n as f32 + gap, 0.0, 0.0]),
            ],
        )?;
        rec.log(
            format!("coding/{f}/bits"),
            &rerun::Scalars::single(m.matched.coding.bits as f64),
        )?;
        if let Some(psnr) = m.matched.coding.psnr_db {
            rec.log(format!("coding/{f}/psnr_db"), &rerun::Scalars::single(psnr))?;
        }
        rec.log(
            format!("trial/positioning/{f}/estimated_tangential_mm"),
            &rerun::Scalars::single(m.estimated_error_mm[0]),
        )?;
        Ok(())
    }
}
