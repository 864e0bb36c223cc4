//! How much of the heuristics' guidance the environment already gives.
//!
//! Gymnasium's LunarLander reward is itself potential-based shaping: every
//! step it computes
//!
//! ```text
//! phi(s) = -100 sqrt(x^2 + y^2) - 100 sqrt(vx^2 + vy^2) - 100 |theta|
//!          + 10 leg1 + 10 leg2
//! ```
//!
//! and rewards `phi(s') - phi(s)`, minus the engine costs (a terminal step's
//! reward is replaced by -100 or +100). It already pays for moving towards
//! the pad, slowing down and straightening up. The paper's vanishing
//! heuristic (`-h(s, s')`, a weighted squared distance and tilt of `s'`)
//! and HuRL's `gamma h(s')` (a value fitted on features of the same
//! magnitudes) are meant to add guidance on top of that. If a heuristic
//! term is, transition by transition, mostly an affine function of
//! `delta phi = phi(s') - phi(s)`, then adding it only rescales a signal
//! the agent already had; this module measures how much of each term is
//! explained that way, by the R^2 of an ordinary least-squares fit on
//! `delta phi` (with intercept), and, as a second reading, on the level
//! `phi(s')`, since both heuristics are functions of the next state alone.
//!
//! The transitions come from two behaviours on the real environment,
//! gymnasium's landing controller (the states a good pilot visits) and
//! uniformly random actions (the states an untrained agent visits), on
//! reset seeds from [`lunarlab_env::seeds::OVERLAP_SEED_BASE`] = 2^37: away from the training
//! seeds (below 2^32), the heuristic value's fitting seeds (2^38), the
//! validation seeds (2^39) and the test seeds (2^40), so neither the fitted
//! `h` nor any reported score has seen these episodes.

use lunarlab_env::seeds::RANDOM_POLICY_SEED_OFFSET;
use lunarlab_env::{BaselinePolicy, EnvError, LunarLander, LunarLanderConfig, Observation, Policy};
use serde::{Deserialize, Serialize};

use crate::linalg::solve;
use crate::{HeuristicConfig, HeuristicValue, Shaping, ShapingMode};

/// The four terms of gymnasium's shaping potential, whose sum is
/// [`gym_potential`]: `[-100 * distance to the pad, -100 * speed, -100 *
/// |tilt|, 10 per leg in contact]` (legs are `obs[6]` and `obs[7]`).
pub fn gym_potential_terms(obs: &Observation) -> [f64; 4] {
    let f = |i: usize| f64::from(obs[i]);
    [
        -100.0 * (f(0) * f(0) + f(1) * f(1)).sqrt(),
        -100.0 * (f(2) * f(2) + f(3) * f(3)).sqrt(),
        -100.0 * f(4).abs(),
        10.0 * f(6) + 10.0 * f(7),
    ]
}

/// Gymnasium's shaping potential `phi(s)` of an observation: `-100 *
/// distance to the pad - 100 * speed - 100 * |tilt| + 10 per leg in
/// contact`. Computed in f64 on the f32 observation, so it differs from the
/// environment's own, taken on the f64 state before rounding, by about
/// 1e-5.
pub fn gym_potential(obs: &Observation) -> f64 {
    gym_potential_terms(obs).iter().sum()
}

/// `delta phi = phi(s') - phi(s)`: the environment's reward for a
/// non-terminal step before its engine costs.
pub fn gym_shaping_difference(state: &Observation, next_state: &Observation) -> f64 {
    gym_potential(next_state) - gym_potential(state)
}

/// Who flies the lander while transitions are collected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Behaviour {
    /// Gymnasium's landing controller ([`BaselinePolicy::heuristic`]).
    Controller,
    /// Uniform discrete actions ([`BaselinePolicy::random`]), episode `i`'s
    /// stream seeded with its reset seed plus [`RANDOM_POLICY_SEED_OFFSET`],
    /// the repository's convention, so it is fixed and independent of the
    /// environment's stream.
    Random,
}

impl Behaviour {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Behaviour::Controller => "controller",
            Behaviour::Random => "random",
        }
    }

    fn policy(self, reset_seed: u64) -> BaselinePolicy {
        match self {
            Behaviour::Controller => BaselinePolicy::heuristic(false),
            Behaviour::Random => {
                BaselinePolicy::random(reset_seed + RANDOM_POLICY_SEED_OFFSET, false)
            }
        }
    }
}

