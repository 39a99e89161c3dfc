//! Rust identifiers for joint and frame names: deterministic, unique.

use std::collections::BTreeSet;

/// `SCREAMING_SNAKE` constant names for `names`, in order, made unique by
/// a numeric suffix where two names sanitise alike.
pub fn const_idents(names: &[&str]) -> Vec<String> {
    unique(names.iter().map(|n| sanitize(n).to_uppercase()).collect())
}

/// `snake_case` function-name suffixes for `names`, in order, unique.
pub fn fn_suffixes(names: &[&str]) -> Vec<String> {
    unique(names.iter().map(|n| sanitize(n).to_lowercase()).collect())
}

fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    if s == "_" {
        s.push('_');
    }
    s
}

fn unique(raw: Vec<String>) -> Vec<String> {
    let mut seen = BTreeSet::new();
    raw.into_iter()
        .map(|base| {
            let mut name = base.clone();
            let mut k = 2;
            while !seen.insert(name.clone()) {
                name = format!("{base}_{k}");
                k += 1;
            }
            name
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_valid_and_unique() {
        let n = const_idents(&["l-knee", "l_knee", "2nd", "a.b"]);
        assert_eq!(n, vec!["L_KNEE", "L_KNEE_2", "_2ND", "A_B"]);
        assert_eq!(fn_suffixes(&["LeftSole", "leftsole"]), vec!["leftsole", "leftsole_2"]);
    }
}
