//! What every configuration table's keys share: the range check that
//! names the key, the value and what is allowed, and serde's test for an
//! option left at its "off" value of 0.

use lunarlab_env::ConfigError;

use crate::DqnError;

/// [`ConfigError::check`] as this crate's error.
pub(crate) fn check(
    ok: bool,
    key: &str,
    value: impl std::fmt::Display,
    allowed: &'static str,
) -> Result<(), DqnError> {
    ConfigError::check(ok, key, value, allowed).map_err(DqnError::Config)
}

/// Whether an option is 0, its "off" value (then left out of `config.toml`).
pub(crate) fn is_zero(n: &u64) -> bool {
    *n == 0
}
