//! Value checks shared by every configuration section's `validate`: one wording everywhere,
//! the key named in full (`section.key`) so the message says what to fix.

/// `v` must be finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be a positive number"))
    }
}

/// `v` must be finite and ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be a number ≥ 0"))
    }
}

/// `v` must lie in [0, 1].
pub fn fraction(key: &str, v: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be a fraction in [0, 1]"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_the_key_and_refuses_nan() {
        assert!(positive("a.b", 1.0).is_ok() && non_negative("a.b", 0.0).is_ok());
        assert!(fraction("a.b", 0.0).is_ok() && fraction("a.b", 1.0).is_ok());
        for e in [
            positive("plan.alpha", 0.0),
            positive("plan.alpha", f64::NAN),
            non_negative("plan.alpha", -1.0),
            non_negative("plan.alpha", f64::INFINITY),
            fraction("plan.alpha", 1.5),
            fraction("plan.alpha", f64::NAN),
        ] {
            assert!(e.unwrap_err().starts_with("plan.alpha = "));
        }
    }
}
