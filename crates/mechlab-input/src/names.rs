//! Names a user may have misspelt: the candidates, closest first.

/// Levenshtein distance (in characters), for "did you mean" hints.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != *cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

/// How many candidates a message lists.
pub const MAX_LISTED_NAMES: usize = 10;

/// The `candidates` by edit distance from `name`, closest first (ties in their
/// given order), at most [`MAX_LISTED_NAMES`] of them.
pub fn closest_first<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut scored: Vec<(usize, usize, &str)> = candidates
        .into_iter()
        .enumerate()
        .map(|(i, c)| (edit_distance(name, c), i, c))
        .collect();
    scored.sort_unstable();
    scored.dedup_by(|a, b| a.2 == b.2);
    scored.into_iter().take(MAX_LISTED_NAMES).map(|(_, _, c)| c).collect()
}

/// "its links, closest first: a, b, c" (with "(N in all)" when not all are listed);
/// `what` is the plural noun.
pub fn listed_closest<'a>(name: &str, what: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let all: Vec<&str> = candidates.into_iter().collect();
    let closest = closest_first(name, all.iter().copied());
    if closest.is_empty() {
        return format!("there are no {what}");
    }
    let more = if closest.len() < all.len() {
        format!(" ({} in all)", all.len())
    } else {
        String::new()
    };
    format!("its {what}, closest first: {}{more}", closest.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_listed_by_edit_distance() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        let links = ["base", "left_gripper", "left_hand", "right_gripper", "head"];
        assert_eq!(
            closest_first("left_griper", links),
            ["left_gripper", "right_gripper", "left_hand", "base", "head"]
        );
        assert_eq!(
            listed_closest("hed", "links", ["base", "head"]),
            "its links, closest first: head, base"
        );
        let many: Vec<String> = (0..12).map(|i| format!("l{i}")).collect();
        let text = listed_closest("l11", "links", many.iter().map(String::as_str));
        assert!(
            text.starts_with("its links, closest first: l11, l1, l10, l0,"),
            "{text}"
        );
        assert!(text.ends_with("(12 in all)"), "{text}");
    }
}
