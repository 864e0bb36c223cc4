//! The scalar functions of the policies' squashing, log-probabilities and
//! noise: one software implementation (the `libm` crate) on every CPU and
//! kernel path, so that the same seed trains the same bits everywhere. The
//! system's libm would choose FMA variants of `tanh`, `exp` and `log` at
//! load time on some CPUs and not on others.

use lunarlab_rng::Generator;

/// `tanh(x)`.
pub fn tanh(x: f32) -> f32 {
    libm::tanhf(x)
}

/// `e^x`.
pub fn exp(x: f32) -> f32 {
    libm::expf(x)
}

/// The natural logarithm.
pub fn ln(x: f32) -> f32 {
    libm::logf(x)
}

/// Fills `out` with standard normal draws from `rng`, two per pair of
/// uniforms (Box and Muller 1958), computed in f64 by `libm`.
pub fn normals(rng: &mut Generator, out: &mut [f32]) {
    for pair in out.chunks_mut(2) {
        // 1 - u is in (0, 1]: the logarithm is finite.
        let radius = libm::sqrt(-2.0 * libm::log(1.0 - rng.random()));
        let angle = std::f64::consts::TAU * rng.random();
        pair[0] = (radius * libm::cos(angle)) as f32;
        if let Some(second) = pair.get_mut(1) {
            *second = (radius * libm::sin(angle)) as f32;
        }
    }
}

/// `log(sqrt(2 pi))`, the normal density's constant.
pub const HALF_LN_TAU: f32 = 0.918_938_5;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_have_unit_moments() {
        let mut rng = Generator::from_seed(1);
        let mut z = vec![0.0f32; 200_001];
        normals(&mut rng, &mut z);
        let n = z.len() as f64;
        let mean = z.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = z
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) =
        // 0.0032 for the variance; 5 of them.
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
    }

    #[test]
    fn functions_agree_with_std_to_an_ulp_or_two() {
        for i in -400..=400 {
            let x = i as f32 / 40.0;
            assert!((tanh(x) - x.tanh()).abs() <= 2.0 * f32::EPSILON, "tanh {x}");
            let e = exp(x);
            assert!((e - x.exp()).abs() <= 2.0 * f32::EPSILON * e, "exp {x}");
            if x > 0.0 {
                assert!((ln(x) - x.ln()).abs() <= 2.0 * f32::EPSILON * (1.0 + x.ln().abs()));
            }
        }
        assert_eq!(HALF_LN_TAU, (std::f32::consts::TAU).sqrt().ln());
    }
}
