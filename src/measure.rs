//! What every timing report needs: the median of repeated runs and the machine they ran on.

/// The median of `v` (sorted in place); NaN-safe through a total order.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The CPU model and core count, for a report's caption.
pub fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    format!(
        "{}, {} cores",
        cpu_model(&info),
        std::thread::available_parallelism().map_or(1, |n| n.get())
    )
}

/// The first processor's model name, with its family, model and whether it has AVX-512 where
/// `/proc/cpuinfo` says: hosts sold under one name ("AMD EPYC") differ by up to 1.5× here, and
/// AVX-512 decides lavapipe's traversal (`--traversal auto`).
fn cpu_model(cpuinfo: &str) -> String {
    let first = cpuinfo.split("\n\n").next().unwrap_or("");
    let field = |name: &str| {
        first.lines().find_map(|l| {
            let (key, value) = l.split_once(':')?;
            (key.trim() == name).then(|| value.trim().to_string())
        })
    };
    let name = field("model name").unwrap_or_else(|| "unknown CPU".into());
    let mut details: Vec<String> = [("family", "cpu family"), ("model", "model")]
        .iter()
        .filter_map(|(label, key)| field(key).map(|v| format!("{label} {v}")))
        .collect();
    if field("flags").is_some_and(|f| f.split_whitespace().any(|x| x == "avx512f")) {
        details.push("AVX-512".into());
    }
    if details.is_empty() {
        name
    } else {
        format!("{name} ({})", details.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::{cpu_model, median};

    #[test]
    fn the_cpu_model_names_family_model_and_avx512() {
        let zen = "processor\t: 0\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\n\
                   flags\t\t: fpu sse2 avx2 avx512f avx512vl\n\nprocessor\t: 1\nmodel\t\t: 9\n";
        assert_eq!(cpu_model(zen), "AMD EPYC (family 26, model 2, AVX-512)");
        // Negative controls: avx512vl alone is not avx512f; no fields, no details.
        let no_f = "model name\t: Xeon\nflags\t: avx2 avx512vl\n";
        assert_eq!(cpu_model(no_f), "Xeon");
        assert_eq!(cpu_model(""), "unknown CPU");
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        // Not the mean: one slow run does not move it.
        assert_eq!(median(&mut [1.0, 1.0, 100.0]), 1.0);
    }
}
