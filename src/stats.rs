//! Batch statistics: success rates with Wilson intervals, the prediction's confusion matrix,
//! cause counts, and closed against open loop (two-proportion z-test, exact McNemar).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize, Serializer};

use crate::trial::{BatchEntry, Cause, GraspOrigin, LoopMode};

/// What the summaries need of one trial, and nothing more (a few dozen bytes against a
/// result's kilobytes): a batch keeps one per trial, not the results, so its memory does
/// not grow with the results' size. The batch journal stores it beside each result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialDigest {
    /// Scene name.
    pub scene: String,
    /// The trial's seed.
    pub seed: u64,
    /// Open or closed loop.
    pub loop_mode: LoopMode,
    /// The outcome's cause; `None` for a trial that could not run.
    pub cause: Option<Cause>,
    /// Whether the grasp held.
    pub held: bool,
    /// The planned grasp's prediction (`predict_hold`), when the planner chose the grasp.
    pub predicted_hold: Option<bool>,
    /// The prediction at the squeeze, when the trial got that far.
    pub squeeze_predicted_hold: Option<bool>,
    /// Per finger that touched: |tangential error| before and after the correction, mm
    /// (`null` in JSON for a non-finite value).
    #[serde(with = "finite_pairs")]
    pub tangential_mm: Vec<[f64; 2]>,
    /// The object's push before the squeeze (mm, degrees), when measured.
    pub object_pushed: Option<[f64; 2]>,
}

impl TrialDigest {
    /// The digest of one batch entry.
    pub fn of(entry: &BatchEntry) -> Self {
        match entry {
            BatchEntry::Ran(r) => TrialDigest {
                scene: r.scene.clone(),
                seed: r.seed,
                loop_mode: r.loop_mode,
                cause: Some(r.hold.cause),
                held: r.hold.held,
                predicted_hold: match &r.grasp {
                    GraspOrigin::Planner { predicted_hold, .. } => Some(*predicted_hold),
                    _ => None,
                },
                squeeze_predicted_hold: r.hold.squeeze_prediction.map(|p| p.held),
                tangential_mm: r
                    .positioning
                    .iter()
                    .map(|p| [p.tangential_before_mm(), p.tangential_after_mm()])
                    .collect(),
                object_pushed: r.object_pushed,
            },
            BatchEntry::Failed {
                scene,
                seed,
                loop_mode,
                ..
            } => TrialDigest {
                scene: scene.clone(),
                seed: *seed,
                loop_mode: *loop_mode,
                cause: None,
                held: false,
                predicted_hold: None,
                squeeze_predicted_hold: None,
                tangential_mm: Vec::new(),
                object_pushed: None,
            },
        }
    }
}

/// `[f64; 2]` lists with non-finite values as `null` (JSON has no NaN), read back as NaN.
mod finite_pairs {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[[f64; 2]], s: S) -> Result<S::Ok, S::Error> {
        let f = |x: f64| x.is_finite().then_some(x);
        v.iter()
            .map(|p| [f(p[0]), f(p[1])])
            .collect::<Vec<_>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
        let v = Vec::<[Option<f64>; 2]>::deserialize(d)?;
        Ok(v.into_iter()
            .map(|p| p.map(|x| x.unwrap_or(f64::NAN)))
            .collect())
    }
}

/// How many trials ended with each cause, and how many could not run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CauseCounts {
    /// Trials per outcome cause.
    pub by_cause: BTreeMap<Cause, usize>,
    /// Trials that could not run (an error, not an outcome).
    pub errors: usize,
}

impl CauseCounts {
    /// Counts one trial that ended with `cause`.
    pub fn add(&mut self, cause: Cause) {
        *self.by_cause.entry(cause).or_insert(0) += 1;
    }

    /// The counts by name (`error` for trials that could not run), in name order: the
    /// form result files and summaries use.
    pub fn by_name(&self) -> BTreeMap<&'static str, usize> {
        let mut m: BTreeMap<&'static str, usize> = self
            .by_cause
            .iter()
            .map(|(c, &n)| (c.as_str(), n))
            .collect();
        if self.errors > 0 {
            m.insert("error", self.errors);
        }
        m
    }
}

