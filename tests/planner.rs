//! Known cases of the grasp planner, worked out by hand, and the planner's contracts.

use grasplab::geometry::Polygon;
use grasplab::planner::testkit::{
    random_boundary_contact, random_convex_polygon, random_star_polygon, unit,
};
use grasplab::planner::*;
use grasplab::rng::SplitMix64;
use nalgebra::{Point2, Vector2};

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

/// Equilateral triangle of side `a`, centroid at the origin, one edge horizontal at the bottom.
fn equilateral(a: f64) -> Polygon {
    let h = a * 3f64.sqrt() / 2.0;
    Polygon::new(vec![
        p(-a / 2.0, -h / 3.0),
        p(a / 2.0, -h / 3.0),
        p(0.0, 2.0 * h / 3.0),
    ])
    .unwrap()
}

fn midpoint_contacts(poly: &Polygon) -> [Contact; 3] {
    [0, 1, 2].map(|i| {
        let e = poly.edge(i);
        Contact::new(e.point_at(0.5), e.inward_normal)
    })
}

// --- Equilateral triangle -------------------------------------------------
//
// Side a = 60 mm, contacts at the edge midpoints m_i, α = 17°. Each m_i is at
// the inradius r = a/(2√3) = 17.3205 mm from the centroid G, and its inward
// normal points at G. The forward wedge at m_i has its axis through G, so G is
// at distance r·sin α from both of the wedge's boundary lines: the ball
// B(G, r sin α) lies in all three wedges. It is also the largest ball in their
// intersection: all six boundary lines are tangent to that circle, so the
// intersection is a polygon circumscribing it, and for any point x inside,
// Σ_k ½ L_k dist_k(x) = area = ½ · perimeter · r sin α, so min_k dist_k(x) ≤
// r sin α. (The barycentric condition adds nothing: α = 17° < 30°, so each
// wedge lies inside the medial triangle's 60° angle at m_i.) Hence
// F = G and R = r sin α = 17.3205 mm × 0.292372 = 5.0640 mm, d = 0.

#[test]
fn equilateral_triangle_midpoints_force_closure_with_focus_at_centroid() {
    let a = 0.060;
    let alpha = 17f64.to_radians();
    let poly = equilateral(a);
    let com = poly.centroid();
    assert!(com.coords.norm() < 1e-12);
    let rho = poly.radius_about_centroid_m();
    let c = midpoint_contacts(&poly);
    let an = analyse_contacts(&c, com, rho, alpha, 2.0).unwrap();
    assert!(an.force_closure && an.geometric && an.wrench && an.forward_focus);
    assert!(an.normals_positively_span);
    let q = an.quality.unwrap();
    let f = q.focus.unwrap();
    let r_hand = a / (2.0 * 3f64.sqrt()) * alpha.sin();
    assert!((r_hand - 5.0640e-3).abs() < 1e-7, "{r_hand}");
    assert!((f.point - com).norm() < 1e-12, "F = {:?}", f.point);
    assert!(
        (f.radius_m - r_hand).abs() < 1e-12,
        "R = {} vs {}",
        f.radius_m,
        r_hand
    );
    assert!(f.offset_m < 1e-12);
    assert!(q.epsilon > 0.0);
    for d in an.contact_distances_m {
        assert!((d - a / (2.0 * 3f64.sqrt())).abs() < 1e-12);
    }

    // Clarabel's Chebyshev LP on the same focus region agrees.
    let tri = c.map(|c| PreparedContact::with_alpha(&c, com, rho, alpha));
    let g = force_closure_geometric(&tri);
    let piece = focus_pieces(&tri, &g, 2.0).next().unwrap();
    let lp = chebyshev_clarabel(piece.planes()).unwrap().unwrap();
    assert!(
        (lp.radius * rho - r_hand).abs() < 1e-9,
        "{}",
        lp.radius * rho
    );

    // The planner finds the same single grasp.
    let params = PlannerParams::seed_paper();
    let map = plan(
        &PlannerInput::from_polygon(&poly, com),
        &params,
        &AlwaysFeasible,
    )
    .unwrap();
    assert_eq!(map.regions.len(), 3);
    assert_eq!(map.candidates, 1);
    assert_eq!(map.selected.len(), 1);
    assert_eq!(map.best, vec![0]);
    let best = map.best_grasps().next().unwrap();
    let bf = best.quality.focus.unwrap();
    assert!((bf.radius_m - r_hand).abs() < 1e-12);
    let text = map.report();
    assert!(text.contains("5.06"), "{text}");
}

