//! Run-based connected-component labelling of a thresholded frame.
//!
//! Foreground is 8-connected and background 4-connected (the usual pair that
//! makes every closed foreground curve separate inside from outside). Working
//! on runs instead of pixels keeps the union–find small: an 80 px object is
//! about 80 runs, not 5000 pixels. Background components that do not touch
//! the frame border are holes; each is attributed to the foreground blob that
//! encloses it.

use nalgebra::Point2;

/// A horizontal run of equal-class pixels, `[start, end)` on `row`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Run {
    pub row: u32,
    pub start: u32,
    pub end: u32,
}

/// Axis-aligned pixel bounding box, inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundingBox {
    /// Leftmost column.
    pub min_col: u32,
    /// Topmost row.
    pub min_row: u32,
    /// Rightmost column.
    pub max_col: u32,
    /// Bottom row.
    pub max_row: u32,
}

impl BoundingBox {
    fn of(r: &Run) -> Self {
        Self {
            min_col: r.start,
            min_row: r.row,
            max_col: r.end - 1,
            max_row: r.row,
        }
    }
    fn grow(&mut self, r: &Run) {
        self.min_col = self.min_col.min(r.start);
        self.max_col = self.max_col.max(r.end - 1);
        self.min_row = self.min_row.min(r.row);
        self.max_row = self.max_row.max(r.row);
    }
}

/// Accumulated statistics of one connected region.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Region {
    pub area_px: u64,
    /// Σ of pixel-centre x and y, for the centroid.
    pub sum_x: f64,
    pub sum_y: f64,
    pub bbox: BoundingBox,
    pub touches_border: bool,
    /// Index of the region's first run in raster order (its top-left pixel starts it).
    pub first_run: usize,
    /// For holes: the foreground blob that encloses it.
    pub parent_blob: usize,
}

impl Region {
    pub fn centroid_px(&self) -> Point2<f64> {
        let a = self.area_px as f64;
        Point2::new(self.sum_x / a, self.sum_y / a)
    }
}

/// Labelling buffers, reused frame to frame.
#[derive(Debug, Default)]
pub(crate) struct Components {
    pub fg_runs: Vec<Run>,
    fg_parent: Vec<u32>,
    /// Blob index of each foreground run.
    pub fg_blob: Vec<u32>,
    /// `fg_row_start[j]..fg_row_start[j+1]` are the foreground runs of row `j`.
    fg_row_start: Vec<u32>,
    bg_runs: Vec<Run>,
    bg_parent: Vec<u32>,
    bg_region: Vec<u32>,
    pub blobs: Vec<Region>,
    /// Every background region (holes are those with `touches_border == false`).
    pub background: Vec<Region>,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Union keeping the smaller index as root, so a root is its component's first run.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let ra = find(parent, a);
    let rb = find(parent, b);
    if ra < rb {
        parent[rb as usize] = ra;
    } else if rb < ra {
        parent[ra as usize] = rb;
    }
}

/// Links the runs of the current row to those of the previous row.
/// `reach` is 1 for 8-connectivity (diagonal contact counts) and 0 for 4.
fn link_rows(
    runs: &[Run],
    parent: &mut [u32],
    prev: (usize, usize),
    cur: (usize, usize),
    reach: u32,
) {
    let mut p = prev.0;
    for c in cur.0..cur.1 {
        let (s, e) = (runs[c].start, runs[c].end);
        // Skip previous runs entirely left of this one's reach.
        while p < prev.1 && runs[p].end + reach <= s {
            p += 1;
        }
        let mut q = p;
        while q < prev.1 && runs[q].start < e + reach {
            union(parent, c as u32, q as u32);
            q += 1;
        }
    }
}

