//! `Scene.observe_trial`: a trial watched by the library's tactile observer and its match
//! hook, with what they saw handed to Python as numpy arrays.

use numpy::IntoPyArray as _;
use numpy::ndarray::{ArrayD, IxDyn};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use grasplab::model::Model;
use grasplab::tactile::TactileSensor;
use grasplab::trial::{MatchSnapshot, Phase, TactileObserver, TrialObserver, TrialSetup};
use grasplab::world::World;

/// One match of the closed loop, copied out of the borrowed [`MatchSnapshot`] (its buffers
/// are the matcher's scratch, valid for the call only).
pub struct MatchRecord {
    finger: usize,
    iteration: usize,
    time_s: f64,
    matched: grasplab::trial::TouchMatch,
    estimated_error_mm: [f64; 2],
    reference: Vec<u8>,
    window: Vec<u8>,
    costs: Vec<u32>,
    error: Vec<i16>,
    dct_coefficients: Vec<i16>,
    reconstruction: Vec<i16>,
}

/// What a trial showed its observer: every tactile sample of the three pads, and every
/// match of the closed loop.
#[derive(Default)]
pub struct Observation {
    /// The pads, seeded like the trial's own sensor (built when the trial starts, from
    /// the seed it drew, as the rerun recorder does).
    tactile: Option<TactileObserver>,
    /// Why the pads could not be built (the hand's tactile model is validated when the
    /// scene loads, so this is not expected).
    tactile_error: Option<String>,
    matches: Vec<MatchRecord>,
}

impl TrialObserver for Observation {
    fn on_trial_start(&mut self, model: &Model, setup: &TrialSetup) {
        // The same seed as the trial's own sensor (`run_trial` attaches one in closed
        // loop): the observed frames are the ones the correction measured.
        let mut tactile = model.hand.model.tactile;
        tactile.seed = setup.tactile_seed;
        match TactileSensor::new(&tactile, model.object.asset.polygon.clone()) {
            Ok(sensor) => self.tactile = Some(TactileObserver::new(sensor)),
            Err(e) => self.tactile_error = Some(e.to_string()),
        }
    }

    fn on_step(&mut self, world: &World, phase: Phase) {
        if let Some(t) = &mut self.tactile {
            t.on_step(world, phase);
        }
    }

    fn on_match(&mut self, s: &MatchSnapshot<'_>) {
        self.matches.push(MatchRecord {
            finger: s.finger,
            iteration: s.iteration,
            time_s: s.time_s,
            matched: *s.matched,
            estimated_error_mm: s.estimated_error_mm,
            reference: s.reference.to_vec(),
            window: s.window.to_vec(),
            costs: s.costs.to_vec(),
            error: s.error.to_vec(),
            dct_coefficients: s.dct_coefficients.to_vec(),
            reconstruction: s.reconstruction.to_vec(),
        });
    }
}

/// The phase's name (the recorder's `trial/phase` numbers it 0..3 in this order).
fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Approach => "approach",
        Phase::Squeeze => "squeeze",
        Phase::Settle => "settle",
        Phase::Disturb => "disturb",
    }
}

/// A numpy array of `shape` holding `data` (row-major).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyRuntimeError::new_err(format!("array of shape {shape:?}: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}

/// The sizes of the matcher's buffers for this scene: block N, window N + 2p, cost
/// surface 2p + 1, DCT coefficients per match (whole 8 x 8 blocks of G_e) — so arrays have
/// their shape even when no match ran (open loop).
fn match_sizes(model: &Model) -> (usize, usize, usize, usize) {
    let n = model.hand.model.tactile.rows;
    let p = model.closed_loop.search_range_px;
    (n, n + 2 * p, 2 * p + 1, n.div_ceil(8) * n.div_ceil(8) * 64)
}

impl Observation {
    /// Why the observation is incomplete, if it is.
    pub fn error(&self) -> Option<&str> {
        self.tactile_error.as_deref()
    }

