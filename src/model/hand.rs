//! Hand assets: a palm above the table carrying three planar serial fingers.
//!
//! ```toml
//! name = "planar three-finger hand"
//! fingertip_radius_mm = 5
//! joint_model = "impulse"            # or "multibody"
//! link_mass_kg_per_m = 0.5
//! fingertip_mass_kg = 0.005
//! max_approach_deviation_deg = 50
//!
//! [motor]
//! stiffness_nm_per_rad = 6.0         # position-servo gain of every joint
//! damping_nms_per_rad = 0.06
//! max_torque_nm = 2.0
//!
//! [[fingers]]
//! name = "f1"
//! base_mm = [0, 62]                  # joint 1 position in the palm frame
//! base_angle_deg = -90               # direction of link 1 at zero joint angle
//! links_mm = [38, 32, 22]
//! limits_deg = [[-120, 120], [-150, 150], [-150, 150]]
//!
//! [tactile]                          # optional; every key shown at its default
//! rows = 16
//! cols = 16
//! size_mm = [10, 10]                 # pad extent along u (tangent) and v (normal)
//! frame_rate_hz = 10                 # of simulated time
//! supersampling = 4                  # coverage scanlines per tactel row
//! seed = 0                           # gain map, dead tactels, read noise
//! [tactile.pressure]                 # p = c·k·dⁿ, d = max(0, δ − r²/2R), rescaled to the force
//! stiffness_pa_per_m_n = 1e9
//! exponent = 1.5
//! indentation_mm = 1.0
//! layer_radius_mm = 50.0
//! [tactile.sensor]                   # all off = the ideal sensor
//! gain_sigma = 0.0                   # relative
//! crosstalk = 0.0                    # fraction leaking to each 4-neighbour
//! noise_sigma_kpa = 0.0
//! dead_fraction = 0.0
//! saturation_kpa = 0.0               # 0: none
//! quantization_bits = 0              # 0: continuous
//! full_scale_kpa = 400.0             # quantizer range when no saturation is set
//! ```
//! The links live above the table plane and do not collide with anything; only the
//! fingertip disks (radius f_r, at the end of the last link) reach into the plane and
//! touch the object and each other.

use std::path::{Path, PathBuf};

use nalgebra::Point2;
use serde::Deserialize;

use super::check::Check;
use super::{ModelError, error};
use crate::tactile::{MAX_TACTELS_PER_SIDE, PressureLaw, SensorNoise, TactileModel};

