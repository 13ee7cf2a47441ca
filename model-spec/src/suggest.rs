//! "Did you mean ...?" suggestions for misspelt keys and names.
//!
//! The distance is the optimal-string-alignment edit distance (insertions, deletions,
//! substitutions and swaps of two neighbouring characters all cost 1), compared without
//! regard to case and with `-` treated as `_`.

/// The candidate closest to `word`, if it is close enough to be a plausible typo: no edit for a
/// single character (only a change of case), at most one edit for words of up to four
/// characters, at most two for up to eight, else three.
pub fn closest<'c>(word: &str, candidates: &[&'c str]) -> Option<&'c str> {
    let norm = |s: &str| -> Vec<char> {
        s.chars()
            .map(|c| {
                if c == '-' {
                    '_'
                } else {
                    c.to_ascii_lowercase()
                }
            })
            .collect()
    };
    let w = norm(word);
    // Very long words are not typos of short keys; this also bounds the work.
    if w.len() > 64 {
        return None;
    }
    let limit = match w.len() {
        0..=1 => 0,
        2..=4 => 1,
        5..=8 => 2,
        _ => 3,
    };
    candidates
        .iter()
        .map(|&c| (distance(&w, &norm(c)), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Optimal-string-alignment distance between `a` and `b`.
pub(crate) fn distance(a: &[char], b: &[char]) -> usize {
    let (n, m) = (a.len(), b.len());
    // rows[i][j]: distance between a[..i] and b[..j].
    let mut rows = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in rows.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in rows[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (rows[i - 1][j] + 1)
                .min(rows[i][j - 1] + 1)
                .min(rows[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(rows[i - 2][j - 2] + 1);
            }
            rows[i][j] = d;
        }
    }
    rows[n][m]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(a: &str, b: &str) -> usize {
        distance(
            &a.chars().collect::<Vec<_>>(),
            &b.chars().collect::<Vec<_>>(),
        )
    }

    #[test]
    fn distances() {
        assert_eq!(d("", ""), 0);
        assert_eq!(d("abc", ""), 3);
        assert_eq!(d("densty", "density"), 1);
        assert_eq!(d("desnity", "density"), 1);
        assert_eq!(d("kitten", "sitting"), 3);
    }

    #[test]
    fn suggests_close_keys_only() {
        let keys = ["name", "size", "offset", "density", "stiffness", "modes"];
        assert_eq!(closest("densty", &keys), Some("density"));
        assert_eq!(closest("Density", &keys), Some("density"));
        assert_eq!(closest("mode", &keys), Some("modes"));
        assert_eq!(closest("stifness", &keys), Some("stiffness"));
        assert_eq!(closest("colour", &keys), None);
        assert_eq!(closest("x", &keys), None);
        assert_eq!(closest("x", &["k", "alpha"]), None);
        assert_eq!(closest("K", &["k", "alpha"]), Some("k"));
    }

    #[test]
    fn dashes_match_underscores() {
        assert_eq!(
            closest("youngs-modulus", &["youngs_modulus", "thickness"]),
            Some("youngs_modulus")
        );
    }
}
