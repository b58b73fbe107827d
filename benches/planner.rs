//! Planner speed: force-closure tests per triple, and the full grasp map for
//! polygons with 10, 50 and 200 grasp regions (targets: 50 regions < 20 ms, 200
//! regions <= 50 ms).
//!
//! Before criterion's own runs, `main` prints medians measured with plain
//! timers, each with the ratio to a baseline timed in the same run:
//! - per triple: the analytic tests against an interior-point LP (clarabel)
//!   deciding the same thing (a strictly positive null vector of the wrench
//!   matrix: W λ = 0, λ ≥ 1), and the wrench test against its first
//!   implementation (`wrench_test_reference`, a copy kept here: same answer on
//!   every triple, checked below; target <= 60 ns per triple, issue 14);
//! - per map: against the targets (50 regions < 20 ms, 200 regions <= 50 ms),
//!   against the planner's first implementation (`plan_polygon_reference`, kept
//!   in the library: the same map, checked here, from every triple tested on its
//!   own), and against the naive enumeration (every ordered finger assignment of
//!   every triple put through the wrench test, no prefilter);
//! - per approach path of the default hand: the certified check against the walk
//!   every 0.5 mm it replaces where it can (the same answers, checked).

use std::hint::black_box;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use criterion::{BenchmarkId, Criterion, Throughput};
use grasplab::geometry::Polygon;
use grasplab::planner::testkit::{
    random_boundary_contact, random_convex_polygon, random_star_polygon, star_polygon_with_regions,
};
use grasplab::planner::*;
use grasplab::rng::SplitMix64;

const FINGERTIP_M: f64 = 0.005;
const WRENCH_TARGET_NS: f64 = 60.0;

/// `force_closure_wrench` as first implemented (the 15 pair planes in
/// lexicographic order, scalar): the baseline of the per-triple figure.
fn wrench_test_reference(c: &[PreparedContact; 3]) -> bool {
    let w = [
        c[0].wrench_cw,
        c[0].wrench_ccw,
        c[1].wrench_cw,
        c[1].wrench_ccw,
        c[2].wrench_cw,
        c[2].wrench_ccw,
    ];
    let mut spans_a_plane = false;
    for a in 0..6 {
        for b in (a + 1)..6 {
            let n = w[a].cross(&w[b]);
            let nn = n.norm_squared();
            if nn <= 1e-24 {
                continue;
            }
            spans_a_plane = true;
            let tol = 1e-12 * nn.sqrt();
            let mut pos = false;
            let mut neg = false;
            for (k, wk) in w.iter().enumerate() {
                if k == a || k == b {
                    continue;
                }
                let s = n.dot(wk);
                pos |= s > tol;
                neg |= s < -tol;
            }
            if !(pos && neg) {
                return false;
            }
        }
    }
    spans_a_plane
}

fn triple_pool(n: usize) -> Vec<[PreparedContact; 3]> {
    let mut rng = SplitMix64::new(1);
    (0..n)
        .map(|_| {
            let nv = rng.below(9);
            let poly = if rng.below(2) == 0 {
                random_convex_polygon(&mut rng, 3 + nv, 0.05)
            } else {
                random_star_polygon(&mut rng, 4 + nv, 0.05, 0.3)
            };
            let (com, rho) = (poly.centroid(), poly.radius_about_centroid_m());
            let alpha = rng.uniform(5.0, 40.0).to_radians();
            [0, 1, 2].map(|_| {
                let c = random_boundary_contact(&mut rng, &poly, 1e-3).1;
                PreparedContact::with_alpha(&c, com, rho, alpha)
            })
        })
        .collect()
}

/// Force closure by LP: ∃ λ ≥ 1 with W λ = 0 (W the 3×6 primitive wrenches).
fn lp_force_closure(t: &[PreparedContact; 3]) -> bool {
    let w = [
        t[0].wrench_cw,
        t[0].wrench_ccw,
        t[1].wrench_cw,
        t[1].wrench_ccw,
        t[2].wrench_cw,
        t[2].wrench_ccw,
    ];
    let (mut r, mut c, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for (k, wk) in w.iter().enumerate() {
        for row in 0..3 {
            r.push(row);
            c.push(k);
            v.push(wk[row]);
        }
        r.push(3 + k);
        c.push(k);
        v.push(-1.0);
    }
    let a = CscMatrix::new_from_triplets(9, 6, r, c, v);
    let mut b = vec![0.0; 9];
    for bk in b.iter_mut().skip(3) {
        *bk = -1.0;
    }
    let p = CscMatrix::zeros((6, 6));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(
        &p,
        &[0.0; 6],
        &a,
        &b,
        &[ZeroConeT(3), NonnegativeConeT(6)],
        settings,
    )
    .unwrap();
    s.solve();
    matches!(
        s.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    )
}

fn median_s(mut f: impl FnMut(), reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn polygon_with(n: usize) -> Polygon {
    star_polygon_with_regions(&mut SplitMix64::new(n as u64), n, FINGERTIP_M)
}

fn naive_ordered_wrench_tests(map_input: &Polygon) -> usize {
    let com = map_input.centroid();
    let rho = map_input.radius_about_centroid_m();
    let alpha = 17f64.to_radians();
    let pts: Vec<PreparedContact> = map_input
        .edges()
        .map(|e| {
            PreparedContact::with_alpha(
                &Contact::new(e.point_at(0.5), e.inward_normal),
                com,
                rho,
                alpha,
            )
        })
        .collect();
    let n = pts.len();
    let mut fc = 0;
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                if a != b && b != c && a != c {
                    fc += force_closure_wrench(&[pts[a], pts[b], pts[c]]) as usize;
                }
            }
        }
    }
    fc
}