/// One transition `s -> s'` and the terms compared on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Who chose the action.
    pub behaviour: Behaviour,
    /// `phi(s') - phi(s)` ([`gym_shaping_difference`]).
    pub delta_phi: f64,
    /// `phi(s')` ([`gym_potential`]).
    pub phi_next: f64,
    /// The four terms of `phi(s')` ([`gym_potential_terms`]).
    pub phi_terms_next: [f64; 4],
    /// What the paper's vanishing heuristic adds to the reward, paper-literal
    /// constants ([`HeuristicConfig::paper`]) at weight 1: `-h(s, s')`.
    pub paper: f64,
    /// What HuRL adds at weight `1 - lambda = 1`: `gamma h(s')`, 0 when `s'`
    /// is terminal.
    pub hurl: f64,
    /// The fitted heuristic value `h(s')` itself (also on terminal `s'`).
    pub h_next: f64,
    /// The environment's reward.
    pub reward: f64,
    /// `s'` is terminal.
    pub terminated: bool,
}

/// Runs `episodes` episodes of `behaviour` in an environment of `env`, reset
/// with seeds `seed_base, seed_base + 1, ...`, and scores each transition
/// with the paper's heuristic and with HuRL's term for `value` and `gamma`.
/// The terms are what [`Shaping::shape`] adds to the reward (shaped minus
/// raw), so they are the crate's own, not a re-derivation.
pub fn collect_transitions(
    env: LunarLanderConfig,
    behaviour: Behaviour,
    seed_base: u64,
    episodes: u64,
    value: HeuristicValue,
    gamma: f64,
) -> Result<Vec<Transition>, EnvError> {
    let paper = Shaping::new(HeuristicConfig::paper()).expect("the paper's constants are valid");
    let hurl = Shaping::new(HeuristicConfig {
        mode: ShapingMode::Hurl,
        ..HeuristicConfig::default()
    })
    .expect("the default HuRL constants are valid")
    .with_value(value);
    let mut lander = LunarLander::new(env)?;
    let mut out = Vec::new();
    for episode in 0..episodes {
        let seed = seed_base + episode;
        let mut pilot = behaviour.policy(seed);
        let mut obs = lander.reset(Some(seed));
        loop {
            let step = lander.step(pilot.act(&obs))?;
            let (s, next, r, done) = (&obs, &step.obs, step.reward, step.terminated);
            out.push(Transition {
                behaviour,
                delta_phi: gym_shaping_difference(s, next),
                phi_next: gym_potential(next),
                phi_terms_next: gym_potential_terms(next),
                paper: paper.shape(r, s, next, done, gamma, 1.0) - r,
                hurl: hurl.shape(r, s, next, done, gamma, 1.0) - r,
                h_next: value.at(next),
                reward: r,
                terminated: done,
            });
            if step.done() {
                break;
            }
            obs = step.obs;
        }
    }
    Ok(out)
}

/// An ordinary least-squares fit `y = intercept + slope * x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearFit {
    /// Number of points.
    pub n: usize,
    /// Fraction of the variance of `y` the fit explains, in [0, 1]; with an
    /// intercept it is the squared Pearson correlation. NaN when `x` or `y`
    /// does not vary (or `n < 2`).
    pub r2: f64,
    /// Pearson correlation of `x` and `y`, in [-1, 1] (NaN as for `r2`).
    pub pearson: f64,
    /// Slope of the fit (NaN when `x` does not vary).
    pub slope: f64,
    /// Intercept of the fit (NaN when `x` does not vary).
    pub intercept: f64,
}

/// Fits `y` on `x` by ordinary least squares with an intercept, in two
/// passes (means first, then centred sums) so large offsets cost no
/// precision. Panics if the lengths differ.
pub fn linear_fit(x: &[f64], y: &[f64]) -> LinearFit {
    assert_eq!(x.len(), y.len(), "x and y must have the same length");
    let n = x.len();
    if n < 2 {
        return LinearFit {
            n,
            r2: f64::NAN,
            pearson: f64::NAN,
            slope: f64::NAN,
            intercept: f64::NAN,
        };
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
    let (mx, my) = (mean(x), mean(y));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let (slope, intercept) = if sxx > 0.0 {
        (sxy / sxx, my - sxy / sxx * mx)
    } else {
        (f64::NAN, f64::NAN)
    };
    let pearson = if sxx > 0.0 && syy > 0.0 {
        (sxy / (sxx.sqrt() * syy.sqrt())).clamp(-1.0, 1.0)
    } else {
        f64::NAN
    };
    LinearFit {
        n,
        r2: pearson * pearson,
        pearson,
        slope,
        intercept,
    }
}

/// An ordinary least-squares fit of `y` on several regressors and an
/// intercept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultipleFit {
    /// Number of points.
    pub n: usize,
    /// Fraction of the variance of `y` the fit explains, `1 - SSR / SST`,
    /// in [0, 1]. NaN when `y` does not vary or there are no more points
    /// than coefficients.
    pub r2: f64,
    /// The intercept, then one coefficient per regressor.
    pub coefficients: Vec<f64>,
}

