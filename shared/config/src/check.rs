//! The range checks the sections' validations share: each error names the key, the
//! value as TOML writes it, and why.

use crate::ConfigError;

/// A number as TOML writes it (`1.0`, `1e300`, `NaN`).
pub(crate) fn num(v: f64) -> String {
    format!("{v:?}")
}

/// `[x, y, z]` as TOML writes it.
pub(crate) fn vec3(v: &[f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// Checks that `value` is finite and passes `ok`, else names `key` with `why`.
pub(crate) fn check(key: &str, value: f64, ok: bool, why: &str) -> Result<(), ConfigError> {
    if value.is_finite() && ok { Ok(()) } else { Err(ConfigError::invalid(key, num(value), why)) }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value > 0.0, "must be finite and > 0")
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn non_negative(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value >= 0.0, "must be finite and >= 0")
}

/// Checks that every coordinate of `v` is finite.
pub(crate) fn finite3(key: &str, v: &[f64; 3]) -> Result<(), ConfigError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::invalid(key, vec3(v), "every coordinate must be finite"))
    }
}

/// Checks `min <= max` per axis, naming `max_key`.
pub(crate) fn ordered(max_key: &str, min_key: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), ConfigError> {
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        if min[axis] > max[axis] {
            return Err(ConfigError::invalid(
                max_key,
                vec3(max),
                format!(
                    "must be >= {min_key} = {} on every axis ({name}: {:?} < {:?})",
                    vec3(min),
                    max[axis],
                    min[axis]
                ),
            ));
        }
    }
    Ok(())
}

/// Checks a box given by its corners: both finite, `max` ≥ `min` on every axis.
pub(crate) fn corners(min_key: &str, max_key: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), ConfigError> {
    finite3(min_key, min)?;
    finite3(max_key, max)?;
    ordered(max_key, min_key, min, max)
}

/// Checks a rationality level β (`game.beta`, `agent.<i>.beta`): finite, ≥ 0.
pub(crate) fn beta(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value >= 0.0, "the rationality level must be finite and >= 0 (0 plays the prior)")
}

/// Checks an information budget (`game.kl_bits`, `agent.<i>.kl_bits`): finite, ≥ 0 bits.
pub(crate) fn kl_bits(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value >= 0.0, "the information budget must be finite and >= 0 bits (0 plays the prior)")
}

/// Checks a sample count (`game.samples`, `agent.<i>.samples`): 1..=2^32 − 1.
pub(crate) fn samples(key: &str, value: usize) -> Result<(), ConfigError> {
    if value == 0 {
        Err(ConfigError::invalid(key, 0, "a best response needs at least 1 sample"))
    } else if value > brswarm_game::MAX_SAMPLES {
        Err(ConfigError::invalid(key, value, "must be <= 4294967295 (sample indices are 32-bit)"))
    } else {
        Ok(())
    }
}

/// Checks a count ≥ 1; `what` says what it counts.
pub(crate) fn at_least_one(key: &str, value: usize, what: &str) -> Result<(), ConfigError> {
    if value == 0 { Err(ConfigError::invalid(key, 0, format!("must be >= 1 ({what})"))) } else { Ok(()) }
}
