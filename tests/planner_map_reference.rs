//! The fast grasp map against the planner's first implementation
//! ([`plan_polygon_reference`], every triple on its own): the whole map must be the same bit
//! for bit (compared as serde_json text, which prints every float in its shortest
//! round-trip form, so equal text means equal bits), and the hand must be asked the
//! same questions in the same order.
//!
//! Inputs cover what the fast path treats specially: convex, star-shaped and
//! axis-aligned polygons (exact zeros, parallel edges, collinear contacts, several
//! regions with one normal angle), every contact sampling up to six per region, both
//! finger orders, shared regions on and off, small and odd windows and friction
//! angles, hands that refuse some assignments or approaches, and the robust re-ranking
//! (with and without a load to resist). Vertex regions: disks seen as n-gons with sides
//! shorter than a fingertip, rounded rectangles (gentle vertices between long edges),
//! many-sided convex and star polygons, each with the default vertex limit, none (0°)
//! and random limits.

use std::cell::RefCell;

use grasplab::geometry::Polygon;
use grasplab::planner::testkit::{
    random_convex_polygon, random_star_polygon, regular_polygon, star_polygon_with_regions,
};
use grasplab::planner::{
    AcceptanceBounds, AlwaysFeasible, AmongEquals, Bound, Contact, ContactSampling, FingerOrder,
    GraspFeasibility, GraspMap, HoldRequirement, PlannerParams, RejectReason, RobustParams,
    plan_polygon, plan_polygon_reference,
};
use grasplab::rng::SplitMix64;
use nalgebra::{Point2, Vector2};
use proptest::prelude::*;

/// A hand that refuses assignments and approaches by a fixed rule of the contacts'
/// bits (so some rotations of a triple pass and others do not) and logs every question.
struct LoggingHand {
    /// Refuse one question in `modulus` (0: accept all).
    modulus: u64,
    log: RefCell<Vec<[Contact; 3]>>,
    approaches: RefCell<Vec<(usize, Contact, Vector2<f64>)>>,
}

impl LoggingHand {
    fn new(modulus: u64) -> Self {
        Self {
            modulus,
            log: RefCell::new(Vec::new()),
            approaches: RefCell::new(Vec::new()),
        }
    }
}