/// Fits `y = c0 + c1 x1 + ... + cK xK` by least squares, on centred
/// normal equations solved by Gaussian elimination with partial pivoting
/// (a tiny ridge keeps the system regular when a regressor does not vary;
/// that regressor then gets coefficient 0). Panics if the lengths differ.
pub fn multiple_fit<const K: usize>(x: &[[f64; K]], y: &[f64]) -> MultipleFit {
    assert_eq!(x.len(), y.len(), "x and y must have the same length");
    let n = x.len();
    if n <= K + 1 {
        return MultipleFit {
            n,
            r2: f64::NAN,
            coefficients: vec![f64::NAN; K + 1],
        };
    }
    let my = y.iter().sum::<f64>() / n as f64;
    let mut mx = [0.0; K];
    for row in x {
        for (m, v) in mx.iter_mut().zip(row) {
            *m += v / n as f64;
        }
    }
    let mut gram = [[0.0; K]; K];
    let mut rhs = [0.0; K];
    let mut sst = 0.0;
    for (row, yi) in x.iter().zip(y) {
        let d: [f64; K] = std::array::from_fn(|i| row[i] - mx[i]);
        let dy = yi - my;
        sst += dy * dy;
        for i in 0..K {
            rhs[i] += d[i] * dy;
            for j in 0..K {
                gram[i][j] += d[i] * d[j];
            }
        }
    }
    let scale = (0..K).map(|i| gram[i][i]).fold(0.0, f64::max).max(1.0);
    for (i, row) in gram.iter_mut().enumerate() {
        row[i] += 1e-12 * scale;
    }
    let beta = solve(gram, rhs);
    let mut ssr = 0.0;
    for (row, yi) in x.iter().zip(y) {
        let fitted = my + (0..K).map(|i| beta[i] * (row[i] - mx[i])).sum::<f64>();
        ssr += (yi - fitted).powi(2);
    }
    let intercept = my - (0..K).map(|i| beta[i] * mx[i]).sum::<f64>();
    let r2 = if sst > 0.0 {
        (1.0 - ssr / sst).clamp(0.0, 1.0)
    } else {
        f64::NAN
    };
    MultipleFit {
        n,
        r2,
        coefficients: std::iter::once(intercept).chain(beta).collect(),
    }
}

/// One heuristic term regressed on the environment's shaping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermOverlap {
    /// The term fitted on `delta phi = phi(s') - phi(s)`: how much of it
    /// the environment's per-step reward already carries.
    pub on_delta_phi: LinearFit,
    /// The term fitted on `phi(s')`: how much of it is the environment's
    /// potential itself, rescaled.
    pub on_phi_next: LinearFit,
    /// The term fitted on the four terms of `phi(s')` as separate
    /// regressors (distance, speed, tilt, legs; coefficients in that
    /// order): how much of it is the quantities the environment's potential
    /// rewards, with any weights. Never below the R^2 on `phi(s')`.
    pub on_phi_terms_next: MultipleFit,
}

impl TermOverlap {
    fn of(transitions: &[&Transition], term: impl Fn(&Transition) -> f64) -> TermOverlap {
        let y: Vec<f64> = transitions.iter().map(|t| term(t)).collect();
        let dphi: Vec<f64> = transitions.iter().map(|t| t.delta_phi).collect();
        let phi: Vec<f64> = transitions.iter().map(|t| t.phi_next).collect();
        let terms: Vec<[f64; 4]> = transitions.iter().map(|t| t.phi_terms_next).collect();
        TermOverlap {
            on_delta_phi: linear_fit(&dphi, &y),
            on_phi_next: linear_fit(&phi, &y),
            on_phi_terms_next: multiple_fit(&terms, &y),
        }
    }
}