/// The approach-path check of the default scene's hand: 4096 approach lines (12 mm in
/// front of the contact to 12 mm past it, as the planner checks them) to random points of
/// the fingers' workspace along random directions, certified ([`FingerChain::straight_path`])
/// against always walked (`straight_path_walked`, the reference: the same answers, checked
/// here), in alternating rounds; median per path.
fn print_approach_paths() {
    use grasplab::hand::{FingerChain, PATH_CHECK_STEP_M};
    use nalgebra::{Point2, Vector2};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let model = grasplab::model::Model::load(&path).expect("default scene loads");
    let hand = &model.hand;
    let chains: Vec<FingerChain> = hand
        .model
        .fingers
        .iter()
        .map(|f| FingerChain::new(f, &hand.palm_pose, hand.model.max_approach_deviation_rad))
        .collect();
    let mut rng = SplitMix64::new(5);
    let centre = hand.palm_pose.translation;
    // (finger, start, end, approach direction)
    type Line = (usize, Point2<f64>, Point2<f64>, Vector2<f64>);
    let lines: Vec<Line> = (0..4096)
        .map(|k| {
            let tip = Point2::from(
                centre + Vector2::new(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)),
            );
            let a = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            let n = Vector2::new(a.cos(), a.sin());
            (k % chains.len(), tip - n * 0.012, tip + n * 0.012, n)
        })
        .collect();
    let (reachable, refused): (Vec<Line>, Vec<Line>) = lines.iter().partition(|&&(i, a, b, n)| {
        let fast = chains[i].straight_path(a, b, n, PATH_CHECK_STEP_M);
        assert_eq!(
            fast,
            chains[i].straight_path_walked(a, b, n, PATH_CHECK_STEP_M),
            "the certified path check disagrees with the walk"
        );
        fast.is_ok()
    });
    let time = |set: &[Line], walk: bool| {
        median_s(
            || {
                for &(i, a, b, n) in set {
                    let r = if walk {
                        chains[i].straight_path_walked(a, b, n, PATH_CHECK_STEP_M)
                    } else {
                        chains[i].straight_path(a, b, n, PATH_CHECK_STEP_M)
                    };
                    black_box(r.is_ok());
                }
            },
            5,
        ) / set.len() as f64
    };
    println!(
        "approach-path check, default hand, median per 24 mm path (answers checked against the walk):"
    );
    for (name, set) in [("reachable", &reachable), ("refused", &refused)] {
        let (mut ours, mut walked) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            ours.push(time(set, false));
            walked.push(time(set, true));
        }
        let (ours, walked) = (median(ours), median(walked));
        println!(
            "  {name:<9} ({:4} lines): certified {:7.0} ns   walked every 0.5 mm (reference) {:7.0} ns   {:.2}x",
            set.len(),
            ours * 1e9,
            walked * 1e9,
            walked / ours
        );
    }
}

