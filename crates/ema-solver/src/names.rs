//! Names that are almost right: the edit distance, and the nearest of a set of names, for the
//! "did you mean" of every error that names something unknown.
//!
//! Contract: [`edit_distance`] is the Levenshtein distance over characters, and every "did
//! you mean" of the workspace goes through it. [`nearest_name`] is the candidate at the
//! smallest distance, when that distance is at most half the longer name (a likely typo, not
//! an unrelated name); [`nearest_key`] the same for dotted parameter keys, whose last
//! component may be right under the wrong section. A name longer than
//! [`MAX_SUGGESTION_CHARS`] gets no suggestion.

/// Names longer than this get no suggestion: the edit distance is quadratic in the lengths,
/// and no typo of a real name is that long.
pub const MAX_SUGGESTION_CHARS: usize = 200;

/// The Levenshtein distance between `a` and `b`: the fewest insertions, deletions and
/// substitutions of characters that turn one into the other.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = Vec::with_capacity(b.len() + 1);
    for (i, ca) in a.chars().enumerate() {
        current.clear();
        current.push(i + 1);
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != *cb);
            let deletion = previous[j + 1] + 1;
            let insertion = current[j] + 1;
            current.push(substitution.min(deletion).min(insertion));
        }
        core::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

/// The candidate nearest to `name`, when it is a likely typo of it (see the module
/// documentation); the first of several at the same distance.
pub fn nearest_name<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    if name.chars().count() > MAX_SUGGESTION_CHARS {
        return None;
    }
    candidates
        .into_iter()
        .map(|candidate| (edit_distance(name, candidate), candidate))
        .filter(|(d, candidate)| *d <= candidate.chars().count().max(name.chars().count()) / 2)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.to_owned())
}

/// The dotted key (`section.field`) among `candidates` nearest to `key`, when it is a likely
/// typo of it: at most three edits away, or a quarter of the key's length for a long key.
/// The last components are compared too, at one edit more, so that `clearence` and
/// `structure.clearance` find `prsm.clearance`. The first of several at the same distance.
pub fn nearest_key<K: AsRef<str>>(
    key: &str,
    candidates: impl IntoIterator<Item = K>,
) -> Option<String> {
    let length = key.chars().count();
    if length == 0 || length > MAX_SUGGESTION_CHARS {
        return None;
    }
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_owned();
    let field = last(key);
    candidates
        .into_iter()
        .map(|candidate| {
            let candidate = candidate.as_ref();
            let whole = edit_distance(key, candidate);
            let by_field = edit_distance(&field, &last(candidate)) + 1;
            (whole.min(by_field), candidate.to_owned())
        })
        .min_by_key(|(distance, _)| *distance)
        .filter(|(distance, _)| *distance <= 3.max(length / 4))
        .map(|(_, candidate)| candidate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_typos() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
        assert_eq!(
            nearest_name("rod_positon", ["rod_position", "nut_position"]),
            Some("rod_position".into())
        );
        assert_eq!(nearest_name("xyz", ["rod_position"]), None);
        let long = "rod_position".repeat(20);
        assert_eq!(nearest_name(&long, [long.as_str()]), None);
    }

    #[test]
    fn keys_are_matched_whole_or_by_their_last_component() {
        let keys = ["prsm.clearance", "structure.nut_mass", "structure.rod_mass"];
        assert_eq!(
            nearest_key("prsm.clearence", keys).as_deref(),
            Some("prsm.clearance")
        );
        // The right field under no section, or under the wrong one.
        assert_eq!(
            nearest_key("nut_mass", keys).as_deref(),
            Some("structure.nut_mass")
        );
        assert_eq!(
            nearest_key("structure.clearance", keys).as_deref(),
            Some("prsm.clearance")
        );
        assert_eq!(nearest_key("foo", keys), None);
        assert_eq!(nearest_key("", keys), None);
        assert_eq!(nearest_key(&"x".repeat(10_000), keys), None);
        // Three edits are a typo for a short key; four are not.
        assert_eq!(
            nearest_key("prsm.cXXXrance", keys).as_deref(),
            Some("prsm.clearance")
        );
        assert_eq!(nearest_key("prsm.cXXXXance", keys), None);
    }
}