/// The overlap measured on one set of transitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceOverlap {
    /// `controller`, `random` or `pooled`.
    pub source: String,
    /// Episodes behind these transitions.
    pub episodes: u64,
    /// Transitions.
    pub n: usize,
    /// The paper's `-h(s, s')` at weight 1.
    pub paper: TermOverlap,
    /// HuRL's `gamma h(s')` (0 on terminal `s'`) at weight 1.
    pub hurl: TermOverlap,
    /// The fitted `h(s')` itself.
    pub h_next: TermOverlap,
}

impl SourceOverlap {
    /// Fits every term on `transitions`.
    pub fn measure(source: &str, episodes: u64, transitions: &[&Transition]) -> SourceOverlap {
        SourceOverlap {
            source: source.to_string(),
            episodes,
            n: transitions.len(),
            paper: TermOverlap::of(transitions, |t| t.paper),
            hurl: TermOverlap::of(transitions, |t| t.hurl),
            h_next: TermOverlap::of(transitions, |t| t.h_next),
        }
    }
}

/// The whole measurement: per behaviour and pooled, with what produced it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverlapReport {
    /// The environment measured in.
    pub env: LunarLanderConfig,
    /// Discount of HuRL's term and of the fitted value.
    pub gamma: f64,
    /// Reset seed of each behaviour's first episode.
    pub seed_base: u64,
    /// Episodes per behaviour.
    pub episodes_per_source: u64,
    /// `controller`, `random`, then `pooled` (both together).
    pub sources: Vec<SourceOverlap>,
}

/// Fits HuRL's heuristic value on `env` (as training does:
/// [`HeuristicValue::fit`] with `gamma`), collects `episodes` episodes of
/// each [`Behaviour`] from reset seed `seed_base`, and fits each term on
/// the environment's shaping per behaviour and pooled.
pub fn measure_overlap(
    env: LunarLanderConfig,
    gamma: f64,
    seed_base: u64,
    episodes: u64,
) -> Result<OverlapReport, EnvError> {
    let value = HeuristicValue::fit(env, gamma)?;
    let mut all = Vec::new();
    let mut sources = Vec::new();
    for behaviour in [Behaviour::Controller, Behaviour::Random] {
        let transitions = collect_transitions(env, behaviour, seed_base, episodes, value, gamma)?;
        let refs: Vec<&Transition> = transitions.iter().collect();
        sources.push(SourceOverlap::measure(behaviour.name(), episodes, &refs));
        all.extend(transitions);
    }
    let refs: Vec<&Transition> = all.iter().collect();
    sources.push(SourceOverlap::measure("pooled", 2 * episodes, &refs));
    Ok(OverlapReport {
        env,
        gamma,
        seed_base,
        episodes_per_source: episodes,
        sources,
    })
}

