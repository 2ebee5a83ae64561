//! "Did you mean" suggestions by edit distance.

/// Levenshtein distance between `a` and `b` (unit costs for insertion, deletion and
/// substitution; Wagner and Fischer 1974), counted in chars.
#[must_use]
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate closest to `name`, if it is close enough to be a plausible typo: distance
/// at most `max(1, len/3)` (the rule of thumb rustc uses for its suggestions), 0 for a
/// one-letter name; a difference in case only always counts. Ties go to the name first in
/// alphabetical order (callers pass names in hash order, so the suggestion stays the same
/// from run to run).
#[must_use]
pub fn suggest<'a, I>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    let len = name.chars().count();
    // one-letter names are all one edit apart: only a case difference is a plausible typo
    let limit = if len <= 1 { 0 } else { (len / 3).max(1) };
    let mut best: Option<(usize, &str)> = None;
    for cand in candidates {
        if cand == name {
            continue;
        }
        let d = edit_distance(name, cand);
        // a case-only difference is always worth suggesting
        let d = if cand.eq_ignore_ascii_case(name) { 0 } else { d };
        if d <= limit && best.is_none_or(|(bd, bc)| (d, cand) < (bd, bc)) {
            best = Some((d, cand));
        }
    }
    best.map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_go_to_the_first_name_in_alphabetical_order() {
        assert_eq!(suggest("x3", ["x2", "x1"]).as_deref(), Some("x1"));
        assert_eq!(suggest("x3", ["x1", "x2"]).as_deref(), Some("x1"));
    }

    #[test]
    fn distances() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("x1", "x1"), 0);
        assert_eq!(edit_distance("x1", "x2"), 1);
    }

    #[test]
    fn suggestions() {
        let names = ["x1", "x2", "u", "velocity"];
        assert_eq!(suggest("x3", names), Some("x1".to_string()));
        assert_eq!(suggest("velocty", names), Some("velocity".to_string()));
        assert_eq!(suggest("zzzzzz", names), None);
        assert_eq!(suggest("U", names), Some("u".to_string()));
    }
}
