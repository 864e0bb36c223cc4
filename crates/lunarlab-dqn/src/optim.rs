//! Adam (Kingma and Ba 2015, Algorithm 1, in PyTorch's arithmetic order) and
//! the soft target update `theta' <- tau * theta + (1 - tau) * theta'`.

use std::sync::atomic::{AtomicBool, Ordering::*};
use std::sync::Mutex;

use lunarlab_pool::SpinPool;

use crate::KernelPath;

/// Adam's state: first and second moment estimates and the step count.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    /// Step size.
    pub lr: f32,
    /// Decay of the first moment (0.9).
    pub beta1: f32,
    /// Decay of the second moment (0.999).
    pub beta2: f32,
    /// Added to the denominator (1e-8).
    pub eps: f32,
    /// First moment estimate, one per parameter.
    pub m: Vec<f32>,
    /// Second moment estimate, one per parameter.
    pub v: Vec<f32>,
    /// Steps taken so far.
    pub t: u64,
}

impl Adam {
    /// Fresh state for `n` parameters, PyTorch's default betas and eps.
    pub fn new(n: usize, lr: f32) -> Adam {
        Adam {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One step:
    /// `m = b1 m + (1 - b1) g`, `v = b2 v + (1 - b2) g^2`,
    /// `p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)`,
    /// which is the published rule with PyTorch's placement of `eps`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(
            params.len(),
            self.m.len(),
            "Adam state is for another network"
        );
        assert_eq!(grads.len(), params.len(), "one gradient per parameter");
        // No target to update: the rule's `tau` is never read.
        let rule = self.next_rule(0.0);
        rule.apply(params, grads, &mut self.m, &mut self.v, None);
    }

    /// Counts one more step and returns the rule that applies it (with a
    /// soft update by `tau` where the caller passes a target): its
    /// bias-corrected step size `lr / (1 - beta1^t)` and `sqrt(1 - beta2^t)`,
    /// computed in f64.
    fn next_rule(&mut self, tau: f32) -> AdamRule {
        self.t += 1;
        let t = self.t as i32;
        let bias1 = 1.0 - (self.beta1 as f64).powi(t);
        let bias2 = 1.0 - (self.beta2 as f64).powi(t);
        AdamRule {
            b1: self.beta1,
            b2: self.beta2,
            eps: self.eps,
            step_size: (self.lr as f64 / bias1) as f32,
            bias2_sqrt: bias2.sqrt() as f32,
            tau,
        }
    }
}

impl Adam {
    /// [`Adam::step`] on `params`, then [`soft_update`] of `target` towards
    /// the new `params`, in one pass over memory; the same bits as the two
    /// calls in turn.
    pub fn step_and_soft_update(
        &mut self,
        params: &mut [f32],
        grads: &[f32],
        target: &mut [f32],
        tau: f32,
    ) {
        self.step_and_soft_update_on(params, grads, target, tau, None);
    }

    /// [`Adam::step_and_soft_update`] with the parameters split into one
    /// contiguous part per thread of `pool`; the same bits (every operation
    /// is elementwise).
    pub fn step_and_soft_update_on(
        &mut self,
        params: &mut [f32],
        grads: &[f32],
        target: &mut [f32],
        tau: f32,
        pool: Option<&SpinPool>,
    ) {
        assert_eq!(
            params.len(),
            self.m.len(),
            "Adam state is for another network"
        );
        assert_eq!(grads.len(), params.len(), "one gradient per parameter");
        assert_eq!(
            target.len(),
            params.len(),
            "soft update between different networks"
        );
        let rule = self.next_rule(tau);
        let Some(pool) = pool.filter(|p| p.shares() > 1) else {
            rule.apply(params, grads, &mut self.m, &mut self.v, Some(target));
            return;
        };
        // Two parts, cut at a multiple of 16 values. The second thread also
        // owns the whole soft update: the target network is read only by its
        // forward pass, so writing it there keeps its cache lines on that
        // core (on this machine class, writing lines the other core holds
        // cost about 5x writing one's own).
        let n = params.len();
        let cut = (n / 2).next_multiple_of(16).min(n);
        let (p0, p1) = params.split_at_mut(cut);
        let (g0, g1) = grads.split_at(cut);
        let (m0, m1) = self.m.split_at_mut(cut);
        let (v0, v1) = self.v.split_at_mut(cut);
        let (q0, q1) = target.split_at_mut(cut);
        let first = Mutex::new((p0, m0, v0));
        let second = Mutex::new((p1, m1, v1, q0, q1));
        let first_done = AtomicBool::new(false);
        crate::denormal::run_shares(pool, &|share| match share {
            0 => {
                {
                    let mut part = first.lock().unwrap_or_else(|e| e.into_inner());
                    let (p, m, v) = &mut *part;
                    rule.apply(p, g0, m, v, None);
                }
                first_done.store(true, Release);
            }
            1 => {
                let mut part = second.lock().unwrap_or_else(|e| e.into_inner());
                let (p1, m1, v1, q0, q1) = &mut *part;
                rule.apply(p1, g1, m1, v1, Some(q1));
                while !first_done.load(Acquire) {
                    std::hint::spin_loop();
                }
                let first = first.lock().unwrap_or_else(|e| e.into_inner());
                soft_update(q0, &first.0[..], tau);
            }
            _ => {}
        });
    }
}