impl GraspFeasibility for LoggingHand {
    fn check(&self, contacts: &[Contact; 3]) -> Result<(), RejectReason> {
        self.log.borrow_mut().push(*contacts);
        if self.modulus == 0 {
            return Ok(());
        }
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for c in contacts {
            for v in [c.point.x, c.point.y] {
                h = (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        match (h >> 17) % self.modulus {
            0 => Err(RejectReason::Unreachable),
            1 => Err(RejectReason::Collision),
            2 if self.modulus > 6 => Err(RejectReason::NotForceClosure),
            3 if self.modulus > 6 => Err(RejectReason::RegionTooShort),
            _ => Ok(()),
        }
    }

    fn approach_feasible(&self, finger: usize, contact: &Contact, offset_m: Vector2<f64>) -> bool {
        self.approaches
            .borrow_mut()
            .push((finger, *contact, offset_m));
        // Refuse offsets in one direction on some contacts, so p_success and p_feasible
        // differ from the share of force closure.
        self.modulus == 0
            || !(contact.point.x.to_bits() >> 20).is_multiple_of(self.modulus)
            || offset_m.x < 0.0
    }
}

fn json(map: &GraspMap) -> String {
    serde_json::to_string(map).expect("a grasp map serialises")
}

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

/// Axis-aligned and symmetric shapes: exact zeros, parallel edges, collinear contacts.
fn special_polygon(kind: usize, s: f64) -> Polygon {
    let v = match kind {
        0 => vec![p(0.0, 0.0), p(2.0 * s, 0.0), p(2.0 * s, s), p(0.0, s)],
        // L shape: two pairs of edges with one normal each.
        1 => vec![
            p(0.0, 0.0),
            p(2.0 * s, 0.0),
            p(2.0 * s, s),
            p(s, s),
            p(s, 2.0 * s),
            p(0.0, 2.0 * s),
        ],
        // T shape.
        2 => vec![
            p(0.0, 0.0),
            p(3.0 * s, 0.0),
            p(3.0 * s, s),
            p(2.0 * s, s),
            p(2.0 * s, 3.0 * s),
            p(s, 3.0 * s),
            p(s, s),
            p(0.0, s),
        ],
        // A comb: many regions sharing three normal angles.
        3 => {
            let mut v = vec![p(0.0, 0.0), p(5.0 * s, 0.0)];
            for k in (0..5).rev() {
                let x = k as f64 * s;
                v.push(p(x + s, 2.0 * s));
                v.push(p(x + 0.5 * s, 2.0 * s));
                v.push(p(x + 0.5 * s, s));
                v.push(p(x, s));
            }
            v
        }
        // A centred square (com at the origin, contacts on the axes).
        _ => vec![p(-s, -s), p(s, -s), p(s, s), p(-s, s)],
    };
    Polygon::new(v).expect("a simple polygon")
}

/// A rectangle `w` × `h` whose corners are quarter circles of radius `r` drawn with
/// `m` segments each: gentle vertices between short segments next to long edges.
fn rounded_rectangle(w: f64, h: f64, r: f64, m: usize) -> Polygon {
    let mut v = Vec::new();
    let centres = [
        p(w / 2.0 - r, -h / 2.0 + r),
        p(w / 2.0 - r, h / 2.0 - r),
        p(-w / 2.0 + r, h / 2.0 - r),
        p(-w / 2.0 + r, -h / 2.0 + r),
    ];
    for (q, c) in centres.iter().enumerate() {
        for j in 0..=m {
            let t = std::f64::consts::FRAC_PI_2 * (q as f64 - 1.0 + j as f64 / m as f64);
            v.push(p(c.x + r * t.cos(), c.y + r * t.sin()));
        }
    }
    Polygon::new(v).expect("a rounded rectangle is simple")
}

#[derive(Debug, Clone)]
struct Case {
    seed: u64,
    shape: usize,
    vertices: usize,
    per_region: usize,
    midpoint: bool,
    shared: bool,
    all_permutations: bool,
    friction_deg: f64,
    window_rho: f64,
    sample: usize,
    hand_modulus: u64,
    robust: bool,
    com_shift: (f64, f64),
    bounded: bool,
    vertex_turn_deg: f64,
    load: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (
            any::<u64>(),
            0usize..10,
            3usize..14,
            1usize..=6,
            any::<bool>(),
            any::<bool>(),
            any::<bool>(),
        ),
        (
            prop_oneof![Just(17.0), Just(30.0), 0.5..80.0f64],
            prop_oneof![Just(2.0), 0.05..5.0f64],
            prop_oneof![Just(0usize), Just(1), Just(3), Just(64)],
            prop_oneof![Just(0u64), Just(3), Just(5), Just(9)],
            any::<bool>(),
            prop_oneof![Just((0.0, 0.0)), (-0.3..0.3f64, -0.3..0.3f64)],
            any::<bool>(),
        ),
        (
            prop_oneof![
                Just(PlannerParams::default().vertex_max_turn_deg),
                Just(0.0),
                0.0..89.9f64,
                Just(89.9)
            ],
            any::<bool>(),
        ),
    )
        .prop_map(
            |(
                (seed, shape, vertices, per_region, midpoint, shared, all_permutations),
                (friction_deg, window_rho, sample, hand_modulus, robust, com_shift, bounded),
                (vertex_turn_deg, load),
            )| Case {
                seed,
                shape,
                vertices,
                per_region,
                midpoint,
                shared,
                all_permutations,
                friction_deg,
                window_rho,
                sample,
                hand_modulus,
                robust,
                com_shift,
                bounded,
                vertex_turn_deg,
                load,
            },
        )
}

fn polygon_of(c: &Case, rng: &mut SplitMix64) -> Polygon {
    match c.shape {
        0 => random_convex_polygon(rng, c.vertices, 0.05),
        1 => random_star_polygon(rng, c.vertices.max(4), 0.05, 0.3),
        2 => regular_polygon(c.vertices, 0.04),
        3 => star_polygon_with_regions(rng, c.vertices.max(4), 0.004),
        // Vertex regions: a disk of 36 to 60 mm as a 12- to 25-gon (sides of 4.5 to
        // 15.5 mm about a 10 mm fingertip).
        5 => regular_polygon(
            c.vertices + 9 + c.seed as usize % 4,
            rng.uniform(0.018, 0.03),
        ),
        6 => rounded_rectangle(
            rng.uniform(0.03, 0.08),
            rng.uniform(0.03, 0.08),
            rng.uniform(0.006, 0.014),
            1 + c.vertices % 5,
        ),
        7 => {
            let r = rng.uniform(0.02, 0.05);
            random_convex_polygon(rng, c.vertices + 8, r)
        }
        8 => {
            let r = rng.uniform(0.02, 0.05);
            random_star_polygon(rng, c.vertices + 8, r, 0.15)
        }
        _ => special_polygon(c.vertices % 5, 0.02),
    }
}

fn params_of(c: &Case) -> PlannerParams {
    let base = PlannerParams::default();
    PlannerParams {
        fingertip_radius_m: match c.shape {
            3 => 0.004,
            5..=8 => 0.005,
            _ => 0.003,
        },
        friction_half_angle_deg: c.friction_deg,
        contact_sampling: if c.midpoint {
            ContactSampling::Midpoint
        } else {
            ContactSampling::Points {
                per_region: c.per_region,
            }
        },
        vertex_max_turn_deg: c.vertex_turn_deg,
        allow_shared_region: c.shared,
        finger_order: if c.all_permutations {
            FingerOrder::AllPermutations
        } else {
            FingerOrder::CcwRotations
        },
        focus_window_rho: c.window_rho,
        acceptance: if c.bounded {
            AcceptanceBounds {
                focus_radius_m: Bound {
                    min: Some(1e-3),
                    max: None,
                },
                focus_offset_m: Bound {
                    min: None,
                    max: Some(0.02),
                },
                epsilon: Bound {
                    min: Some(0.05),
                    max: None,
                },
            }
        } else {
            AcceptanceBounds::default()
        },
        rejected_sample_per_reason: c.sample,
        sample_seed: c.seed ^ 0x5eed,
        robust: if c.robust {
            RobustParams {
                samples: 6,
                sigma_m: Some(0.002),
                candidates: 12,
                hand_checked: 3,
                // A load some samples' ε cover and others do not.
                requirement: c.load.then_some(HoldRequirement {
                    force_n: 1.0,
                    torque_nm: 0.01,
                    total_normal_n: 6.0,
                }),
                among_equals: if c.seed.is_multiple_of(2) {
                    AmongEquals::SeedScore
                } else {
                    AmongEquals::ExpectedEpsilon
                },
                ..RobustParams::default()
            }
        } else {
            RobustParams {
                samples: 0,
                ..RobustParams::default()
            }
        },
        ..base
    }
}

/// Plans with both implementations and asserts the same map and the same questions.
fn assert_same(poly: &Polygon, com: Point2<f64>, params: &PlannerParams, hand_modulus: u64) {
    let (new_hand, ref_hand) = (
        LoggingHand::new(hand_modulus),
        LoggingHand::new(hand_modulus),
    );
    let new = plan_polygon(poly, com, params, &new_hand);
    let reference = plan_polygon_reference(poly, com, params, &ref_hand);
    match (new, reference) {
        (Ok(new), Ok(reference)) => {
            assert_eq!(json(&new), json(&reference), "maps differ");
            assert_eq!(new, reference);
        }
        (new, reference) => assert_eq!(new.err(), reference.err()),
    }
    assert!(
        *new_hand.log.borrow() == *ref_hand.log.borrow(),
        "the hand was asked different questions"
    );
    assert!(
        *new_hand.approaches.borrow() == *ref_hand.approaches.borrow(),
        "the hand was asked different approaches"
    );
}

/// Cases of the property below: 384, or `MAP_REFERENCE_CASES` for a longer run.
fn cases() -> u32 {
    std::env::var("MAP_REFERENCE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(384)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn the_map_is_the_reference_map_bit_for_bit(c in case()) {
        let mut rng = SplitMix64::new(c.seed);
        let poly = polygon_of(&c, &mut rng);
        let size = poly.radius_about_centroid_m();
        let com = poly.centroid() + Vector2::new(c.com_shift.0, c.com_shift.1) * size;
        assert_same(&poly, com, &params_of(&c), c.hand_modulus);
    }
}

/// The bench's polygons (midpoint contacts, the seed's parameters) at 10 and 50
/// regions, and 30 regions with the default five contacts per region.
#[test]
fn the_bench_maps_are_the_reference_maps() {
    for (n, per_region) in [(10usize, 1usize), (50, 1), (30, 5)] {
        let poly = star_polygon_with_regions(&mut SplitMix64::new(n as u64), n, 0.005);
        let params = PlannerParams {
            fingertip_radius_m: 0.005,
            contact_sampling: ContactSampling::Points { per_region },
            ..PlannerParams::seed_paper()
        };
        assert_same(&poly, poly.centroid(), &params, 0);
        assert_same(&poly, poly.centroid(), &params, 5);
    }
}

/// Vertex regions with the default parameters (five contacts per segment, robust
/// ranking on), the vertex limit at its default and at 0, robust ranking on and off:
/// a 48 mm disk as a 16-gon (vertex regions only), rounded rectangles, a many-sided
/// random convex polygon.
#[test]
fn vertex_region_maps_are_the_reference_maps() {
    let mut rng = SplitMix64::new(16);
    let shapes = [
        regular_polygon(16, 0.024),
        regular_polygon(24, 0.03),
        rounded_rectangle(0.06, 0.04, 0.01, 3),
        rounded_rectangle(0.05, 0.05, 0.012, 6),
        random_convex_polygon(&mut rng, 20, 0.035),
    ];
    let default_turn = PlannerParams::default().vertex_max_turn_deg;
    let mut vertex_regions = 0;
    for poly in &shapes {
        for turn in [default_turn, 0.0] {
            for robust in [true, false] {
                let params = PlannerParams {
                    vertex_max_turn_deg: turn,
                    robust: RobustParams {
                        samples: if robust { 16 } else { 0 },
                        sigma_m: Some(0.002),
                        requirement: Some(HoldRequirement {
                            force_n: 1.0,
                            torque_nm: 0.01,
                            total_normal_n: 6.0,
                        }),
                        ..RobustParams::default()
                    },
                    ..PlannerParams::default()
                };
                let com = poly.centroid();
                let map = plan_polygon(poly, com, &params, &AlwaysFeasible).unwrap();
                vertex_regions += map.regions.iter().filter(|r| r.vertex.is_some()).count();
                for modulus in [0, 5] {
                    assert_same(poly, com, &params, modulus);
                }
            }
        }
    }
    assert!(vertex_regions > 0, "the shapes have vertex regions");
}

/// Errors are the reference's too.
#[test]
fn refusals_are_the_references() {
    let poly = regular_polygon(5, 0.04);
    let bad = PlannerParams {
        friction_half_angle_deg: 95.0,
        ..PlannerParams::default()
    };
    assert_same(&poly, poly.centroid(), &bad, 0);
    assert_same(
        &poly,
        Point2::new(f64::NAN, 0.0),
        &PlannerParams::default(),
        0,
    );
    let m = plan_polygon(
        &poly,
        poly.centroid(),
        &PlannerParams::default(),
        &AlwaysFeasible,
    );
    assert!(m.is_ok());
}