impl Serialize for CauseCounts {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.by_name().serialize(s)
    }
}

/// Wilson score interval for k successes in n trials at normal quantile `z`
/// (1.96 for 95 %); (0, 1) for n = 0.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 and k = n the bounds are exactly 0 and 1; say so rather than round.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// A prediction of the hold test against the physical outcome, over the trials it was
/// made for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// Predicted to hold, and held.
    pub predicted_held_and_held: usize,
    /// Predicted to hold, but failed.
    pub predicted_held_but_failed: usize,
    /// Predicted to fail, but held.
    pub predicted_failed_but_held: usize,
    /// Predicted to fail, and failed.
    pub predicted_failed_and_failed: usize,
    /// Trials without a prediction (for the planned grasp's: a scene's own grasp, or no
    /// grasp found; at the squeeze: the trial ended before it).
    pub unpredicted: usize,
}

impl Confusion {
    /// Counts one trial: its prediction (`None`: none was made) and its outcome.
    pub fn add(&mut self, predicted_hold: Option<bool>, held: bool) {
        match (predicted_hold, held) {
            (Some(true), true) => self.predicted_held_and_held += 1,
            (Some(true), false) => self.predicted_held_but_failed += 1,
            (Some(false), true) => self.predicted_failed_but_held += 1,
            (Some(false), false) => self.predicted_failed_and_failed += 1,
            (None, _) => self.unpredicted += 1,
        }
    }

    /// Agreement of prediction and outcome over the predicted trials (NaN without any).
    pub fn agreement(&self) -> f64 {
        let agree = self.predicted_held_and_held + self.predicted_failed_and_failed;
        let all = agree + self.predicted_held_but_failed + self.predicted_failed_but_held;
        agree as f64 / all as f64
    }
}

/// Success rate of one loop mode of a batch.
#[derive(Debug, Clone, Serialize)]
pub struct ModeSummary {
    /// Open or closed loop.
    pub loop_mode: LoopMode,
    /// Trials attempted.
    pub trials: usize,
    /// Trials that held.
    pub held: usize,
    /// held / trials.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub ci95: (f64, f64),
    /// Count per outcome cause, and of trials that could not run.
    pub causes: CauseCounts,
    /// The planned grasp's prediction (`predict_hold`) against the outcome.
    pub confusion: Confusion,
    /// The prediction at the squeeze (`predict_at_squeeze`, the stiffness model on the
    /// contacts the squeeze made) against the outcome; trials that ended before the squeeze
    /// are unpredicted.
    pub confusion_at_squeeze: Confusion,
    /// Mean |tangential positioning error| over the fingers that touched, before and after
    /// the correction, mm (equal in open loop; NaN when no finger touched).
    pub mean_tangential_error_mm: (f64, f64),
    /// How far the approach and the correction pushed the object on the table before the
    /// squeeze, over the trials whose fingers all touched.
    pub pushed: PushSummary,
}

/// The object's push before the squeeze over a set of trials.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PushSummary {
    /// Trials whose fingers all touched (the push is measured there).
    pub measured: usize,
    /// Of those, pushed more than [`PushSummary::TOLERANCE_MM`] or turned more than
    /// [`PushSummary::TOLERANCE_DEG`].
    pub beyond_tolerance: usize,
    /// The largest push, mm.
    pub max_mm: f64,
}

impl PushSummary {
    /// A push beyond this distance moves the object off the pose the camera saw by more
    /// than the grasp tolerates (issue 12's bar: 0.5 mm), mm.
    pub const TOLERANCE_MM: f64 = 0.5;
    /// ... or turns it by more than this, degrees.
    pub const TOLERANCE_DEG: f64 = 1.0;

    fn add(&mut self, pushed: [f64; 2]) {
        self.measured += 1;
        self.beyond_tolerance +=
            usize::from(pushed[0] > Self::TOLERANCE_MM || pushed[1].abs() > Self::TOLERANCE_DEG);
        self.max_mm = self.max_mm.max(pushed[0]);
    }
}

