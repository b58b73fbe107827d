//! Grip forces: the least squeeze that holds a disturbance (for the hold test).
//!
//! Unknowns are each contact's normal force f_n and tangential force f_t
//! (along the normal rotated +90°). The contact forces must cancel the
//! disturbance wrench (force and torque about the centre of mass), stay in the
//! friction cones |f_t| ≤ μ f_n (in the plane the Coulomb cone is exactly these
//! two linear inequalities, so the LP/QP is not an approximation of an SOCP),
//! and press with at least a minimum normal force. The objective is Σ f_n (an
//! LP) or Σ f_n² (a QP, which spreads the squeeze evenly). Solved by clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::contact::{Contact, cross2};
use super::serde_util::ser_vectors3;

/// A planar wrench on the object: force (N) and torque about the centre of mass (N·m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Wrench2 {
    /// Force x, newtons.
    pub force_x_n: f64,
    /// Force y, newtons.
    pub force_y_n: f64,
    /// Torque about the centre of mass, newton-metres (counter-clockwise positive).
    pub torque_nm: f64,
}

/// What the grip-force program minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GripObjective {
    /// Σ f_n (linear program).
    #[default]
    SumNormal,
    /// Σ f_n² (quadratic program).
    SumSquaredNormal,
}

/// The contact forces found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GripForces {
    /// Normal force at each contact, newtons (≥ the requested minimum).
    pub normal_n: [f64; 3],
    /// Tangential force at each contact along the normal rotated +90°, newtons.
    pub tangential_n: [f64; 3],
    /// Each contact's force on the object, object frame, newtons.
    #[serde(serialize_with = "ser_vectors3")]
    pub force_n: [Vector2<f64>; 3],
    /// Σ f_n, newtons.
    pub total_normal_n: f64,
}

/// Why no grip forces were found.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GripError {
    /// An input is non-finite or out of range; names it.
    #[error("grip forces: invalid {what}")]
    InvalidInput {
        /// Which input.
        what: &'static str,
    },
    /// No forces inside the friction cones (with the minimum squeeze) balance
    /// the disturbance: the grasp cannot hold it.
    #[error("no contact forces inside the friction cones balance the disturbance")]
    Infeasible,
    /// The solver failed.
    #[error("clarabel failed: {0}")]
    Solver(String),
}