impl OverlapReport {
    /// A markdown table: one row per source and term, R^2 and Pearson r on
    /// `delta phi` and on `phi(s')`, and R^2 on the four terms of `phi(s')`.
    pub fn markdown(&self) -> String {
        let mut out = String::from(
            "| source | episodes | n | term | R² on Δφ | r on Δφ | R² on φ(s') | r on φ(s') \
             | R² on φ(s')'s 4 terms |\n\
             |---|---:|---:|---|---:|---:|---:|---:|---:|\n",
        );
        for s in &self.sources {
            let terms = [
                ("paper −h(s,s')", &s.paper),
                ("HuRL γh(s')", &s.hurl),
                ("h(s')", &s.h_next),
            ];
            for (name, t) in terms {
                out.push_str(&format!(
                    "| {} | {} | {} | {} | {:.3} | {:+.3} | {:.3} | {:+.3} | {:.3} |\n",
                    s.source,
                    s.episodes,
                    s.n,
                    name,
                    t.on_delta_phi.r2,
                    t.on_delta_phi.pearson,
                    t.on_phi_next.r2,
                    t.on_phi_next.pearson,
                    t.on_phi_terms_next.r2,
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lunarlab_env::seeds::OVERLAP_SEED_BASE;

    #[test]
    fn an_exact_line_is_fully_explained() {
        let x: Vec<f64> = (0..20).map(|i| i as f64 * 0.37 - 2.0).collect();
        let y: Vec<f64> = x.iter().map(|x| 2.0 * x + 1.0).collect();
        let fit = linear_fit(&x, &y);
        assert_eq!(fit.n, 20);
        assert!((fit.r2 - 1.0).abs() < 1e-12, "{fit:?}");
        assert!((fit.pearson - 1.0).abs() < 1e-12, "{fit:?}");
        assert!((fit.slope - 2.0).abs() < 1e-12, "{fit:?}");
        assert!((fit.intercept - 1.0).abs() < 1e-12, "{fit:?}");
        let down: Vec<f64> = x.iter().map(|x| 5.0 - 3.0 * x).collect();
        let fit = linear_fit(&x, &down);
        assert!((fit.r2 - 1.0).abs() < 1e-12 && (fit.pearson + 1.0).abs() < 1e-12);
    }

    #[test]
    fn several_regressors_are_recovered_exactly() {
        let mut noise = uniform(3);
        let x: Vec<[f64; 3]> = (0..200)
            .map(|_| [noise() * 10.0 - 5.0, noise() * 100.0, noise()])
            .collect();
        let y: Vec<f64> = x.iter().map(|r| 4.0 + 2.0 * r[0] - 0.5 * r[1]).collect();
        let fit = multiple_fit(&x, &y);
        assert!((fit.r2 - 1.0).abs() < 1e-9, "{fit:?}");
        for (got, want) in fit.coefficients.iter().zip([4.0, 2.0, -0.5, 0.0]) {
            assert!((got - want).abs() < 1e-6, "{fit:?}");
        }
        // One regressor alone reproduces the simple fit.
        let one: Vec<[f64; 1]> = x.iter().map(|r| [r[0]]).collect();
        let xs: Vec<f64> = x.iter().map(|r| r[0]).collect();
        let (multi, simple) = (multiple_fit(&one, &y), linear_fit(&xs, &y));
        assert!((multi.r2 - simple.r2).abs() < 1e-9);
        assert!((multi.coefficients[1] - simple.slope).abs() < 1e-9);
        // Noise on unrelated regressors explains almost nothing.
        let unrelated: Vec<f64> = (0..200).map(|_| noise()).collect();
        assert!(multiple_fit(&x, &unrelated).r2 < 0.1);
    }

    #[test]
    fn unrelated_data_is_not_explained() {
        // Two independent uniform streams.
        let (mut rx, mut ry) = (uniform(1), uniform(2));
        let x: Vec<f64> = (0..5000).map(|_| rx()).collect();
        let y: Vec<f64> = (0..5000).map(|_| ry()).collect();
        let fit = linear_fit(&x, &y);
        // For independent data n R^2 is about chi^2(1): below 0.002 here
        // with probability well over 99 %.
        assert!(fit.r2 < 2e-3, "{fit:?}");
        // A pattern with zero linear correlation: y = x^2 on a symmetric x.
        let sym: Vec<f64> = (-50..=50).map(f64::from).collect();
        let sq: Vec<f64> = sym.iter().map(|x| x * x).collect();
        assert!(linear_fit(&sym, &sq).r2 < 1e-12);
        // Nothing to explain, or nothing to explain it with.
        assert!(linear_fit(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).r2.is_nan());
        assert!(linear_fit(&[1.0, 2.0, 3.0], &[4.0, 4.0, 4.0]).r2.is_nan());
    }

    /// Uniform [0, 1) draws from splitmix64 seeded with `seed`.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn the_shaping_difference_matches_a_hand_computation() {
        let s: Observation = [0.3, 0.4, -0.6, 0.8, -0.2, 0.05, 0.0, 0.0];
        let next: Observation = [0.0, 0.0, 0.0, 0.0, 0.1, -0.3, 1.0, 1.0];
        // phi(s) = -100 * 0.5 - 100 * 1.0 - 100 * 0.2 = -170;
        // phi(s') = -100 * 0.1 + 10 + 10 = 10.
        let want = 10.0 - (-170.0);
        let got = gym_shaping_difference(&s, &next);
        assert!((got - want).abs() < 1e-4, "{got}");
        assert!((gym_potential(&s) + 170.0).abs() < 1e-4);
        assert!((gym_potential(&next) - 10.0).abs() < 1e-5);
        let terms = gym_potential_terms(&s);
        for (got, want) in terms.iter().zip([-50.0, -100.0, -20.0, 0.0]) {
            assert!((got - want).abs() < 1e-4, "{terms:?}");
        }
    }

    #[test]
    fn the_shaping_difference_is_the_environments_reward_before_engine_costs() {
        let mut lander = LunarLander::new(LunarLanderConfig::default()).unwrap();
        let mut pilot = BaselinePolicy::random(7, false);
        let mut obs = lander.reset(Some(OVERLAP_SEED_BASE));
        let mut checked = 0;
        loop {
            let step = lander.step(pilot.act(&obs)).unwrap();
            if !step.terminated {
                let costs = 0.30 * step.main_power + 0.03 * step.side_power;
                let mine = gym_shaping_difference(&obs, &step.obs) - costs;
                // f32 observation against the f64 state: within 1e-3.
                assert!(
                    (mine - step.reward).abs() < 1e-3,
                    "{mine} vs {}",
                    step.reward
                );
                checked += 1;
            }
            if step.done() {
                break;
            }
            obs = step.obs;
        }
        assert!(checked > 20, "{checked}");
    }

    #[test]
    fn a_small_real_collection_gives_fractions_of_variance() {
        let env = LunarLanderConfig::default();
        let report = measure_overlap(env, 0.99, OVERLAP_SEED_BASE, 3).unwrap();
        assert_eq!(report.sources.len(), 3);
        let names: Vec<&str> = report.sources.iter().map(|s| s.source.as_str()).collect();
        assert_eq!(names, ["controller", "random", "pooled"]);
        assert_eq!(
            report.sources[2].n,
            report.sources[0].n + report.sources[1].n
        );
        for s in &report.sources {
            assert!(s.n > 3 * 20, "{}: {}", s.source, s.n);
            for t in [&s.paper, &s.hurl, &s.h_next] {
                for fit in [&t.on_delta_phi, &t.on_phi_next] {
                    assert_eq!(fit.n, s.n);
                    assert!((0.0..=1.0).contains(&fit.r2), "{}: {fit:?}", s.source);
                    assert!((-1.0..=1.0).contains(&fit.pearson), "{fit:?}");
                    assert!((fit.r2 - fit.pearson * fit.pearson).abs() < 1e-12);
                    assert!(fit.slope.is_finite() && fit.intercept.is_finite());
                }
                let all = &t.on_phi_terms_next;
                assert!((0.0..=1.0).contains(&all.r2), "{}: {all:?}", s.source);
                assert!(all.r2 >= t.on_phi_next.r2 - 1e-9, "{all:?} vs {t:?}");
                assert!(all.coefficients.iter().all(|c| c.is_finite()));
            }
        }
        let table = report.markdown();
        assert_eq!(table.lines().count(), 2 + 3 * 3, "{table}");
        assert!(!table.contains("NaN"), "{table}");
    }

    #[test]
    fn the_terms_are_the_crates_own_shaping() {
        let env = LunarLanderConfig::default();
        let value = HeuristicValue::fit(env, 0.99).unwrap();
        let paper = Shaping::new(HeuristicConfig::paper()).unwrap();
        let runs =
            collect_transitions(env, Behaviour::Random, OVERLAP_SEED_BASE, 1, value, 0.99).unwrap();
        let last = runs.last().unwrap();
        assert!(last.terminated || runs.len() == 1000);
        for t in &runs {
            assert_eq!(t.behaviour, Behaviour::Random);
            // The paper's term is -h(s') <= 0; HuRL's is gamma h(s') off
            // terminal states and 0 on them.
            assert!(t.paper <= 0.0);
            if t.terminated {
                assert_eq!(t.hurl, 0.0);
            } else {
                assert!((t.hurl - 0.99 * t.h_next).abs() < 1e-9);
            }
        }
        // Replay the first transition and recompute its terms from s'.
        let first = &runs[0];
        let mut lander = LunarLander::new(env).unwrap();
        let obs = lander.reset(Some(OVERLAP_SEED_BASE));
        let mut pilot =
            BaselinePolicy::random(OVERLAP_SEED_BASE + RANDOM_POLICY_SEED_OFFSET, false);
        let step = lander.step(pilot.act(&obs)).unwrap();
        assert!((first.paper + paper.scaled_phi(&step.obs)).abs() < 1e-12);
        assert!((first.delta_phi - gym_shaping_difference(&obs, &step.obs)).abs() < 1e-12);
    }

    #[test]
    fn the_report_serialises() {
        fn serialisable<T: Serialize + for<'de> Deserialize<'de>>() {}
        serialisable::<OverlapReport>();
        serialisable::<Transition>();
    }
}
