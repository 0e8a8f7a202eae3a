//! "Did you mean": the closest of the names a message would list, by edit distance, for a
//! misspelt section, key, value or column.

/// The candidate closest to `word` (edit distance counting a swap of neighbours as one edit,
/// ties to the first), where it is close enough to be a slip: at most a third of the longer
/// word's length, and at least 1.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = strsim::osa_distance(word, c);
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    let (d, c) = best?;
    let limit = (word.chars().count().max(c.chars().count()) / 3).max(1);
    (d > 0 && d <= limit).then_some(c)
}

/// `" (did you mean X?)"` where a candidate is close to `word`, else nothing.
pub(crate) fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> String {
    closest(word, candidates).map_or(String::new(), |c| format!(" (did you mean {c}?)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slips_find_their_word_and_strangers_find_none() {
        let keys = ["kp", "kd", "kp1", "law", "sample_steps", "wrap_errors"];
        assert_eq!(closest("kq", keys), Some("kp"));
        assert_eq!(closest("sample_step", keys), Some("sample_steps"));
        assert_eq!(closest("wrap_eror", keys), Some("wrap_errors"));
        assert_eq!(closest("coupling", keys), None);
        assert_eq!(closest("kp", keys), None, "an exact name is not a slip");
        assert_eq!(
            did_you_mean("netwrok", ["network", "control"]),
            " (did you mean network?)"
        );
        assert_eq!(did_you_mean("zzz", ["network"]), "");
    }
}