    /// The tactile record as a dict of numpy arrays (see `_grasplab.pyi`, `TactileRecord`).
    pub fn tactile_dict<'py>(
        &self,
        py: Python<'py>,
        model: &Model,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tm = &model.hand.model.tactile;
        let (rows, cols) = (tm.rows, tm.cols);
        let samples = self.tactile.as_ref().map_or(&[][..], |t| &t.samples[..]);
        let n = samples.len();
        let d = PyDict::new(py);
        d.set_item("rows", rows)?;
        d.set_item("cols", cols)?;
        d.set_item("tactel_area_m2", tm.tactel_area_m2())?;
        d.set_item("frame_period_s", tm.frame_period_s())?;
        d.set_item(
            "time_s",
            array(py, &[n], samples.iter().map(|s| s.time_s).collect())?,
        )?;
        d.set_item(
            "step",
            array(
                py,
                &[n],
                samples.iter().map(|s| s.step).collect::<Vec<u64>>(),
            )?,
        )?;
        d.set_item(
            "phase",
            PyList::new(py, samples.iter().map(|s| phase_name(s.phase)))?,
        )?;
        let fingers = PyList::empty(py);
        for i in 0..grasplab::FINGER_COUNT {
            let f = PyDict::new(py);
            // f32: the pads' pressures are quantized well above f32's resolution, and a
            // float32 frame stack is what image and learning code expects.
            let frames = |ideal: bool| -> Vec<f32> {
                samples
                    .iter()
                    .flat_map(|s| {
                        let fs = &s.fingers[i];
                        let frame = if ideal { &fs.ideal } else { &fs.frame };
                        frame.pressure_pa.iter().map(|&p| p as f32)
                    })
                    .collect()
            };
            f.set_item("pressure_pa", array(py, &[n, rows, cols], frames(false))?)?;
            f.set_item(
                "ideal_pressure_pa",
                array(py, &[n, rows, cols], frames(true))?,
            )?;
            let per = |g: &dyn Fn(&grasplab::tactile::TactileFrame) -> f64| -> Vec<f64> {
                samples.iter().map(|s| g(&s.fingers[i].frame)).collect()
            };
            f.set_item(
                "touching",
                array(
                    py,
                    &[n],
                    samples
                        .iter()
                        .map(|s| s.fingers[i].frame.touching)
                        .collect::<Vec<bool>>(),
                )?,
            )?;
            f.set_item(
                "normal_force_n",
                array(py, &[n], per(&|fr| fr.normal_force_n))?,
            )?;
            f.set_item(
                "total_force_n",
                array(py, &[n], per(&|fr| fr.total_force_n()))?,
            )?;
            let pose: Vec<f64> = samples
                .iter()
                .flat_map(|s| {
                    let p = s.fingers[i].frame.world_from_pad;
                    [p.translation.x, p.translation.y, p.angle_rad]
                })
                .collect();
            f.set_item("pad_pose", array(py, &[n, 3], pose)?)?;
            fingers.append(f)?;
        }
        d.set_item("fingers", fingers)?;
        Ok(d)
    }

    /// The matches as a dict of stacked numpy arrays, one row per match in the order
    /// they ran (see `_grasplab.pyi`, `MatchRecord`).
    pub fn matches_dict<'py>(
        &self,
        py: Python<'py>,
        model: &Model,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (n, w, s, coeffs) = match_sizes(model);
        let ms = &self.matches;
        let m = ms.len();
        let d = PyDict::new(py);
        d.set_item("block_px", n)?;
        d.set_item("window_px", w)?;
        let ints =
            |g: fn(&MatchRecord) -> usize| -> Vec<i64> { ms.iter().map(|r| g(r) as i64).collect() };
        let floats = |g: fn(&MatchRecord) -> f64| -> Vec<f64> { ms.iter().map(g).collect() };
        let flags = |g: fn(&MatchRecord) -> bool| -> Vec<bool> { ms.iter().map(g).collect() };
        d.set_item("finger", array(py, &[m], ints(|r| r.finger))?)?;
        d.set_item("iteration", array(py, &[m], ints(|r| r.iteration))?)?;
        d.set_item("time_s", array(py, &[m], floats(|r| r.time_s))?)?;
        d.set_item(
            "motion_px",
            array(
                py,
                &[m, 2],
                ms.iter().flat_map(|r| r.matched.motion_px).collect(),
            )?,
        )?;
        d.set_item("mad", array(py, &[m], floats(|r| r.matched.mad))?)?;
        d.set_item("recentred", array(py, &[m], ints(|r| r.matched.recentred))?)?;
        d.set_item(
            "tangent_observable",
            array(py, &[m], flags(|r| r.matched.tangent_observable))?,
        )?;
        d.set_item(
            "normal_observable",
            array(py, &[m], flags(|r| r.matched.normal_observable))?,
        )?;
        d.set_item("weak", array(py, &[m], flags(|r| r.matched.weak))?)?;
        d.set_item(
            "out_of_range",
            array(py, &[m], flags(|r| r.matched.out_of_range))?,
        )?;
        d.set_item(
            "estimated_error_mm",
            array(
                py,
                &[m, 2],
                ms.iter().flat_map(|r| r.estimated_error_mm).collect(),
            )?,
        )?;
        d.set_item("bits", array(py, &[m], ints(|r| r.matched.coding.bits))?)?;
        // NaN where the reconstruction was exact (the results file's null).
        d.set_item(
            "psnr_db",
            array(
                py,
                &[m],
                floats(|r| r.matched.coding.psnr_db.unwrap_or(f64::NAN)),
            )?,
        )?;
        let stack = |g: fn(&MatchRecord) -> &[u8]| -> Vec<u8> {
            ms.iter().flat_map(|r| g(r).iter().copied()).collect()
        };
        d.set_item("reference", array(py, &[m, n, n], stack(|r| &r.reference))?)?;
        d.set_item("window", array(py, &[m, w, w], stack(|r| &r.window))?)?;
        let costs: Vec<u32> = ms.iter().flat_map(|r| r.costs.iter().copied()).collect();
        // MAD = SAD / N² (the matcher's `CostSurface::mad`); NaN where a fast search did
        // not evaluate the shift (SAD u32::MAX).
        let n2 = (n * n) as f64;
        let mad_surface: Vec<f64> = costs
            .iter()
            .map(|&c| {
                if c == u32::MAX {
                    f64::NAN
                } else {
                    f64::from(c) / n2
                }
            })
            .collect();
        d.set_item("cost", array(py, &[m, s, s], costs)?)?;
        d.set_item("mad_surface", array(py, &[m, s, s], mad_surface)?)?;
        let stack16 = |g: fn(&MatchRecord) -> &[i16]| -> Vec<i16> {
            ms.iter().flat_map(|r| g(r).iter().copied()).collect()
        };
        d.set_item("error", array(py, &[m, n, n], stack16(|r| &r.error))?)?;
        d.set_item(
            "reconstruction",
            array(py, &[m, n, n], stack16(|r| &r.reconstruction))?,
        )?;
        d.set_item(
            "dct_coefficients",
            array(py, &[m, coeffs], stack16(|r| &r.dct_coefficients))?,
        )?;
        Ok(d)
    }
}