/// One Adam step's constants, applied element by element.
#[derive(Clone, Copy)]
struct AdamRule {
    b1: f32,
    b2: f32,
    eps: f32,
    step_size: f32,
    bias2_sqrt: f32,
    tau: f32,
}

impl AdamRule {
    /// The step and soft update on slices of equal length; 16 lanes wide on
    /// AVX-512, 8 on AVX2 (the same bits: every operation is elementwise and
    /// rounded as written, with no FMA contraction).
    fn apply(&self, p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], q: Option<&mut [f32]>) {
        self.apply_on(KernelPath::selected(), p, g, m, v, q);
    }

    /// [`AdamRule::apply`] on `path`, which this CPU must support.
    fn apply_on(
        &self,
        path: KernelPath,
        p: &mut [f32],
        g: &[f32],
        m: &mut [f32],
        v: &mut [f32],
        q: Option<&mut [f32]>,
    ) {
        assert!(path.supported(), "the {path} kernels on a CPU without them");
        match path {
            // SAFETY: `path.supported()` (asserted above) detected AVX-512F
            // at run time; the kernel takes slices.
            #[cfg(target_arch = "x86_64")]
            KernelPath::Avx512 => unsafe { self.apply_avx512(p, g, m, v, q) },
            // SAFETY: `path.supported()` detected AVX2 and FMA at run time.
            #[cfg(target_arch = "x86_64")]
            KernelPath::Avx2 => unsafe { self.apply_avx2(p, g, m, v, q) },
            _ => self.apply_portable(p, g, m, v, q),
        }
    }

    /// [`AdamRule::apply_portable`] compiled for AVX-512F, so that the loop
    /// is vectorized 16 lanes wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn apply_avx512(
        &self,
        p: &mut [f32],
        g: &[f32],
        m: &mut [f32],
        v: &mut [f32],
        q: Option<&mut [f32]>,
    ) {
        self.apply_portable(p, g, m, v, q);
    }

    /// [`AdamRule::apply_portable`] compiled for AVX2, 8 lanes wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn apply_avx2(
        &self,
        p: &mut [f32],
        g: &[f32],
        m: &mut [f32],
        v: &mut [f32],
        q: Option<&mut [f32]>,
    ) {
        self.apply_portable(p, g, m, v, q);
    }

    /// The rule itself, one element at a time; inlined into the wrappers
    /// above, where the compiler vectorizes it.
    #[inline(always)]
    fn apply_portable(
        &self,
        p: &mut [f32],
        g: &[f32],
        m: &mut [f32],
        v: &mut [f32],
        q: Option<&mut [f32]>,
    ) {
        let AdamRule {
            b1,
            b2,
            eps,
            step_size,
            bias2_sqrt,
            tau,
        } = *self;
        let keep = 1.0 - tau;
        // After about 17,000 steps `sqrt(1 - b2^t)` rounds to exactly 1 in
        // f32, and dividing by 1 changes no bits: skip that division (one of
        // the two per element, and the divider is what bounds this loop).
        let late = bias2_sqrt == 1.0;
        let adam = |p: &mut f32, g: f32, m: &mut f32, v: &mut f32| {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            let denom = if late {
                v.sqrt() + eps
            } else {
                v.sqrt() / bias2_sqrt + eps
            };
            *p -= step_size * *m / denom;
        };
        match q {
            Some(q) => {
                for ((((p, &g), m), v), q) in p.iter_mut().zip(g).zip(m).zip(v).zip(q) {
                    adam(p, g, m, v);
                    *q = tau * *p + keep * *q;
                }
            }
            None => {
                for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m).zip(v) {
                    adam(p, g, m, v);
                }
            }
        }
    }
}

