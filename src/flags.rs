//! Values of command-line flags as `traco` and `traco-harness` read them: refused by the
//! flag's own rule, in words, not by the parser's ("invalid digit found in string").

/// The most timed runs a measurement may take, each its full render.
pub const MAX_RUNS: u32 = 1000;

/// A whole number for a flag whose rule is `lo..=hi`, refused by that rule at the flag
/// (`--width 0`, a sign, too many digits), not by the type's range or as the scene's setting.
pub fn whole<T: TryFrom<i128>>(lo: u32, hi: u32) -> impl Fn(&str) -> Result<T, String> + Clone {
    move |text| {
        let rule = format!("{lo}..={hi}");
        let v: i128 = text
            .trim()
            .parse()
            .map_err(|_| format!("not a whole number in {rule}"))?;
        match T::try_from(v) {
            Ok(t) if (lo as i128..=hi as i128).contains(&v) => Ok(t),
            _ => Err(format!("{v} is not in {rule}")),
        }
    }
}

/// A number: "not a number" rather than the parser's "invalid float literal"; a finite one,
/// as every number in a scene is (`1e400` and `inf` read as infinity). Its range is the
/// setting's, checked with the scene's own.
pub fn number(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) if v.is_infinite() => Err(format!("{} is beyond f64's range", text.trim())),
        _ => Err("not a number".to_string()),
    }
}

/// The first item of a list flag that an earlier one equals: measured twice, as two rows.
pub fn twice<T: PartialEq + Copy>(list: &[T]) -> Option<T> {
    (list.iter().enumerate()).find_map(|(i, x)| list[..i].contains(x).then_some(*x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_refused_by_their_rule_in_words() {
        let width = whole::<u32>(1, 16384);
        assert_eq!(width("640"), Ok(640));
        assert_eq!(width("0"), Err("0 is not in 1..=16384".into()));
        assert_eq!(width("-1"), Err("-1 is not in 1..=16384".into()));
        assert_eq!(width("abc"), Err("not a whole number in 1..=16384".into()));
        // Beyond the type, by the rule too (usize's range is not the message).
        let threads = whole::<usize>(1, 1024);
        assert_eq!(
            threads("99999999999999999999"),
            Err("99999999999999999999 is not in 1..=1024".into())
        );
        assert_eq!(number("0.5"), Ok(0.5));
        assert_eq!(number("1e-3"), Ok(1e-3));
        assert_eq!(number("x"), Err("not a number".into()));
        assert_eq!(number("1e400"), Err("1e400 is beyond f64's range".into()));
        assert_eq!(number("-inf"), Err("-inf is beyond f64's range".into()));
        assert_eq!(number("NaN"), Err("not a number".into()));
    }
}