/// Closed against open loop on the same seeds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Comparison {
    /// Closed-loop minus open-loop success rate.
    pub difference: f64,
    /// Two-proportion z statistic (pooled), closed minus open.
    pub z: f64,
    /// One-sided p-value of the z-test for "closed loop succeeds more often".
    pub p_one_sided: f64,
    /// (scene, seed) pairs both loops ran.
    pub pairs: usize,
    /// Seeds that held closed but not open (the discordant pairs McNemar's test counts).
    pub only_closed_held: usize,
    /// Seeds that held open but not closed.
    pub only_open_held: usize,
    /// One-sided exact McNemar (binomial) p-value on the discordant pairs: the paired test,
    /// since both loops run the same seeds and so the same positioning errors.
    pub mcnemar_p_one_sided: f64,
}

/// A batch's summary: per loop mode, and the comparison when both ran.
#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    /// Trials attempted, all modes.
    pub trials: usize,
    /// Per loop mode, open first.
    pub modes: Vec<ModeSummary>,
    /// Closed against open, when both ran.
    pub comparison: Option<Comparison>,
    /// The same per group of scenes (by the scenes' `group` key, else each scene alone),
    /// sorted by group.
    pub groups: Vec<GroupSummary>,
}

/// A batch's summary over one group of scenes (a corpus family, or one scene).
#[derive(Debug, Clone, Serialize)]
pub struct GroupSummary {
    /// The group's label.
    pub group: String,
    /// How many distinct scenes it holds.
    pub scenes: usize,
    /// Per loop mode, open first (each with its prediction confusion matrix).
    pub modes: Vec<ModeSummary>,
    /// Closed against open, when both ran.
    pub comparison: Option<Comparison>,
}

/// The standard normal upper tail, P(Z > z).
pub fn normal_upper_tail(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// Two-proportion z-test (pooled variance) of k2/n2 against k1/n1: (z, one-sided p for
/// p2 > p1). z is 0 and p is 0.5 when the pooled rate is 0 or 1.
pub fn two_proportion_z(k1: usize, n1: usize, k2: usize, n2: usize) -> (f64, f64) {
    if n1 == 0 || n2 == 0 {
        return (0.0, 0.5);
    }
    let (p1, p2) = (k1 as f64 / n1 as f64, k2 as f64 / n2 as f64);
    let pool = (k1 + k2) as f64 / (n1 + n2) as f64;
    let se = (pool * (1.0 - pool) * (1.0 / n1 as f64 + 1.0 / n2 as f64)).sqrt();
    if se == 0.0 {
        return (0.0, 0.5);
    }
    let z = (p2 - p1) / se;
    (z, normal_upper_tail(z))
}

/// One-sided exact McNemar p-value: P(X ≥ b) for X ~ Binomial(b + c, 1/2), where b pairs
/// favour the hypothesis and c oppose it.
pub fn mcnemar_exact_one_sided(b: usize, c: usize) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    // Sum in log space: n can reach thousands.
    let ln_choose = |n: usize, k: usize| {
        libm::lgamma(n as f64 + 1.0)
            - libm::lgamma(k as f64 + 1.0)
            - libm::lgamma((n - k) as f64 + 1.0)
    };
    let ln_half_n = n as f64 * 0.5f64.ln();
    (b..=n)
        .map(|k| (ln_choose(n, k) + ln_half_n).exp())
        .sum::<f64>()
        .min(1.0)
}

fn summarise_mode(mode: LoopMode, entries: &[&TrialDigest]) -> ModeSummary {
    let mut causes = CauseCounts::default();
    let mut held = 0;
    let mut confusion = Confusion::default();
    let mut confusion_at_squeeze = Confusion::default();
    let (mut before, mut after, mut count) = (0.0, 0.0, 0usize);
    let mut pushed = PushSummary::default();
    for e in entries {
        let Some(cause) = e.cause else {
            causes.errors += 1;
            continue;
        };
        held += usize::from(e.held);
        confusion.add(e.predicted_hold, e.held);
        confusion_at_squeeze.add(e.squeeze_predicted_hold, e.held);
        for p in &e.tangential_mm {
            before += p[0];
            after += p[1];
            count += 1;
        }
        if let Some(p) = e.object_pushed {
            pushed.add(p);
        }
        causes.add(cause);
    }
    let n = entries.len();
    let mean = |x: f64| {
        if count == 0 {
            f64::NAN
        } else {
            x / count as f64
        }
    };
    ModeSummary {
        loop_mode: mode,
        trials: n,
        held,
        success_rate: if n == 0 { 0.0 } else { held as f64 / n as f64 },
        ci95: wilson_interval(held, n, 1.96),
        causes,
        confusion,
        confusion_at_squeeze,
        mean_tangential_error_mm: (mean(before), mean(after)),
        pushed,
    }
}