/// `target <- tau * online + (1 - tau) * target`, element by element.
pub fn soft_update(target: &mut [f32], online: &[f32], tau: f32) {
    assert_eq!(
        target.len(),
        online.len(),
        "soft update between different networks"
    );
    soft_update_on(KernelPath::selected(), target, online, tau);
}

/// [`soft_update`] on `path`, which this CPU must support.
fn soft_update_on(path: KernelPath, target: &mut [f32], online: &[f32], tau: f32) {
    assert!(path.supported(), "the {path} kernels on a CPU without them");
    match path {
        // SAFETY: `path.supported()` (asserted above) detected AVX-512F at
        // run time; the kernel takes slices.
        #[cfg(target_arch = "x86_64")]
        KernelPath::Avx512 => unsafe { soft_update_avx512(target, online, tau) },
        // SAFETY: `path.supported()` detected AVX2 and FMA at run time.
        #[cfg(target_arch = "x86_64")]
        KernelPath::Avx2 => unsafe { soft_update_avx2(target, online, tau) },
        _ => soft_update_portable(target, online, tau),
    }
}

/// [`soft_update_portable`] compiled for AVX-512F, 16 lanes wide.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn soft_update_avx512(target: &mut [f32], online: &[f32], tau: f32) {
    soft_update_portable(target, online, tau);
}

/// [`soft_update_portable`] compiled for AVX2, 8 lanes wide.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn soft_update_avx2(target: &mut [f32], online: &[f32], tau: f32) {
    soft_update_portable(target, online, tau);
}

