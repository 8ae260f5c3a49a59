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
/// as every number in a scene is (`1e400` and `inf` read as infinity).
fn number(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) if v.is_infinite() => Err(format!("{} is beyond f64's range", text.trim())),
        _ => Err("not a number".to_string()),
    }
}

/// A number for a flag whose rule is `range` (the scene setting's own, declared once in
/// `traco::scene`), refused at the flag in the rule's words: "2 is not in 0..=1".
pub fn number_in(
    range: std::ops::RangeInclusive<f64>,
) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |text| {
        let v = number(text)?;
        match range.contains(&v) {
            true => Ok(v),
            false => Err(format!("{} is not in {}", text.trim(), rule(&range))),
        }
    }
}

/// A range as its settings' messages write it: `0..=1`, `1e-18..=1e18`.
pub fn rule(range: &std::ops::RangeInclusive<f64>) -> String {
    let short = |v: f64| {
        let s = format!("{v:?}");
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    };
    format!("{}..={}", short(*range.start()), short(*range.end()))
}

/// One of a choice flag's names (`--backend`, `--sampler`, `--progress`), an unknown one
/// answered alike for every such flag: `unknown backend "x" (expected one of cpu, gpu, auto)`.
pub fn choice<T: Copy>(
    what: &str,
    all: &[T],
    name: fn(T) -> &'static str,
    text: &str,
) -> Result<T, String> {
    (all.iter().copied())
        .find(|&t| name(t) == text)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&t| name(t)).collect();
            format!(
                "unknown {what} {text:?} (expected one of {})",
                names.join(", ")
            )
        })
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
        let fraction = number_in(0.0..=1.0);
        assert_eq!(fraction("1"), Ok(1.0));
        assert_eq!(fraction("0"), Ok(0.0));
        assert_eq!(fraction("2"), Err("2 is not in 0..=1".into()));
        assert_eq!(fraction("-1e-300"), Err("-1e-300 is not in 0..=1".into()));
        assert_eq!(fraction("nan"), Err("not a number".into()));
        let exposure = number_in(1e-18..=1e18);
        assert_eq!(exposure("0"), Err("0 is not in 1e-18..=1e18".into()));
        assert_eq!(exposure("1e18"), Ok(1e18));
    }

    #[test]
    fn an_unknown_choice_is_answered_with_the_names() {
        let names = |b: bool| if b { "yes" } else { "no" };
        assert_eq!(choice("answer", &[true, false], names, "no"), Ok(false));
        assert_eq!(
            choice("answer", &[true, false], names, "No"),
            Err("unknown answer \"No\" (expected one of yes, no)".into())
        );
    }
}