/// Summarises a batch: per loop mode, and closed against open on the seeds both ran; the
/// groups are the scenes themselves.
pub fn summarise(entries: &[BatchEntry]) -> BatchSummary {
    summarise_by(entries, str::to_string)
}

/// [`summarise`] with the scenes gathered into groups by `group_of` (scene name → group
/// label, e.g. the corpus family a scene's `group` key names).
pub fn summarise_by(entries: &[BatchEntry], group_of: impl Fn(&str) -> String) -> BatchSummary {
    let digests: Vec<TrialDigest> = entries.iter().map(TrialDigest::of).collect();
    summarise_digests(&digests, group_of)
}

/// [`summarise_by`] over the trials' digests (what a batch keeps of each trial).
pub fn summarise_digests(
    entries: &[TrialDigest],
    group_of: impl Fn(&str) -> String,
) -> BatchSummary {
    let all: Vec<&TrialDigest> = entries.iter().collect();
    let (modes, comparison) = summarise_modes(&all);
    let mut by_group: BTreeMap<String, Vec<&TrialDigest>> = BTreeMap::new();
    for e in entries {
        by_group.entry(group_of(&e.scene)).or_default().push(e);
    }
    let groups = by_group
        .into_iter()
        .map(|(group, of)| {
            let scenes = of
                .iter()
                .map(|e| e.scene.as_str())
                .collect::<std::collections::BTreeSet<_>>()
                .len();
            let (modes, comparison) = summarise_modes(&of);
            GroupSummary {
                group,
                scenes,
                modes,
                comparison,
            }
        })
        .collect();
    BatchSummary {
        trials: entries.len(),
        modes,
        comparison,
        groups,
    }
}

fn summarise_modes(entries: &[&TrialDigest]) -> (Vec<ModeSummary>, Option<Comparison>) {
    let mut modes = Vec::new();
    for mode in [LoopMode::Open, LoopMode::Closed] {
        let of: Vec<&TrialDigest> = entries
            .iter()
            .copied()
            .filter(|e| e.loop_mode == mode)
            .collect();
        if !of.is_empty() {
            modes.push(summarise_mode(mode, &of));
        }
    }
    let comparison = (modes.len() == 2).then(|| {
        let (o, c) = (&modes[0], &modes[1]);
        let (z, p) = two_proportion_z(o.held, o.trials, c.held, c.trials);
        let held_by_seed = |mode: LoopMode| -> BTreeMap<(&str, u64), bool> {
            entries
                .iter()
                .filter(|e| e.loop_mode == mode)
                .map(|e| ((e.scene.as_str(), e.seed), e.held))
                .collect()
        };
        let (open, closed) = (held_by_seed(LoopMode::Open), held_by_seed(LoopMode::Closed));
        let (mut b, mut cc, mut pairs) = (0, 0, 0);
        for (k, &h_closed) in &closed {
            if let Some(&h_open) = open.get(k) {
                pairs += 1;
                b += usize::from(h_closed && !h_open);
                cc += usize::from(h_open && !h_closed);
            }
        }
        Comparison {
            difference: c.success_rate - o.success_rate,
            z,
            p_one_sided: p,
            pairs,
            only_closed_held: b,
            only_open_held: cc,
            mcnemar_p_one_sided: mcnemar_exact_one_sided(b, cc),
        }
    });
    (modes, comparison)
}

#[cfg(test)]
mod tests {
    use super::wilson_interval;

