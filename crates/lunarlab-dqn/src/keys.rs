//! What every configuration table's keys share: the range check that
//! names the key, the value and what is allowed, and serde's test for an
//! option left at its "off" value of 0.

use lunarlab_env::ConfigError;

use crate::DqnError;

/// `Ok` if `ok`, else the error naming `key`, its `value` and `allowed`.
pub(crate) fn check(
    ok: bool,
    key: &str,
    value: impl std::fmt::Display,
    allowed: &'static str,
) -> Result<(), DqnError> {
    if ok {
        Ok(())
    } else {
        Err(DqnError::Config(ConfigError::new(key, value, allowed)))
    }
}

/// Whether an option is 0, its "off" value (then left out of `config.toml`).
pub(crate) fn is_zero(n: &u64) -> bool {
    *n == 0
}