#[test]
fn triangle_focus_radius_follows_r_sin_alpha_over_alpha() {
    // Below 30° the barycentric condition is inactive and R = r sin α exactly.
    let a = 0.04;
    let poly = equilateral(a);
    let com = poly.centroid();
    let rho = poly.radius_about_centroid_m();
    let c = midpoint_contacts(&poly);
    for deg in [2.0, 5.0, 10.0, 17.0, 25.0, 29.0] {
        let alpha = f64::to_radians(deg);
        let f = analyse_contacts(&c, com, rho, alpha, 2.0)
            .unwrap()
            .quality
            .unwrap()
            .focus
            .unwrap();
        let r = a / (2.0 * 3f64.sqrt()) * alpha.sin();
        assert!(
            (f.radius_m - r).abs() < 1e-12,
            "α = {deg}: {} vs {r}",
            f.radius_m
        );
    }
}

// --- Normals in a closed half-plane -------------------------------------------

#[test]
fn normals_in_a_closed_half_plane_are_not_force_closure_when_the_cones_are_too() {
    // Normals at 90° ± 73° at most: with α = 17° every cone direction lies in
    // the closed upper half-plane, so no force can push down: not force
    // closure wherever the contacts are.
    let mut rng = SplitMix64::new(3);
    let alpha = 17f64.to_radians();
    for _ in 0..2000 {
        let c = [0, 1, 2].map(|_| {
            let n = unit(std::f64::consts::FRAC_PI_2 + rng.uniform(-73.0, 73.0).to_radians());
            Contact::new(p(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)), n)
        });
        let an = analyse_contacts(&c, Point2::origin(), 0.07, alpha, 2.0).unwrap();
        assert!(!an.geometric && !an.wrench && !an.force_closure, "{c:?}");
        assert!(!an.normals_positively_span);
    }
}

#[test]
fn normals_in_a_closed_half_plane_can_be_force_closure_with_friction() {
    // The frictionless rule does not carry over: left/right antipodal contacts
    // and one on the bottom have normals (1,0), (−1,0), (0,1), all in y ≥ 0,
    // yet the antipodal pair alone is force closure for any α > 0.
    let c = [
        Contact::new(p(-0.04, 0.0), Vector2::new(1.0, 0.0)),
        Contact::new(p(0.04, 0.0), Vector2::new(-1.0, 0.0)),
        Contact::new(p(0.0, -0.02), Vector2::new(0.0, 1.0)),
    ];
    let an = analyse_contacts(&c, Point2::origin(), 0.05, 5f64.to_radians(), 2.0).unwrap();
    assert!(!an.normals_positively_span);
    assert!(an.geometric && an.wrench);
    // With the pair's line tilted beyond the cones the closure is lost.
    let tilted = [
        Contact::new(p(-0.04, -0.01), Vector2::new(1.0, 0.0)),
        Contact::new(p(0.04, 0.01), Vector2::new(-1.0, 0.0)),
        c[2],
    ];
    // The pair's line is atan(0.02/0.08) = 14° off the normals.
    let lost = analyse_contacts(&tilted, Point2::origin(), 0.05, 10f64.to_radians(), 2.0).unwrap();
    let kept = analyse_contacts(&tilted, Point2::origin(), 0.05, 17f64.to_radians(), 2.0).unwrap();
    assert!(!lost.geometric && !lost.wrench);
    assert!(kept.geometric && kept.wrench);
}

// --- The box: two fingers on one side, one on the opposite side ---------------
//
// Box of width w and height h; fingers f1, f2 on the bottom at x = a < b
// (normal +y), f3 on the top at x = c (normal −y). Theory (worked through the
// focus patterns): the grasp is force closure iff the top finger is within
// h·tan α of the interval [a, b]:
//   - a < c < b: the focus F = (c, y) straight above f3, high enough to be in
//     both bottom wedges, makes f1 and f2 tilt inwards and f3 push straight
//     down — three concurrent forces that positively span: force closure for
//     every α > 0 (a three-point bend; friction resists sideways pushes).
//   - c outside [a, b], say c > b: f3 can only help if its force, tilted by
//     at most α, passes on the far side of f2; the limit is the line from f3
//     to f2 at angle atan((c − b)/h) = α from the vertical, where f2 and f3
//     become an antipodal pair at the friction limit. So force closure iff
//     c − b < h tan α.
// The seed's forward-cone test sees only a focus inside the box below f3 and
// above the apex of the bottom wedges' intersection, at height
// (b − a)/(2 tan α): it misses the closure whenever that apex is above the box.