    #[test]
    fn the_tests_of_proportions_match_known_values() {
        // 45/50 against 30/50: pooled p = 0.75, se = √(0.75 · 0.25 · 2/50) = 0.0866,
        // z = 0.3 / 0.0866 = 3.464, one-sided p = 2.66e-4.
        let (z, p) = super::two_proportion_z(30, 50, 45, 50);
        assert!(
            (z - 3.4641).abs() < 1e-3 && (p - 2.66e-4).abs() < 1e-5,
            "{z} {p}"
        );
        // McNemar exact: 10 discordant pairs all one way: 2^-10.
        let p = super::mcnemar_exact_one_sided(10, 0);
        assert!((p - 1.0 / 1024.0).abs() < 1e-12, "{p}");
        // 8 of 10: P(X >= 8) = (45 + 10 + 1) / 1024.
        let p = super::mcnemar_exact_one_sided(8, 2);
        assert!((p - 56.0 / 1024.0).abs() < 1e-12, "{p}");
        assert!((super::normal_upper_tail(1.959964) - 0.025).abs() < 1e-6);
    }

    #[test]
    fn wilson_interval_matches_known_values() {
        // 8 of 10: the textbook 95 % Wilson interval is (0.490, 0.943).
        let (lo, hi) = wilson_interval(8, 10, 1.96);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval(0, 20, 1.96);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.1611).abs() < 1e-3, "{hi}");
    }
}

/// One point of a sweep of success rate against positioning error: one σ, one loop mode,
/// over all scenes or one group.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Per-finger positioning σ, mm.
    pub finger_sigma_mm: f64,
    /// The group of scenes (`None`: all of them).
    pub group: Option<String>,
    /// Open or closed loop.
    pub loop_mode: LoopMode,
    /// Trials.
    pub trials: usize,
    /// Trials that held.
    pub held: usize,
    /// held / trials.
    pub success_rate: f64,
    /// 95 % Wilson interval.
    pub ci95: (f64, f64),
    /// Mean |tangential error| at touch and at the squeeze, mm.
    pub mean_tangential_error_mm: (f64, f64),
    /// The push before the squeeze.
    pub pushed: PushSummary,
    /// Agreement of the planned grasp's prediction with the outcome (NaN: none made).
    pub agreement_planned: f64,
    /// Agreement of the prediction at the squeeze with the outcome, over the squeezed
    /// trials (NaN: none).
    pub agreement_at_squeeze: f64,
}

/// A sweep's summary at one σ: the batch summary of its trials, with its groups.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummary {
    /// Per-finger positioning σ, mm.
    pub finger_sigma_mm: f64,
    /// The summary of the trials at this σ.
    pub summary: BatchSummary,
}

/// The summaries of a sweep, one per σ: `by_sigma[k]` the digests of the trials at
/// `sigmas_mm[k]`, the scenes gathered into groups by `group_of` as [`summarise_by`] does.
pub fn sweep_summaries(
    sigmas_mm: &[f64],
    by_sigma: &[Vec<TrialDigest>],
    group_of: impl Fn(&str) -> String,
) -> Vec<SweepSummary> {
    sigmas_mm
        .iter()
        .zip(by_sigma)
        .map(|(&sigma, of)| SweepSummary {
            finger_sigma_mm: sigma,
            summary: summarise_digests(of, &group_of),
        })
        .collect()
}

/// The points of a sweep: for each σ (in order) and loop mode, over all scenes, then per
/// group when there is more than one. Points without trials are left out.
pub fn sweep_points(summaries: &[SweepSummary]) -> Vec<SweepPoint> {
    let point = |sigma: f64, group: Option<&str>, m: &ModeSummary| SweepPoint {
        finger_sigma_mm: sigma,
        group: group.map(str::to_string),
        loop_mode: m.loop_mode,
        trials: m.trials,
        held: m.held,
        success_rate: m.success_rate,
        ci95: m.ci95,
        mean_tangential_error_mm: m.mean_tangential_error_mm,
        pushed: m.pushed,
        agreement_planned: m.confusion.agreement(),
        agreement_at_squeeze: m.confusion_at_squeeze.agreement(),
    };
    let mut points = Vec::new();
    for s in summaries {
        let sigma = s.finger_sigma_mm;
        points.extend(s.summary.modes.iter().map(|m| point(sigma, None, m)));
        if s.summary.groups.len() > 1 {
            for g in &s.summary.groups {
                points.extend(g.modes.iter().map(|m| point(sigma, Some(&g.group), m)));
            }
        }
    }
    points
}