/// The soft update one element at a time; inlined into the wrappers above.
#[inline(always)]
fn soft_update_portable(target: &mut [f32], online: &[f32], tau: f32) {
    let keep = 1.0 - tau;
    for (t, &o) in target.iter_mut().zip(online) {
        *t = tau * o + keep * *t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::testing::{bits, values, LENGTHS};
    use lunarlab_rng::Generator;

    /// Adam with and without the fused soft update, early (the division by
    /// `sqrt(1 - b2^t)`) and late (skipped), on every path this CPU runs
    /// against the portable implementation.
    #[test]
    fn adam_every_path_same_bits() {
        let mut rng = Generator::from_seed(11);
        for n in LENGTHS {
            let g = values(&mut rng, n);
            let p0 = values(&mut rng, n);
            let m0 = values(&mut rng, n);
            // The second moment is never negative.
            let v0: Vec<f32> = values(&mut rng, n).iter().map(|x| x * x).collect();
            let q0 = values(&mut rng, n);
            for bias2_sqrt in [0.031_6, 1.0] {
                let rule = AdamRule {
                    b1: 0.9,
                    b2: 0.999,
                    eps: 1e-8,
                    step_size: 5e-4,
                    bias2_sqrt,
                    tau: 1e-3,
                };
                for fused in [false, true] {
                    let run = |path: Option<KernelPath>| {
                        let (mut p, mut m, mut v, mut q) =
                            (p0.clone(), m0.clone(), v0.clone(), q0.clone());
                        let q_arg = fused.then_some(&mut q[..]);
                        match path {
                            Some(path) => rule.apply_on(path, &mut p, &g, &mut m, &mut v, q_arg),
                            None => rule.apply_portable(&mut p, &g, &mut m, &mut v, q_arg),
                        }
                        [p, m, v, q].map(|x| bits(&x))
                    };
                    let want = run(None);
                    for path in KernelPath::available() {
                        assert!(
                            run(Some(path)) == want,
                            "{path}: n={n} bias2_sqrt={bias2_sqrt} fused={fused}"
                        );
                    }
                }
            }
        }
    }

    /// The soft update on every path this CPU runs against the portable
    /// implementation.
    #[test]
    fn soft_update_every_path_same_bits() {
        let mut rng = Generator::from_seed(12);
        for n in LENGTHS {
            let online = values(&mut rng, n);
            let target0 = values(&mut rng, n);
            let mut want = target0.clone();
            soft_update_portable(&mut want, &online, 1e-3);
            for path in KernelPath::available() {
                let mut got = target0.clone();
                soft_update_on(path, &mut got, &online, 1e-3);
                assert_eq!(bits(&got), bits(&want), "{path}: n={n}");
            }
        }
    }

    #[test]
    fn adam_matches_the_published_rule() {
        // Three steps on two parameters, computed by hand in f64 from
        // Kingma & Ba's Algorithm 1 (eps added to sqrt(v_hat)).
        let grads = [[0.5f32, -2.0], [0.1, 1.0], [-0.3, 0.0]];
        let mut adam = Adam::new(2, 0.01);
        let mut params = [1.0f32, -1.0];
        let (mut m, mut v, mut p) = ([0.0f64; 2], [0.0f64; 2], [1.0f64, -1.0]);
        for (step, g) in grads.iter().enumerate() {
            adam.step(&mut params, g);
            let t = step as i32 + 1;
            for i in 0..2 {
                let gi = g[i] as f64;
                m[i] = 0.9 * m[i] + 0.1 * gi;
                v[i] = 0.999 * v[i] + 0.001 * gi * gi;
                let m_hat = m[i] / (1.0 - 0.9f64.powi(t));
                let v_hat = v[i] / (1.0 - 0.999f64.powi(t));
                p[i] -= 0.01 * m_hat / (v_hat.sqrt() + 1e-8);
            }
            for i in 0..2 {
                assert!(
                    (params[i] as f64 - p[i]).abs() < 1e-6,
                    "step {t}: {params:?} vs {p:?}"
                );
            }
        }
        assert_eq!(adam.t, 3);
    }

    #[test]
    fn first_adam_step_is_lr_times_sign() {
        let mut adam = Adam::new(3, 1e-3);
        let mut p = [0.0f32, 0.0, 0.0];
        adam.step(&mut p, &[4.0, -0.25, 0.0]);
        assert!((p[0] + 1e-3).abs() < 1e-8);
        assert!((p[1] - 1e-3).abs() < 1e-8);
        assert_eq!(p[2], 0.0);
    }

    #[test]
    fn fused_step_gives_the_same_bits() {
        let grads = [0.3f32, -1.5, 2e-3, 0.0, 7.0];
        let (mut a, mut b) = (Adam::new(5, 5e-4), Adam::new(5, 5e-4));
        let (mut pa, mut pb) = ([0.1f32, -0.2, 0.3, 0.0, 1.0], [0.1f32, -0.2, 0.3, 0.0, 1.0]);
        let (mut ta, mut tb) = ([0.5f32; 5], [0.5f32; 5]);
        for _ in 0..3 {
            a.step(&mut pa, &grads);
            soft_update(&mut ta, &pa, 1e-3);
            b.step_and_soft_update(&mut pb, &grads, &mut tb, 1e-3);
        }
        assert_eq!((pa, ta, a), (pb, tb, b));
    }

    #[test]
    fn soft_update_arithmetic() {
        let mut target = [1.0f32, -2.0, 0.0];
        soft_update(&mut target, &[3.0, 2.0, 1.0], 0.25);
        assert_eq!(target, [1.5, -1.0, 0.25]);
        let mut t = [0.0f32];
        for _ in 0..1000 {
            soft_update(&mut t, &[1.0], 1e-3);
        }
        // 1 - (1 - tau)^1000 = 0.6323...
        assert!((t[0] as f64 - (1.0 - 0.999f64.powi(1000))).abs() < 1e-4);
    }
}