/// The median of `v`.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn print_medians() {
    print_approach_paths();
    let pool = triple_pool(4096);
    let per = |f: &dyn Fn(&[PreparedContact; 3]) -> bool| {
        median_s(
            || {
                let mut k = 0usize;
                for t in &pool {
                    k += f(black_box(t)) as usize;
                }
                black_box(k);
            },
            31,
        ) / pool.len() as f64
    };
    assert!(
        pool.iter()
            .all(|t| force_closure_wrench(t) == wrench_test_reference(t)),
        "the wrench test disagrees with its reference"
    );
    // Alternating rounds, so a load spike from another process does not land
    // on one of the two only.
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        ours.push(per(&|t| force_closure_wrench(t)));
        theirs.push(per(&|t| wrench_test_reference(t)));
    }
    let middle = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let wrench = middle(ours);
    let wrench_reference = middle(theirs);
    let geo = per(&|t| force_closure_geometric(t).is_force_closure());
    let both = per(&|t| force_closure_wrench(t) && force_closure_geometric(t).is_force_closure());
    let lp_pool = &pool[..256];
    let lp = median_s(
        || {
            for t in lp_pool {
                black_box(lp_force_closure(black_box(t)));
            }
        },
        5,
    ) / lp_pool.len() as f64;
    println!("force closure, median per triple (4096 random triples):");
    println!(
        "  (b) wrench test      {:8.1} ns  ({:.2e} triples/s)  LP/this = {:.0}",
        wrench * 1e9,
        1.0 / wrench,
        lp / wrench
    );
    println!(
        "      target <= {WRENCH_TARGET_NS:.0} ns: {}; reference (first implementation) {:8.1} ns, {:.2}x this",
        if wrench * 1e9 <= WRENCH_TARGET_NS {
            "met"
        } else {
            "MISSED"
        },
        wrench_reference * 1e9,
        wrench_reference / wrench
    );
    println!(
        "  (a) geometric test   {:8.1} ns  ({:.2e} triples/s)  LP/this = {:.0}",
        geo * 1e9,
        1.0 / geo,
        lp / geo
    );
    println!(
        "  (b) then (a)         {:8.1} ns  ({:.2e} triples/s)  LP/this = {:.0}",
        both * 1e9,
        1.0 / both,
        lp / both
    );
    println!("  baseline: clarabel LP {:8.1} ns", lp * 1e9);

    // The seed's planner (midpoint contacts, no robust ranking): the figures this bench
    // has always reported. The default samples 5 contacts per region, which at 200
    // regions is 1.7e8 triples (the bench ran out of its time and 6 GB with it).
    let params = PlannerParams {
        fingertip_radius_m: FINGERTIP_M,
        ..PlannerParams::seed_paper()
    };
    println!(
        "grasp map (midpoint contacts, alpha = 17 deg, AlwaysFeasible), median; the first \
         implementation (plan_polygon_reference) timed in alternating rounds, same map checked:"
    );
    for (n, rounds, reps) in [(10usize, 5usize, 11usize), (50, 5, 5), (200, 3, 3)] {
        let poly = polygon_with(n);
        let com = poly.centroid();
        let input = PlannerInput::from_polygon(&poly, com);
        let map = plan(&input, &params, &AlwaysFeasible).unwrap();
        assert_eq!(map.regions.len(), n);
        let reference = plan_polygon_reference(&poly, com, &params, &AlwaysFeasible).unwrap();
        assert!(
            serde_json::to_string(&map).unwrap() == serde_json::to_string(&reference).unwrap(),
            "the grasp map at {n} regions differs from the reference's"
        );
        // Alternating rounds, so a load spike from another process does not land
        // on one of the two only; the median over all repetitions of each.
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            for _ in 0..reps {
                let s = Instant::now();
                black_box(plan(black_box(&input), &params, &AlwaysFeasible).unwrap());
                ours.push(s.elapsed().as_secs_f64());
            }
            for _ in 0..reps {
                let s = Instant::now();
                black_box(
                    plan_polygon_reference(black_box(&poly), com, &params, &AlwaysFeasible)
                        .unwrap(),
                );
                theirs.push(s.elapsed().as_secs_f64());
            }
        }
        let middle = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (t, t_ref) = (middle(ours), middle(theirs));
        let naive = median_s(
            || {
                black_box(naive_ordered_wrench_tests(black_box(&poly)));
            },
            5,
        );
        let mark = |limit_s: f64| {
            format!(
                "; target {:.0} ms: {} ({:.2} of it)",
                limit_s * 1e3,
                if t <= limit_s { "met" } else { "MISSED" },
                t / limit_s
            )
        };
        let target = match n {
            50 => mark(20e-3),
            200 => mark(50e-3),
            _ => String::new(),
        };
        println!(
            "  {n:>3} regions: {:9.3} ms  ({} triples, {} selected); reference {:9.3} ms ({:.2}x this); naive ordered wrench tests alone {:9.3} ms{target}",
            t * 1e3,
            map.candidates,
            map.selected.len(),
            t_ref * 1e3,
            t_ref / t,
            naive * 1e3,
        );
    }
}

fn benches(c: &mut Criterion) {
    let pool = triple_pool(1024);
    let mut g = c.benchmark_group("force_closure");
    g.throughput(Throughput::Elements(pool.len() as u64));
    g.bench_function("wrench", |b| {
        b.iter(|| {
            pool.iter()
                .filter(|t| force_closure_wrench(black_box(t)))
                .count()
        });
    });
    g.bench_function("geometric", |b| {
        b.iter(|| {
            pool.iter()
                .filter(|t| force_closure_geometric(black_box(t)).is_force_closure())
                .count()
        });
    });
    g.finish();

    let params = PlannerParams {
        fingertip_radius_m: FINGERTIP_M,
        ..PlannerParams::seed_paper()
    };
    let mut g = c.benchmark_group("grasp_map");
    g.sample_size(10);
    for n in [10usize, 50, 200] {
        let poly = polygon_with(n);
        let input = PlannerInput::from_polygon(&poly, poly.centroid());
        g.bench_with_input(BenchmarkId::from_parameter(n), &input, |b, input| {
            b.iter(|| plan(black_box(input), &params, &AlwaysFeasible).unwrap());
        });
    }
    g.finish();
}

fn main() {
    print_medians();
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
}