/// How the finger chains are simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointModel {
    /// rapier impulse joints between free rigid bodies (the default: measured faster and stable).
    Impulse,
    /// rapier reduced-coordinate multibody joints.
    Multibody,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandAssetFile {
    name: String,
    fingertip_radius_mm: f64,
    #[serde(default = "default_joint_model")]
    joint_model: JointModel,
    #[serde(default = "default_link_mass")]
    link_mass_kg_per_m: f64,
    #[serde(default = "default_tip_mass")]
    fingertip_mass_kg: f64,
    #[serde(default = "default_deviation")]
    max_approach_deviation_deg: f64,
    motor: MotorFile,
    #[serde(default)]
    fingers: Vec<FingerFile>,
    #[serde(default)]
    tactile: TactileFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct TactileFile {
    rows: usize,
    cols: usize,
    #[serde(deserialize_with = "crate::strict::array")]
    size_mm: [f64; 2],
    frame_rate_hz: f64,
    supersampling: usize,
    seed: u64,
    pressure: PressureFile,
    sensor: SensorFile,
}

impl Default for TactileFile {
    fn default() -> Self {
        let m = TactileModel::default();
        Self {
            rows: m.rows,
            cols: m.cols,
            size_mm: [m.width_m * 1e3, m.height_m * 1e3],
            frame_rate_hz: m.frame_rate_hz,
            supersampling: m.supersampling,
            seed: m.seed,
            pressure: PressureFile::default(),
            sensor: SensorFile::default(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct PressureFile {
    stiffness_pa_per_m_n: f64,
    exponent: f64,
    indentation_mm: f64,
    layer_radius_mm: f64,
}

impl Default for PressureFile {
    fn default() -> Self {
        let p = PressureLaw::default();
        Self {
            stiffness_pa_per_m_n: p.stiffness_pa_per_m_n,
            exponent: p.exponent,
            indentation_mm: p.indentation_m * 1e3,
            layer_radius_mm: p.layer_radius_m * 1e3,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SensorFile {
    gain_sigma: f64,
    crosstalk: f64,
    noise_sigma_kpa: f64,
    dead_fraction: f64,
    saturation_kpa: f64,
    quantization_bits: u32,
    full_scale_kpa: f64,
}

impl Default for SensorFile {
    fn default() -> Self {
        Self {
            gain_sigma: 0.0,
            crosstalk: 0.0,
            noise_sigma_kpa: 0.0,
            dead_fraction: 0.0,
            saturation_kpa: 0.0,
            quantization_bits: 0,
            full_scale_kpa: TactileModel::default().noise.full_scale_pa * 1e-3,
        }
    }
}

fn tactile_model(path: &Path, f: &TactileFile) -> Result<TactileModel, ModelError> {
    let c = Check::new(path, "tactile");
    let side = 1..=MAX_TACTELS_PER_SIDE;
    if !side.contains(&f.rows) {
        return Err(c.err(
            "rows",
            format!("must lie in 1..={MAX_TACTELS_PER_SIDE}, got {}", f.rows),
        ));
    }
    if !side.contains(&f.cols) {
        return Err(c.err(
            "cols",
            format!("must lie in 1..={MAX_TACTELS_PER_SIDE}, got {}", f.cols),
        ));
    }
    if !(1..=16).contains(&f.supersampling) {
        return Err(c.err(
            "supersampling",
            format!("must lie in 1..=16, got {}", f.supersampling),
        ));
    }
    let w = c.above("size_mm[0]", f.size_mm[0], 0.0, 100.0, "mm")? * 1e-3;
    let h = c.above("size_mm[1]", f.size_mm[1], 0.0, 100.0, "mm")? * 1e-3;
    let rate = c.range("frame_rate_hz", f.frame_rate_hz, 0.1, 1e4, "Hz")?;
    let p = Check::new(path, "tactile.pressure");
    let pressure = PressureLaw {
        stiffness_pa_per_m_n: p.above(
            "stiffness_pa_per_m_n",
            f.pressure.stiffness_pa_per_m_n,
            0.0,
            1e15,
            "Pa/mⁿ",
        )?,
        exponent: p.range("exponent", f.pressure.exponent, 0.0, 10.0, "")?,
        indentation_m: p.above("indentation_mm", f.pressure.indentation_mm, 0.0, 50.0, "mm")?
            * 1e-3,
        layer_radius_m: p.above(
            "layer_radius_mm",
            f.pressure.layer_radius_mm,
            0.0,
            1e4,
            "mm",
        )? * 1e-3,
    };
    let s = Check::new(path, "tactile.sensor");
    let sat = s.range("saturation_kpa", f.sensor.saturation_kpa, 0.0, 1e5, "kPa")?;
    if f.sensor.quantization_bits > 24 {
        return Err(s.err(
            "quantization_bits",
            format!(
                "must lie in 0..=24 (0: off), got {}",
                f.sensor.quantization_bits
            ),
        ));
    }
    let noise = SensorNoise {
        gain_sigma: s.range("gain_sigma", f.sensor.gain_sigma, 0.0, 1.0, "(relative)")?,
        crosstalk: s.range("crosstalk", f.sensor.crosstalk, 0.0, 0.25, "")?,
        noise_sigma_pa: s.range("noise_sigma_kpa", f.sensor.noise_sigma_kpa, 0.0, 1e4, "kPa")?
            * 1e3,
        dead_fraction: s.range("dead_fraction", f.sensor.dead_fraction, 0.0, 1.0, "")?,
        saturation_pa: (sat > 0.0).then_some(sat * 1e3),
        quantization_bits: (f.sensor.quantization_bits > 0).then_some(f.sensor.quantization_bits),
        full_scale_pa: s.above("full_scale_kpa", f.sensor.full_scale_kpa, 0.0, 1e5, "kPa")? * 1e3,
    };
    Ok(TactileModel {
        rows: f.rows,
        cols: f.cols,
        width_m: w,
        height_m: h,
        frame_rate_hz: rate,
        supersampling: f.supersampling,
        pressure,
        noise,
        seed: f.seed,
    })
}

fn default_joint_model() -> JointModel {
    JointModel::Impulse
}
fn default_link_mass() -> f64 {
    0.5
}
fn default_tip_mass() -> f64 {
    0.005
}
fn default_deviation() -> f64 {
    50.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorFile {
    stiffness_nm_per_rad: f64,
    damping_nms_per_rad: f64,
    max_torque_nm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingerFile {
    name: String,
    #[serde(deserialize_with = "crate::strict::array")]
    base_mm: [f64; 2],
    base_angle_deg: f64,
    links_mm: Vec<f64>,
    #[serde(deserialize_with = "crate::strict::vec_of_arrays")]
    limits_deg: Vec<[f64; 2]>,
}

/// Position servo of one joint: τ = k (θ* − θ) − c θ̇, clamped to ±τ_max.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MotorModel {
    /// Stiffness k in N·m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Damping c in N·m·s/rad.
    pub damping_nms_per_rad: f64,
    /// Torque limit τ_max in N·m.
    pub max_torque_nm: f64,
}

/// One link of a finger and the joint at its proximal end.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LinkModel {
    /// Joint-to-joint length in metres.
    pub length_m: f64,
    /// Mass in kilograms.
    pub mass_kg: f64,
    /// Lower and upper limit of the proximal joint, radians.
    pub limits_rad: [f64; 2],
}

/// A planar serial finger.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FingerModel {
    /// Name, for reports (f1, f2, f3).
    pub name: String,
    /// Position of the first joint in the palm frame, metres.
    pub base_in_palm: Point2<f64>,
    /// Direction of the first link at zero joint angle, in the palm frame, radians.
    pub base_angle_rad: f64,
    /// Links from proximal to distal; the fingertip disk is centred at the end of the last.
    pub links: Vec<LinkModel>,
}

impl FingerModel {
    /// Sum of link lengths: the largest base-to-fingertip-centre distance.
    pub fn reach_m(&self) -> f64 {
        self.links.iter().map(|l| l.length_m).sum()
    }

    /// Number of joints (one per link).
    pub fn joint_count(&self) -> usize {
        self.links.len()
    }
}

/// A validated hand asset.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HandModel {
    /// Name, for reports.
    pub name: String,
    /// The asset file.
    pub path: PathBuf,
    /// Fingertip disk radius f_r, metres.
    pub fingertip_radius_m: f64,
    /// How the chains are simulated.
    pub joint_model: JointModel,
    /// Mass of the fingertip body in kilograms (added to the last link).
    pub fingertip_mass_kg: f64,
    /// How far the last link may tilt away from the approach direction, radians.
    pub max_approach_deviation_rad: f64,
    /// Joint servo parameters (the same for every joint).
    pub motor: MotorModel,
    /// Exactly three fingers, f1..f3.
    pub fingers: Vec<FingerModel>,
    /// The fingertip tactile pads (the same on every finger).
    pub tactile: TactileModel,
}

pub use crate::FINGER_COUNT;

/// The most joints a finger may have (joint vectors are fixed-size arrays, so the
/// control loop does not allocate).
pub const MAX_JOINTS: usize = 4;

impl HandModel {
    /// Loads and validates a hand asset file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = error::read_file(path)?;
        Self::parse(path, &text)
    }

    /// Parses a hand asset from text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ModelError> {
        let f: HandAssetFile = error::parse_toml(path, text)?;
        let c = Check::new(path, "");
        // Ranges of a hand of fingers: millimetre fingertips, links of grams per metre
        // to a few kilograms, servos of N·m.
        let fingertip_radius_m = c.range(
            "fingertip_radius_mm",
            f.fingertip_radius_mm,
            0.5,
            50.0,
            "mm",
        )? * 1e-3;
        let link_mass = c.range(
            "link_mass_kg_per_m",
            f.link_mass_kg_per_m,
            1e-3,
            100.0,
            "kg/m",
        )?;
        let fingertip_mass_kg =
            c.range("fingertip_mass_kg", f.fingertip_mass_kg, 1e-4, 10.0, "kg")?;
        let dev = c.range(
            "max_approach_deviation_deg",
            f.max_approach_deviation_deg,
            0.0,
            90.0,
            "deg",
        )?;
        let m = Check::new(path, "motor");
        let motor = MotorModel {
            stiffness_nm_per_rad: m.range(
                "stiffness_nm_per_rad",
                f.motor.stiffness_nm_per_rad,
                1e-3,
                1e4,
                "N·m/rad",
            )?,
            damping_nms_per_rad: m.range(
                "damping_nms_per_rad",
                f.motor.damping_nms_per_rad,
                0.0,
                1e3,
                "N·m·s/rad",
            )?,
            max_torque_nm: m.range("max_torque_nm", f.motor.max_torque_nm, 1e-3, 1e3, "N·m")?,
        };
        if f.fingers.len() != FINGER_COUNT {
            return Err(c.err(
                "fingers",
                format!(
                    "the hand needs exactly {FINGER_COUNT} fingers ([[fingers]] tables), found {}",
                    f.fingers.len()
                ),
            ));
        }
        let mut fingers = Vec::with_capacity(FINGER_COUNT);
        for (i, ff) in f.fingers.iter().enumerate() {
            let fc = Check::new(path, &format!("fingers[{i}]"));
            let base = fc.pair("base_mm", ff.base_mm, -500.0, 500.0, "mm")?;
            let base_angle = fc.range("base_angle_deg", ff.base_angle_deg, -360.0, 360.0, "deg")?;
            if !(2..=MAX_JOINTS).contains(&ff.links_mm.len()) {
                return Err(fc.err(
                    "links_mm",
                    format!(
                        "a finger needs 2 to {MAX_JOINTS} links (revolute joints), found {}",
                        ff.links_mm.len()
                    ),
                ));
            }
            if ff.limits_deg.len() != ff.links_mm.len() {
                return Err(fc.err(
                    "limits_deg",
                    format!(
                        "needs one [lower, upper] pair per link: {} links, {} pairs",
                        ff.links_mm.len(),
                        ff.limits_deg.len()
                    ),
                ));
            }
            let mut links = Vec::with_capacity(ff.links_mm.len());
            for (j, (&len, lim)) in ff.links_mm.iter().zip(&ff.limits_deg).enumerate() {
                let len = fc.range(&format!("links_mm[{j}]"), len, 1.0, 500.0, "mm")? * 1e-3;
                let key = format!("limits_deg[{j}]");
                let lim = fc.pair(&key, *lim, -180.0, 180.0, "deg")?;
                if !(lim[0] < lim[1] && lim[0] >= -180.0 && lim[1] <= 180.0) {
                    return Err(fc.err(
                        &key,
                        format!("needs lower < upper within [-180, 180] degrees, got {lim:?}"),
                    ));
                }
                links.push(LinkModel {
                    length_m: len,
                    mass_kg: link_mass * len,
                    limits_rad: [lim[0].to_radians(), lim[1].to_radians()],
                });
            }
            if ff.name.trim().is_empty() {
                return Err(fc.err("name", "must not be empty"));
            }
            fingers.push(FingerModel {
                name: ff.name.clone(),
                base_in_palm: Point2::new(base[0] * 1e-3, base[1] * 1e-3),
                base_angle_rad: base_angle.to_radians(),
                links,
            });
        }
        // Two fingers on one base would fold their fingertips into each other.
        for i in 0..fingers.len() {
            for j in 0..i {
                let d = (fingers[i].base_in_palm - fingers[j].base_in_palm).norm();
                if d < 2.0 * fingertip_radius_m {
                    return Err(Check::new(path, &format!("fingers[{i}]")).err(
                        "base_mm",
                        format!(
                            "lies {:.2} mm from fingers[{j}]'s base; finger bases must be at \
                             least two fingertip radii ({:.1} mm) apart",
                            d * 1e3,
                            2.0 * fingertip_radius_m * 1e3
                        ),
                    ));
                }
            }
        }
        let tactile = tactile_model(path, &f.tactile)?;
        Ok(Self {
            tactile,
            name: f.name,
            path: path.to_path_buf(),
            fingertip_radius_m,
            joint_model: f.joint_model,
            fingertip_mass_kg,
            max_approach_deviation_rad: dev.to_radians(),
            motor,
            fingers,
        })
    }
}