/// The smallest grip forces that hold `disturbance` (a wrench the world applies
/// to the object). `alpha_rad` is the friction half-angle; `min_normal_n` the
/// least normal force per contact (so the fingers keep touching).
pub fn grip_forces(
    contacts: &[Contact; 3],
    com: Point2<f64>,
    alpha_rad: f64,
    disturbance: Wrench2,
    min_normal_n: f64,
    objective: GripObjective,
) -> Result<GripForces, GripError> {
    if !(alpha_rad > 0.0 && alpha_rad < std::f64::consts::FRAC_PI_2) {
        return Err(GripError::InvalidInput {
            what: "friction half-angle (need 0 < α < π/2)",
        });
    }
    if !(min_normal_n.is_finite() && min_normal_n >= 0.0) {
        return Err(GripError::InvalidInput {
            what: "minimum normal force (need finite ≥ 0)",
        });
    }
    if ![
        disturbance.force_x_n,
        disturbance.force_y_n,
        disturbance.torque_nm,
        com.x,
        com.y,
    ]
    .iter()
    .all(|v| v.is_finite())
    {
        return Err(GripError::InvalidInput {
            what: "disturbance or centre of mass (non-finite)",
        });
    }
    for c in contacts {
        let ok = c.point.x.is_finite()
            && c.point.y.is_finite()
            && (c.inward_normal.norm() - 1.0).abs() < 1e-6;
        if !ok {
            return Err(GripError::InvalidInput {
                what: "contact (non-finite point or non-unit normal)",
            });
        }
    }
    let mu = alpha_rad.tan();
    let mut rows = Triplets::with_equilibrium(contacts, com);
    for i in 0..3 {
        let (cn, ct) = (2 * i, 2 * i + 1);
        // −f_n ≤ −f_min;  f_t − μ f_n ≤ 0;  −f_t − μ f_n ≤ 0.
        let base = 3 + 3 * i;
        rows.push(base, cn, -1.0);
        rows.push(base + 1, cn, -mu);
        rows.push(base + 1, ct, 1.0);
        rows.push(base + 2, cn, -mu);
        rows.push(base + 2, ct, -1.0);
    }
    let mut b = vec![0.0; 12];
    b[0] = -disturbance.force_x_n;
    b[1] = -disturbance.force_y_n;
    b[2] = -disturbance.torque_nm / rows.lever;
    for i in 0..3 {
        b[3 + 3 * i] = -min_normal_n;
    }
    let (p, q) = match objective {
        GripObjective::SumNormal => (CscMatrix::zeros((6, 6)), vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
        GripObjective::SumSquaredNormal => (
            // ½ xᵀPx with P = 2 on the normal forces gives Σ f_n².
            CscMatrix::new_from_triplets(6, 6, vec![0, 2, 4], vec![0, 2, 4], vec![2.0; 3]),
            vec![0.0; 6],
        ),
    };
    let t = rows.tangents;
    let x = solve(&p, &q, &rows.into_matrix(12, 6), &b, NonnegativeConeT(9))?;
    let normal_n = [x[0], x[2], x[4]];
    let tangential_n = [x[1], x[3], x[5]];
    let force_n =
        [0, 1, 2].map(|i| contacts[i].inward_normal * normal_n[i] + t[i] * tangential_n[i]);
    Ok(GripForces {
        normal_n,
        tangential_n,
        force_n,
        total_normal_n: normal_n.iter().sum(),
    })
}

/// The most even internal squeeze of a grasp: normal forces (largest = 1) and tangential
/// forces that cancel each other (no external wrench), inside friction cones of
/// half-angle `alpha_rad`, with the smallest normal force as large as it can be.
///
/// A squeeze found by minimising force alone may leave one fingertip at almost nothing
/// (the other two pinch), and a disturbance toward that finger then slides the object
/// out; raising the weakest finger's share is what keeps all three in the grasp.
/// `alpha_rad` is the friction the squeeze may lean on (less than the real friction, so
/// that the disturbances find the rest). A small penalty on the tangential forces picks
/// the least-friction squeeze among equally even ones (and makes the answer unique).
/// Returns the normal forces, or [`GripError::Infeasible`] when no internal force with
/// every finger pushing exists within the cones.
pub fn even_squeeze(
    contacts: &[Contact; 3],
    com: Point2<f64>,
    alpha_rad: f64,
) -> Result<[f64; 3], GripError> {
    if !(0.0..std::f64::consts::FRAC_PI_2).contains(&alpha_rad) {
        return Err(GripError::InvalidInput {
            what: "friction half-angle (need 0 ≤ α < π/2)",
        });
    }
    let mu = alpha_rad.tan();
    // x = [f_n1, f_t1, f_n2, f_t2, f_n3, f_t3, s]; minimise −s + ε Σ f_t².
    let mut rows = Triplets::with_equilibrium(contacts, com);
    let mut b = vec![0.0; 15];
    for i in 0..3 {
        let (cn, ct) = (2 * i, 2 * i + 1);
        // s − f_n ≤ 0;  f_n ≤ 1;  ±f_t − μ f_n ≤ 0.
        let base = 3 + 4 * i;
        rows.push(base, 6, 1.0);
        rows.push(base, cn, -1.0);
        rows.push(base + 1, cn, 1.0);
        b[base + 1] = 1.0;
        rows.push(base + 2, cn, -mu);
        rows.push(base + 2, ct, 1.0);
        rows.push(base + 3, cn, -mu);
        rows.push(base + 3, ct, -1.0);
    }
    let penalty = 1e-3;
    let p = CscMatrix::new_from_triplets(7, 7, vec![1, 3, 5], vec![1, 3, 5], vec![penalty; 3]);
    let q = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    let x = solve(&p, &q, &rows.into_matrix(15, 7), &b, NonnegativeConeT(12))?;
    // s ≤ 0 means no squeeze with every finger pushing exists (the zero force is the
    // only internal force inside the cones).
    if x[6].is_nan() || x[6] <= 1e-6 {
        return Err(GripError::Infeasible);
    }
    let normal = [x[0], x[2], x[4]];
    let max = normal.iter().copied().fold(f64::MIN, f64::max);
    Ok(normal.map(|f| f / max))
}

/// The sparse constraint matrix of a grip program, built from triplets, with its first
/// three rows the equilibrium of the contact forces: Σ f_i (x, y) and Σ r_i × f_i, the
/// torque row divided by the lever scale so all rows are O(1). Unknowns 2i and 2i + 1
/// are contact i's normal and tangential force.
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
    /// The largest lever arm about the centre of mass (the torque rows' scale), metres.
    lever: f64,
    /// Each contact's tangent: the inward normal rotated +90°.
    tangents: [Vector2<f64>; 3],
}

impl Triplets {
    fn with_equilibrium(contacts: &[Contact; 3], com: Point2<f64>) -> Self {
        let r: [Vector2<f64>; 3] = contacts.map(|c| c.point - com);
        let lever = r
            .iter()
            .map(nalgebra::Matrix::norm)
            .fold(0.0, f64::max)
            .max(1e-9);
        let tangents = contacts.map(|c| Vector2::new(-c.inward_normal.y, c.inward_normal.x));
        let mut m = Self {
            rows: Vec::with_capacity(32),
            cols: Vec::with_capacity(32),
            values: Vec::with_capacity(32),
            lever,
            tangents,
        };
        for i in 0..3 {
            let (n, t) = (contacts[i].inward_normal, tangents[i]);
            let (cn, ct) = (2 * i, 2 * i + 1);
            m.push(0, cn, n.x);
            m.push(0, ct, t.x);
            m.push(1, cn, n.y);
            m.push(1, ct, t.y);
            m.push(2, cn, cross2(r[i], n) / lever);
            m.push(2, ct, cross2(r[i], t) / lever);
        }
        m
    }

    fn push(&mut self, row: usize, col: usize, value: f64) {
        if value != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.values.push(value);
        }
    }

    fn into_matrix(self, rows: usize, cols: usize) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(rows, cols, self.rows, self.cols, self.values)
    }
}

/// Solves min ½xᵀPx + qᵀx subject to the three equilibrium equalities and `inequalities`
/// (Ax + s = b, s in the cones) with clarabel; the solution, or why there is none.
fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    inequalities: clarabel::solver::SupportedConeT<f64>,
) -> Result<Vec<f64>, GripError> {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| GripError::Solver(e.to_string()))?;
    let cones = [ZeroConeT(3), inequalities];
    let mut solver = DefaultSolver::new(p, q, a, b, &cones, settings)
        .map_err(|e| GripError::Solver(format!("{e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(GripError::Infeasible)
        }
        s => Err(GripError::Solver(format!("{s:?}"))),
    }
}