impl Components {
    /// Labels `pixels` (row-major `width` x `height`): foreground is `v > threshold`
    /// when `bright`, else `v <= threshold`.
    pub fn label(&mut self, pixels: &[u8], width: u32, height: u32, threshold: u8, bright: bool) {
        let class_of = Classes { threshold, bright };
        self.fg_runs.clear();
        self.bg_runs.clear();
        self.fg_parent.clear();
        self.bg_parent.clear();
        self.fg_row_start.clear();
        let w = width as usize;
        let mut bg_row_prev = (0usize, 0usize);
        let mut fg_row_prev = (0usize, 0usize);
        for (j, row) in pixels.chunks_exact(w).enumerate().take(height as usize) {
            let fg0 = self.fg_runs.len();
            let bg0 = self.bg_runs.len();
            self.fg_row_start.push(fg0 as u32);
            let mut i = 0usize;
            while i < w {
                let class = class_of.fg(row[i]);
                let k = run_end(row, i + 1, class, &class_of);
                let run = Run {
                    row: j as u32,
                    start: i as u32,
                    end: k as u32,
                };
                if class {
                    self.fg_parent.push(self.fg_runs.len() as u32);
                    self.fg_runs.push(run);
                } else {
                    self.bg_parent.push(self.bg_runs.len() as u32);
                    self.bg_runs.push(run);
                }
                i = k;
            }
            let fg_cur = (fg0, self.fg_runs.len());
            let bg_cur = (bg0, self.bg_runs.len());
            if j > 0 {
                link_rows(&self.fg_runs, &mut self.fg_parent, fg_row_prev, fg_cur, 1);
                link_rows(&self.bg_runs, &mut self.bg_parent, bg_row_prev, bg_cur, 0);
            }
            fg_row_prev = fg_cur;
            bg_row_prev = bg_cur;
        }
        self.fg_row_start.push(self.fg_runs.len() as u32);
        collect(
            &self.fg_runs,
            &mut self.fg_parent,
            &mut self.fg_blob,
            &mut self.blobs,
            width,
            height,
        );
        collect(
            &self.bg_runs,
            &mut self.bg_parent,
            &mut self.bg_region,
            &mut self.background,
            width,
            height,
        );
        // Attribute each hole to the blob owning the pixel just above its top-left pixel
        // (that pixel is foreground, or it would belong to the hole).
        for r in 0..self.background.len() {
            if self.background[r].touches_border {
                continue;
            }
            let first = self.bg_runs[self.background[r].first_run];
            let (row, col) = (first.row - 1, first.start);
            let lo = self.fg_row_start[row as usize] as usize;
            let hi = self.fg_row_start[row as usize + 1] as usize;
            let runs = &self.fg_runs[lo..hi];
            let k = runs.partition_point(|run| run.end <= col);
            if k < runs.len() && runs[k].start <= col {
                self.background[r].parent_blob = self.fg_blob[lo + k] as usize;
            }
        }
    }

    /// Writes 1 into `mask` for every pixel of blob `blob`, 0 elsewhere.
    pub fn paint_blob(&self, blob: usize, width: u32, mask: &mut [u8]) {
        mask.fill(0);
        let w = width as usize;
        let first = self.blobs[blob].first_run;
        for (run, &b) in self.fg_runs[first..].iter().zip(&self.fg_blob[first..]) {
            if b as usize == blob {
                let o = run.row as usize * w;
                mask[o + run.start as usize..o + run.end as usize].fill(1);
            }
        }
    }

    /// The first (top-left) pixel of blob `blob`: its top edge starts the outer contour.
    pub fn blob_start(&self, blob: usize) -> (u32, u32) {
        let r = self.fg_runs[self.blobs[blob].first_run];
        (r.start, r.row)
    }
}

/// Threshold classification of grey levels.
#[derive(Clone, Copy)]
struct Classes {
    threshold: u8,
    bright: bool,
}

impl Classes {
    #[inline]
    fn fg(&self, v: u8) -> bool {
        (v > self.threshold) == self.bright
    }
}

/// End of the run of `class` pixels starting before `from`. Whole 16-pixel
/// blocks of one class are skipped with a branch-free (vectorisable) test:
/// a frame is mostly one long background run per row.
#[inline]
fn run_end(row: &[u8], from: usize, class: bool, c: &Classes) -> usize {
    let mut k = from;
    while k + 16 <= row.len() {
        let block = &row[k..k + 16];
        if block.iter().fold(true, |all, &v| all & (c.fg(v) == class)) {
            k += 16;
        } else {
            break;
        }
    }
    while k < row.len() && c.fg(row[k]) == class {
        k += 1;
    }
    k
}

/// Resolves run roots into regions numbered in raster order and accumulates their statistics.
fn collect(
    runs: &[Run],
    parent: &mut [u32],
    region_of_run: &mut Vec<u32>,
    regions: &mut Vec<Region>,
    width: u32,
    height: u32,
) {
    region_of_run.clear();
    regions.clear();
    for (i, run) in runs.iter().enumerate() {
        let root = find(parent, i as u32) as usize;
        let region = if root == i {
            regions.push(Region {
                area_px: 0,
                sum_x: 0.0,
                sum_y: 0.0,
                bbox: BoundingBox::of(run),
                touches_border: false,
                first_run: i,
                parent_blob: usize::MAX,
            });
            (regions.len() - 1) as u32
        } else {
            // Roots precede their members, so the root's region already exists.
            region_of_run[root]
        };
        region_of_run.push(region);
        let g = &mut regions[region as usize];
        let len = f64::from(run.end - run.start);
        g.area_px += u64::from(run.end - run.start);
        // Σ (i + 0.5) over the run's columns.
        g.sum_x += len * (f64::from(run.start) + f64::from(run.end)) * 0.5;
        g.sum_y += len * (f64::from(run.row) + 0.5);
        g.bbox.grow(run);
        if run.row == 0 || run.row + 1 == height || run.start == 0 || run.end == width {
            g.touches_border = true;
        }
    }
}