fn box_grasp(a: f64, b: f64, c: f64, h: f64) -> [Contact; 3] {
    [
        Contact::new(p(a, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(b, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(c, h), Vector2::new(0.0, -1.0)),
    ]
}

#[test]
fn box_two_fingers_one_side_one_opposite() {
    let (w, h) = (0.08, 0.04);
    let com = p(w / 2.0, h / 2.0);
    let rho = (w * w + h * h).sqrt() / 2.0;
    let (a, b) = (0.02, 0.06);
    for deg in [5.0, 17.0, 40.0] {
        let alpha = f64::to_radians(deg);
        let reach = h * alpha.tan();
        let fc = |c: f64| {
            let an = analyse_contacts(&box_grasp(a, b, c, h), com, rho, alpha, 2.0).unwrap();
            assert_eq!(
                an.geometric, an.wrench,
                "methods disagree at c = {c}, α = {deg}"
            );
            an
        };
        // Midpoint of the top, opposite the middle of the pair: closure for every α.
        assert!(fc(0.04).force_closure, "α = {deg}");
        // Off the midpoint but above the pair: still closure.
        assert!(fc(0.025).force_closure && fc(0.055).force_closure);
        // Directly above a bottom finger: antipodal, closure.
        assert!(fc(b).force_closure && fc(a).force_closure);
        // Beyond the pair: closure up to h·tan α outside it, not beyond.
        assert!(fc(b + 0.98 * reach).force_closure, "α = {deg}");
        assert!(!fc(b + 1.02 * reach).force_closure, "α = {deg}");
        assert!(fc(a - 0.98 * reach).force_closure, "α = {deg}");
        assert!(!fc(a - 1.02 * reach).force_closure, "α = {deg}");
    }
    // The seed's forward-cone case: the bottom wedges meet at height
    // (b − a)/(2 tan α) = 65 mm > h at 17° (missed), 24 mm < h at 40° (seen).
    let mid = box_grasp(a, b, 0.04, h);
    let at17 = analyse_contacts(&mid, com, rho, 17f64.to_radians(), 2.0).unwrap();
    let at40 = analyse_contacts(&mid, com, rho, 40f64.to_radians(), 2.0).unwrap();
    assert!(at17.force_closure && !at17.forward_focus);
    assert!(at40.force_closure && at40.forward_focus);
    // At 40° the focus is the seed's (forward) one, straight above the middle,
    // inside the box; at 17° it is the one above the top finger.
    let f = at40.quality.unwrap().focus.unwrap();
    assert_eq!(f.pattern.behind, [false; 3]);
    assert!(
        (f.point.x - 0.04).abs() < 1e-9 && f.point.y > 0.0 && f.point.y < h,
        "{f:?}"
    );
    let f = at17.quality.unwrap().focus.unwrap();
    assert_eq!(f.pattern.behind, [false, false, true]);
    assert!((f.point.x - 0.04).abs() < 1e-9 && f.point.y > h, "{f:?}");
}

#[test]
fn planner_on_a_box_follows_the_box_theory() {
    // Five contacts per side, two fingers allowed on one side: every selected
    // or rejected triple with two fingers on the bottom and one on the top must
    // match the theory above.
    let (w, h) = (0.08, 0.04);
    let poly = Polygon::new(vec![p(0.0, 0.0), p(w, 0.0), p(w, h), p(0.0, h)]).unwrap();
    let com = poly.centroid();
    let params = PlannerParams {
        contact_sampling: ContactSampling::Points { per_region: 5 },
        rejected_sample_per_reason: usize::MAX,
        ..Default::default()
    };
    let map = plan(
        &PlannerInput::from_polygon(&poly, com),
        &params,
        &AlwaysFeasible,
    )
    .unwrap();
    let alpha = params.friction_half_angle_rad();
    let bottom = map
        .regions
        .iter()
        .find(|r| r.inward_normal.y > 0.9)
        .unwrap()
        .index;
    let top = map
        .regions
        .iter()
        .find(|r| r.inward_normal.y < -0.9)
        .unwrap()
        .index;
    let theory = |cs: [usize; 3]| -> Option<bool> {
        let pts = cs.map(|i| map.contact_points[i]);
        let mut bx: Vec<f64> = pts
            .iter()
            .filter(|c| c.region == bottom)
            .map(|c| c.contact.point.x)
            .collect();
        let tx: Vec<f64> = pts
            .iter()
            .filter(|c| c.region == top)
            .map(|c| c.contact.point.x)
            .collect();
        if bx.len() != 2 || tx.len() != 1 {
            return None;
        }
        bx.sort_by(f64::total_cmp);
        let c = tx[0];
        let out = (bx[0] - c).max(c - bx[1]).max(0.0);
        Some(out < h * alpha.tan())
    };
    let mut checked = 0;
    for g in &map.selected {
        if let Some(t) = theory(g.contacts) {
            assert!(t, "selected against theory: {:?}", g.contacts);
            checked += 1;
        }
    }
    let mut rejected = 0;
    for r in &map.rejected_sample {
        if let Some(t) = theory(r.contacts) {
            assert!(!t, "rejected against theory: {:?}", r.contacts);
            rejected += 1;
        }
    }
    assert!(
        checked >= 10 && rejected >= 1,
        "checked {checked}, rejected {rejected}"
    );
    // Shared regions need 2·f_r spacing: the 5 points on the 40 mm side are
    // 7.5 mm apart, so neighbours (7.5 < 10 mm) are never paired.
    for g in &map.selected {
        for i in 0..3 {
            for j in (i + 1)..3 {
                let (ci, cj) = (
                    map.contact_points[g.contacts[i]],
                    map.contact_points[g.contacts[j]],
                );
                if ci.region == cj.region {
                    assert!((ci.arc_m - cj.arc_m).abs() >= 2.0 * params.fingertip_radius_m - 1e-12);
                }
            }
        }
    }
}

// --- Quality: ε and the Chebyshev ball --------------------------------------------

#[test]
fn epsilon_matches_the_polar_polytope_and_bounds_the_support_function() {
    // ε is the distance from the origin to the hull boundary. Checked two
    // ways that do not share the facet enumeration: (1) through the polar
    // polytope P° = {y : y·w_k ≤ 1}, whose vertices are the hull's facets, so
    // ε = 1 / max_{y vertex of P°} |y|; (2) ε is a lower bound of the support
    // function h(u) = max_k u·w_k over (densely sampled) unit directions u.
    let mut rng = SplitMix64::new(11);
    let mut done = 0;
    while done < 200 {
        let nv = 3 + rng.below(6);
        let poly = random_convex_polygon(&mut rng, nv, 0.05);
        let com = poly.centroid();
        let rho = poly.radius_about_centroid_m();
        let alpha = rng.uniform(5.0, 40.0).to_radians();
        let c = [0, 1, 2].map(|_| random_boundary_contact(&mut rng, &poly, 0.01).1);
        let tri = c.map(|c| PreparedContact::with_alpha(&c, com, rho, alpha));
        if !force_closure_wrench(&tri) {
            continue;
        }
        let eps = epsilon_l1(&tri, alpha);
        let k = 1.0 / alpha.cos();
        let w: Vec<_> = tri
            .iter()
            .flat_map(|t| [t.wrench_cw * k, t.wrench_ccw * k])
            .collect();
        let mut max_norm: f64 = 0.0;
        for a in 0..6 {
            for b in (a + 1)..6 {
                for d in (b + 1)..6 {
                    let m = nalgebra::Matrix3::from_rows(&[
                        w[a].transpose(),
                        w[b].transpose(),
                        w[d].transpose(),
                    ]);
                    let Some(inv) = m.try_inverse() else { continue };
                    let y = inv * nalgebra::Vector3::new(1.0, 1.0, 1.0);
                    if w.iter().all(|wk| wk.dot(&y) <= 1.0 + 1e-9) {
                        max_norm = max_norm.max(y.norm());
                    }
                }
            }
        }
        let eps_polar = 1.0 / max_norm;
        assert!(eps > 0.0);
        assert!(
            (eps - eps_polar).abs() < 1e-9 * eps_polar,
            "ε {eps} vs polar {eps_polar}"
        );
        if done < 20 {
            let m = 20_000;
            for i in 0..m {
                // Fibonacci sphere.
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / m as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = i as f64 * 2.399_963_229_728_653;
                let u = nalgebra::Vector3::new(r * phi.cos(), r * phi.sin(), z);
                let h = w.iter().map(|w| u.dot(w)).fold(f64::NEG_INFINITY, f64::max);
                assert!(h >= eps - 1e-12, "support {h} below ε {eps}");
            }
        }
        done += 1;
    }
}

#[test]
fn chebyshev_exact_agrees_with_clarabel_on_thousands_of_focus_regions() {
    let mut rng = SplitMix64::new(99);
    let mut pieces = 0;
    let mut worst: f64 = 0.0;
    while pieces < 3000 {
        let nv = rng.below(9);
        let poly = if rng.below(2) == 0 {
            random_convex_polygon(&mut rng, 3 + nv, 0.05)
        } else {
            random_star_polygon(&mut rng, 4 + nv, 0.05, 0.3)
        };
        let com = poly.centroid();
        let rho = poly.radius_about_centroid_m();
        let alpha = rng.uniform(5.0, 40.0).to_radians();
        let c = [0, 1, 2].map(|_| random_boundary_contact(&mut rng, &poly, 1e-3).1);
        let tri = c.map(|c| PreparedContact::with_alpha(&c, com, rho, alpha));
        let g = force_closure_geometric(&tri);
        for piece in focus_pieces(&tri, &g, 2.0) {
            let exact = chebyshev_exact(piece.planes());
            // The planner's path (clipping from the window) gives the same ball.
            match (exact, piece.chebyshev()) {
                (Some(x), Some(y)) => assert!((x.radius - y.radius).abs() < 1e-12),
                (x, y) => assert_eq!(x.is_some(), y.is_some()),
            }
            let lp = chebyshev_clarabel(piece.planes()).unwrap();
            match (exact, lp) {
                (Some(e), Some(l)) => {
                    let err = (e.radius - l.radius).abs();
                    worst = worst.max(err);
                    assert!(err < 1e-7, "R exact {} vs clarabel {}", e.radius, l.radius);
                    // The exact centre really has clearance R from every plane.
                    for h in piece.planes() {
                        assert!(h.distance(e.centre) >= e.radius - 1e-12);
                    }
                }
                // A region outside the window or thinner than the LP's tolerance.
                (None, Some(l)) => assert!(
                    l.radius < 1e-7,
                    "exact found none, clarabel R = {}",
                    l.radius
                ),
                (Some(e), None) => assert!(
                    e.radius < 1e-7,
                    "clarabel found none, exact R = {}",
                    e.radius
                ),
                (None, None) => {}
            }
            pieces += 1;
        }
    }
    println!(
        "Chebyshev: {pieces} focus regions, worst |R_exact − R_clarabel| = {worst:.2e} (units of ρ)"
    );
}

// --- Grip forces ------------------------------------------------------------------

#[test]
fn grip_forces_balance_and_respect_the_cones() {
    let a = 0.06;
    let poly = equilateral(a);
    let com = poly.centroid();
    let c = midpoint_contacts(&poly);
    let alpha = 17f64.to_radians();
    let mu = alpha.tan();
    let r_in = a / (2.0 * 3f64.sqrt());

    // No disturbance: the least squeeze is the minimum at every contact.
    let g = grip_forces(
        &c,
        com,
        alpha,
        Wrench2::default(),
        0.1,
        GripObjective::SumNormal,
    )
    .unwrap();
    assert!((g.total_normal_n - 0.3).abs() < 1e-6, "{g:?}");

    // Pure torque τ: normals pass through the centroid, so only friction turns
    // the object; each tangential force has lever r, Σ|f_t| ≥ |τ|/r, and
    // Σ f_n ≥ Σ|f_t|/μ, so the optimum is max(3 f_min, |τ|/(r μ)).
    let tau = 0.05;
    let d = Wrench2 {
        torque_nm: tau,
        ..Default::default()
    };
    let g = grip_forces(&c, com, alpha, d, 0.1, GripObjective::SumNormal).unwrap();
    let expect = (tau / (r_in * mu)).max(0.3);
    assert!(
        (g.total_normal_n - expect).abs() < 1e-5 * expect,
        "{} vs {expect}",
        g.total_normal_n
    );

    // Random disturbances: balance, cones, minimum force; the QP's Σ f_n is
    // never below the LP's.
    let mut rng = SplitMix64::new(4);
    for _ in 0..200 {
        let d = Wrench2 {
            force_x_n: rng.uniform(-5.0, 5.0),
            force_y_n: rng.uniform(-5.0, 5.0),
            torque_nm: rng.uniform(-0.1, 0.1),
        };
        let lp = grip_forces(&c, com, alpha, d, 0.2, GripObjective::SumNormal).unwrap();
        let qp = grip_forces(&c, com, alpha, d, 0.2, GripObjective::SumSquaredNormal).unwrap();
        for g in [&lp, &qp] {
            let mut f = Vector2::new(d.force_x_n, d.force_y_n);
            let mut t = d.torque_nm;
            for (i, ci) in c.iter().enumerate() {
                f += g.force_n[i];
                let r = ci.point - com;
                t += r.x * g.force_n[i].y - r.y * g.force_n[i].x;
                assert!(g.normal_n[i] >= 0.2 - 1e-6);
                assert!(g.tangential_n[i].abs() <= mu * g.normal_n[i] + 1e-6);
            }
            assert!(f.norm() < 1e-6 && t.abs() < 1e-7, "residual {f:?} {t}");
        }
        assert!(qp.total_normal_n >= lp.total_normal_n - 1e-6);
    }
}

#[test]
fn the_even_squeeze_raises_the_weakest_finger_as_far_as_the_friction_allows() {
    // A symmetric triangle grasp: equal forces, no friction needed.
    let poly = equilateral(0.06);
    let c = midpoint_contacts(&poly);
    let f = even_squeeze(&c, poly.centroid(), 0.0).unwrap();
    for x in f {
        assert!((x - 1.0).abs() < 1e-5, "{f:?}");
    }
    // An opposed pair on parallel faces and a third finger on a face at right angles:
    // without friction the third finger cannot push at all (nothing cancels its force);
    // with friction μ' the pair's tangential forces cancel it, so f3 = 2 μ' f_pair, and
    // the most even squeeze puts the pair at the largest force.
    let c = [
        Contact::new(p(-0.02, 0.0), Vector2::new(1.0, 0.0)),
        Contact::new(p(0.02, 0.0), Vector2::new(-1.0, 0.0)),
        Contact::new(p(0.0, -0.02), Vector2::new(0.0, 1.0)),
    ];
    assert_eq!(
        even_squeeze(&c, p(0.0, 0.0), 0.0),
        Err(GripError::Infeasible)
    );
    for alpha_deg in [3.0f64, 8.5, 15.0] {
        let mu = alpha_deg.to_radians().tan();
        let f = even_squeeze(&c, p(0.0, 0.0), alpha_deg.to_radians()).unwrap();
        let expect = (2.0 * mu).min(1.0);
        assert!(
            (f[2] - expect).abs() < 1e-4,
            "α {alpha_deg}: {f:?}, f3 {expect}"
        );
        assert!(
            (f[0] - f[1]).abs() < 1e-4 && f[0].max(f[1]) > 1.0 - 1e-6,
            "{f:?}"
        );
    }
    // Three fingers on one side cannot squeeze anything.
    let c = [
        Contact::new(p(-0.02, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(0.0, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(0.02, 0.0), Vector2::new(0.0, 1.0)),
    ];
    assert_eq!(
        even_squeeze(&c, p(0.0, 0.01), 0.3),
        Err(GripError::Infeasible)
    );
}

#[test]
fn grip_forces_report_infeasible_disturbances() {
    // Three fingers under the object, all pushing up: nothing can hold a push upwards.
    let c = [
        Contact::new(p(-0.02, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(0.0, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(p(0.02, 0.0), Vector2::new(0.0, 1.0)),
    ];
    let d = Wrench2 {
        force_y_n: 1.0,
        ..Default::default()
    };
    let e = grip_forces(
        &c,
        p(0.0, 0.01),
        17f64.to_radians(),
        d,
        0.1,
        GripObjective::SumNormal,
    );
    assert_eq!(e, Err(GripError::Infeasible));
    // …but a push downwards is held.
    let down = Wrench2 {
        force_y_n: -1.0,
        ..Default::default()
    };
    assert!(
        grip_forces(
            &c,
            p(0.0, 0.01),
            17f64.to_radians(),
            down,
            0.1,
            GripObjective::SumNormal
        )
        .is_ok()
    );
    assert!(matches!(
        grip_forces(&c, p(0.0, 0.01), -1.0, down, 0.1, GripObjective::SumNormal),
        Err(GripError::InvalidInput { .. })
    ));
}

// --- Planner contracts --------------------------------------------------------------

#[test]
fn params_errors_name_the_field_and_unknown_fields_are_refused() {
    let bad = PlannerParams {
        friction_half_angle_deg: 95.0,
        ..Default::default()
    };
    let e = bad.validate().unwrap_err();
    assert!(e.to_string().contains("friction_half_angle_deg"), "{e}");
    let bad = PlannerParams {
        acceptance: AcceptanceBounds {
            focus_radius_m: Bound {
                min: Some(0.01),
                max: Some(0.001),
            },
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("acceptance.focus_radius_m")
    );
    let bad = PlannerParams {
        contact_sampling: ContactSampling::Points { per_region: 0 },
        ..Default::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("per_region")
    );
    let unknown = serde_json::from_str::<PlannerParams>(r#"{"fingertip_radius": 0.005}"#);
    assert!(unknown.is_err());
    let ok: PlannerParams = serde_json::from_str(
        r#"{"fingertip_radius_m": 0.004, "contact_sampling": {"points": {"per_region": 3}}}"#,
    )
    .unwrap();
    assert_eq!(ok.contact_sampling.per_region(), 3);
    assert!(ok.validate().is_ok());
    // The planner refuses bad input with typed errors.
    let input = PlannerInput {
        vertices: vec![p(0.0, 0.0), p(1.0, 0.0)],
        com: p(0.0, 0.0),
    };
    assert!(matches!(
        plan(&input, &PlannerParams::default(), &AlwaysFeasible),
        Err(PlannerError::Polygon(_))
    ));
    let poly = equilateral(0.06);
    let nan = PlannerInput::from_polygon(&poly, p(f64::NAN, 0.0));
    assert_eq!(
        plan(&nan, &PlannerParams::default(), &AlwaysFeasible),
        Err(PlannerError::NonFiniteCom)
    );
}

#[test]
fn short_segments_are_rejected_and_no_closure_is_said_plainly() {
    // A 60 mm triangle with one corner cut by a 6 mm segment: with f_r = 5 mm
    // that segment is too short; the other three remain.
    let poly = Polygon::new(vec![
        p(0.0, 0.0),
        p(0.06, 0.0),
        p(0.0345, 0.045),
        p(0.0285, 0.045),
    ])
    .unwrap();
    let com = poly.centroid();
    let seed_regions = PlannerParams {
        vertex_max_turn_deg: 0.0,
        ..Default::default()
    };
    let map = plan(
        &PlannerInput::from_polygon(&poly, com),
        &seed_regions,
        &AlwaysFeasible,
    )
    .unwrap();
    assert_eq!(map.short_segments.len(), 1);
    assert_eq!(map.rejected_counts.region_too_short, 1);
    assert_eq!(map.regions.len(), 3);
    // The cut's ends turn the contour by 60.5° and 57.7°: with the default 60° limit the
    // second is a vertex region too; the segment stays rejected.
    let map = plan(
        &PlannerInput::from_polygon(&poly, com),
        &PlannerParams::default(),
        &AlwaysFeasible,
    )
    .unwrap();
    assert_eq!(map.rejected_counts.region_too_short, 1);
    let vertices: Vec<_> = map.regions.iter().filter_map(|r| r.vertex).collect();
    assert_eq!(vertices, [3]);
    // A fingertip too big for every segment: no regions, and the report says so.
    let params = PlannerParams {
        fingertip_radius_m: 0.05,
        ..seed_regions
    };
    let map = plan(
        &PlannerInput::from_polygon(&poly, com),
        &params,
        &AlwaysFeasible,
    )
    .unwrap();
    assert!(map.regions.is_empty() && !map.has_force_closure());
    assert!(
        map.report().contains("NO FORCE-CLOSURE GRASP"),
        "{}",
        map.report()
    );
}

#[test]
fn the_hand_decides_feasibility_and_assignments() {
    let poly = Polygon::new(vec![p(0.0, 0.0), p(0.08, 0.0), p(0.08, 0.04), p(0.0, 0.04)]).unwrap();
    let com = poly.centroid();
    let input = PlannerInput::from_polygon(&poly, com);
    let params = PlannerParams::seed_paper();
    // Box with midpoint contacts: each of the 4 triples contains an antipodal pair.
    let all = plan(&input, &params, &AlwaysFeasible).unwrap();
    assert_eq!(all.candidates, 4);
    assert_eq!(all.selected.len(), 4);
    // A hand whose finger f1 cannot reach below y = 0.03: some rotation of each
    // triple puts f1 on a high contact, except for triples with none up there.
    let picky = |c: &[Contact; 3]| {
        if c[0].point.y < 0.03 {
            Err(RejectReason::Unreachable)
        } else {
            Ok(())
        }
    };
    let m = plan(&input, &params, &picky).unwrap();
    for g in &m.selected {
        assert!(m.grasp_contacts(g)[0].point.y >= 0.03);
    }
    // Only the top midpoint is that high: the triple without the top is unreachable.
    assert_eq!(m.selected.len(), 3);
    assert_eq!(m.rejected_counts.unreachable, 1);
    let never = |_: &[Contact; 3]| Err(RejectReason::Collision);
    let m = plan(&input, &params, &never).unwrap();
    assert!(m.selected.is_empty() && m.rejected_counts.collision == 4);
    assert!(m.report().contains("NO FORCE-CLOSURE GRASP"));
    // Selected assignments are counter-clockwise about the focus (or com).
    for g in &all.selected {
        let centre = g.quality.focus.map_or(com, |f| f.point);
        let cs = all.grasp_contacts(g);
        let turn = |a: Point2<f64>, b: Point2<f64>| {
            let (u, v) = (a - centre, b - centre);
            u.x * v.y - u.y * v.x
        };
        let s = turn(cs[0].point, cs[1].point)
            + turn(cs[1].point, cs[2].point)
            + turn(cs[2].point, cs[0].point);
        assert!(s > 0.0);
    }
}

#[test]
fn plan_is_deterministic_serialisable_and_consistent_with_evaluate() {
    let mut rng = SplitMix64::new(8);
    let poly = random_star_polygon(&mut rng, 12, 0.06, 0.5);
    let com = poly.centroid();
    let input = PlannerInput::from_polygon(&poly, com);
    let params = PlannerParams {
        contact_sampling: ContactSampling::Points { per_region: 2 },
        rejected_sample_per_reason: 10,
        acceptance: AcceptanceBounds {
            focus_offset_m: Bound {
                min: None,
                max: Some(0.02),
            },
            ..Default::default()
        },
        ..Default::default()
    };
    let m1 = plan(&input, &params, &AlwaysFeasible).unwrap();
    let m2 = plan(&input, &params, &AlwaysFeasible).unwrap();
    assert_eq!(m1, m2);
    assert!(m1.has_force_closure());
    let c = &m1.rejected_counts;
    assert_eq!(
        m1.candidates,
        m1.selected.len() as u64 + c.not_force_closure + c.unreachable + c.collision
    );
    assert!(m1.rejected_sample.len() <= 10);
    // Best grasps are accepted and sorted by score.
    let scores: Vec<f64> = m1.best_grasps().map(|g| g.score.unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]));
    for g in m1.best_grasps() {
        assert!(g.accepted && g.quality.focus.unwrap().offset_m <= 0.02);
    }
    // Every selected grasp evaluates the same when given directly.
    for g in m1.selected.iter().take(50) {
        let e = evaluate_grasp(&input, &m1.grasp_contacts(g), &params, &AlwaysFeasible).unwrap();
        assert!(e.analysis.force_closure && e.infeasible.is_none());
        // Same numbers up to rounding (the planner works on the contacts in
        // normal-angle order, the evaluation in finger order).
        let (qe, qg) = (e.analysis.quality.unwrap(), g.quality);
        assert!((qe.epsilon - qg.epsilon).abs() < 1e-12);
        let (fe, fg) = (qe.focus.unwrap(), qg.focus.unwrap());
        assert!((fe.point - fg.point).norm() < 1e-12 && (fe.radius_m - fg.radius_m).abs() < 1e-12);
        // The pattern is reported in finger order in both.
        assert_eq!(fe.pattern, fg.pattern);
        assert!((e.score.unwrap() - g.score.unwrap()).abs() < 1e-9);
    }
    // Rejected ones are not force closure.
    for r in &m1.rejected_sample {
        let cs = r.contacts.map(|i| m1.contact_points[i].contact);
        let e = evaluate_grasp(&input, &cs, &params, &AlwaysFeasible).unwrap();
        assert!(!e.analysis.force_closure);
    }
    let json = serde_json::to_value(&m1).unwrap();
    assert!(json["selected"].as_array().unwrap().len() == m1.selected.len());
    assert!(json["com"].as_array().unwrap().len() == 2);
    let table = format_table(&m1, m1.best_grasps());
    assert_eq!(table.lines().count(), m1.best.len() + 1);
}

#[test]
fn a_smooth_outline_of_short_segments_is_grasped_at_its_gentle_vertices() {
    // A 48 mm disk as vision sees it: a 16-gon with 9.4 mm sides, all shorter than a
    // fingertip's 10 mm diameter. The seed's regions leave nothing to grasp.
    let poly = testkit::regular_polygon(16, 0.024);
    let com = poly.centroid();
    let input = PlannerInput::from_polygon(&poly, com);
    let seed = plan(&input, &PlannerParams::seed_paper(), &AlwaysFeasible).unwrap();
    assert!(seed.regions.is_empty() && !seed.has_force_closure());
    assert_eq!(seed.short_segments.len(), 16);
    // Each vertex turns the contour by 22.5°, within the default limit: a region each,
    // one contact at the vertex on the normal towards the centre. Each 9.4 mm side lies
    // between two convex vertices: a region too, one contact at its midpoint.
    let params = PlannerParams::default();
    assert!(params.vertex_max_turn_deg > 22.5);
    let map = plan(&input, &params, &AlwaysFeasible).unwrap();
    assert_eq!(map.regions.len(), 32);
    assert_eq!(map.short_segments.len(), 16, "the segments stay rejected");
    assert_eq!(map.contact_points.len(), 32, "one contact per point region");
    for (r, c) in map.regions.iter().zip(&map.contact_points) {
        assert!(r.is_point() && r.length_m == 0.0);
        let v = poly.vertices();
        let at = match (r.vertex, r.short_edge) {
            (Some(k), false) => v[k],
            (None, true) => nalgebra::center(&v[r.segment], &v[(r.segment + 1) % 16]),
            other => panic!("region {} is {other:?}", r.index),
        };
        assert!((c.contact.point - at).norm() < 1e-12);
        let towards_centre = (com - c.contact.point).normalize();
        assert!((c.contact.inward_normal - towards_centre).norm() < 1e-9);
    }
    assert_eq!(map.regions.iter().filter(|r| r.short_edge).count(), 16);
    assert!(map.has_force_closure());
    // Fingertips never overlap: contacts of a candidate are a fingertip's diameter apart.
    for g in &map.selected {
        let cs = map.grasp_contacts(g);
        for i in 0..3 {
            for j in (i + 1)..3 {
                assert!((cs[i].point - cs[j].point).norm() >= 2.0 * 0.005 * (1.0 - 1e-9));
            }
        }
    }
    // Three fingers at 120° on a disk: the best grasp's ε is that of an equilateral grasp
    // of its normals, far from marginal.
    let best = &map.selected[map.best[0]];
    assert!(best.quality.epsilon > 0.2, "{:?}", best.quality);
    // A limit below the turn leaves the short edges only; 0 gives the seed's regions back.
    let strict = PlannerParams {
        vertex_max_turn_deg: 20.0,
        ..PlannerParams::default()
    };
    let regions = plan(&input, &strict, &AlwaysFeasible).unwrap().regions;
    assert!(regions.len() == 16 && regions.iter().all(|r| r.short_edge));
    let none = PlannerParams {
        vertex_max_turn_deg: 0.0,
        ..PlannerParams::default()
    };
    assert!(
        plan(&input, &none, &AlwaysFeasible)
            .unwrap()
            .regions
            .is_empty()
    );
    // Sharp corners between long edges are no regions: a square keeps its four edges.
    let square = testkit::regular_polygon(4, 0.03);
    let m = plan(
        &PlannerInput::from_polygon(&square, square.centroid()),
        &params,
        &AlwaysFeasible,
    )
    .unwrap();
    assert_eq!(m.regions.len(), 4);
    assert!(m.regions.iter().all(|r| r.vertex.is_none()));
}
