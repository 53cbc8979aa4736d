//! Study designs: which sequence of letters each participant sees.
//!
//! The paper (§4.2) used the cyclic Latin square of N, O, S, E — NOSE, OSEN, SENO, ENOS — assigned
//! round-robin, five subjects per sequence. A cyclic square balances *position* (every letter once in
//! every position) but not *carry-over*: in it N is always followed by O. Its order effects were
//! significant, so we also build Williams designs, in which every letter immediately follows every
//! other letter equally often (first-order carry-over balance; Williams 1949). For an even number of
//! letters one square suffices; for an odd number it takes the square and its mirror image.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::StudyError;

/// The paper's letters, in the order of its first sequence.
pub const PAPER_LETTERS: [char; 4] = ['N', 'O', 'S', 'E'];

/// The paper's four sequences (§4.2), the cyclic Latin square of [`PAPER_LETTERS`].
pub const PAPER_SEQUENCES: [&str; 4] = ["NOSE", "OSEN", "SENO", "ENOS"];

/// Checks a letter set: at least one letter, each an ASCII letter or digit, no repeats.
pub fn validate_letters(letters: &[char]) -> Result<(), StudyError> {
    if letters.is_empty() {
        return Err(StudyError::InvalidDesign { message: "letters: the set is empty".into() });
    }
    for (i, &c) in letters.iter().enumerate() {
        if !c.is_ascii_alphanumeric() {
            return Err(StudyError::InvalidDesign {
                message: format!("letters: {c:?} is not an ASCII letter or digit"),
            });
        }
        if letters[..i].contains(&c) {
            return Err(StudyError::InvalidDesign { message: format!("letters: {c:?} appears twice") });
        }
    }
    Ok(())
}

/// The cyclic Latin square: row i is the letters rotated left by i (the paper's construction).
pub fn cyclic_latin_square(letters: &[char]) -> Result<Vec<String>, StudyError> {
    validate_letters(letters)?;
    let n = letters.len();
    Ok((0..n).map(|i| (0..n).map(|j| letters[(i + j) % n]).collect()).collect())
}

/// A Williams design: a Latin square (two for an odd number of letters) in which every ordered pair
/// of distinct letters is adjacent exactly once (twice for odd n), in the given letter order.
///
/// Construction: the first row is 0, 1, n−1, 2, n−2, …; row i adds i modulo n. For odd n the mirror
/// images of those rows are appended.
pub fn williams_design(letters: &[char]) -> Result<Vec<String>, StudyError> {
    validate_letters(letters)?;
    let n = letters.len();
    let mut first = Vec::with_capacity(n);
    first.push(0usize);
    let (mut lo, mut hi) = (1usize, n);
    for j in 1..n {
        if j % 2 == 1 {
            first.push(lo);
            lo += 1;
        } else {
            hi -= 1;
            first.push(hi);
        }
    }
    let mut rows: Vec<String> =
        (0..n).map(|i| first.iter().map(|&f| letters[(f + i) % n]).collect()).collect();
    if n % 2 == 1 {
        let mirrored: Vec<String> = rows.iter().map(|r| r.chars().rev().collect()).collect();
        rows.extend(mirrored);
    }
    Ok(rows)
}

/// The condition (an index into the study's conditions) in which the participant who arrived
/// `arrival`-th (0-based) sees the letter at `letter_index` of the study's letters, for a study of
/// `sequences` sequences and `conditions` conditions: `(round + letter_index) mod conditions`, where
/// `round = ⌊arrival / sequences⌋ mod conditions`. The conditions rotate over the letters one step
/// per round of the sequences, so after `sequences × conditions` participants every sequence has
/// met every rotation once and every letter has been shown in every condition equally often (a
/// Latin square of letter × condition, crossed with the sequence design); with as many conditions
/// as letters, every participant sees every condition exactly once.
pub fn condition_index(arrival: u64, sequences: usize, conditions: usize, letter_index: usize) -> usize {
    if conditions == 0 {
        return 0;
    }
    let round = (arrival / sequences.max(1) as u64) % conditions as u64;
    (round as usize + letter_index) % conditions
}

// `%` rather than `is_multiple_of`: the workspace's rust-version (1.80) predates it.
#[allow(clippy::manual_is_multiple_of)]
/// True when every row is a permutation of the same letters and every letter appears equally often
/// in every position (a Latin square, or a stack of them).
pub fn is_position_balanced(rows: &[String]) -> bool {
    let Some(first) = rows.first() else { return false };
    let mut letters: Vec<char> = first.chars().collect();
    letters.sort_unstable();
    let n = letters.len();
    if n == 0 || rows.len() % n != 0 {
        return false;
    }
    for r in rows {
        let mut c: Vec<char> = r.chars().collect();
        c.sort_unstable();
        if c != letters {
            return false;
        }
    }
    let per = rows.len() / n;
    (0..n).all(|pos| {
        letters.iter().all(|&l| rows.iter().filter(|r| r.chars().nth(pos) == Some(l)).count() == per)
    })
}

/// True when every ordered pair of distinct letters is immediately adjacent (a then b) equally often
/// over all rows: first-order carry-over balance.
pub fn is_carryover_balanced(rows: &[String]) -> bool {
    let Some(first) = rows.first() else { return false };
    let letters: Vec<char> = first.chars().collect();
    let mut counts = std::collections::BTreeMap::new();
    for r in rows {
        let c: Vec<char> = r.chars().collect();
        for w in c.windows(2) {
            *counts.entry((w[0], w[1])).or_insert(0usize) += 1;
        }
    }
    let expected = counts.values().next().copied().unwrap_or(0);
    let pairs = letters.len() * (letters.len().saturating_sub(1));
    counts.len() == pairs && counts.values().all(|&c| c == expected)
}

/// How participants get their sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Assignment {
    /// Participant k (0-based, in order of arrival) gets sequence k mod m (the paper's rule).
    #[default]
    RoundRobin,
    /// Permuted blocks: each block of m participants gets the m sequences in an order drawn from
    /// ChaCha8 seeded with `seed` and the block number, so every sequence is used equally often per
    /// block and the assignment is reproducible from the seed.
    SeededRandom {
        /// The seed, recorded with the study.
        seed: u64,
    },
}

impl Assignment {
    /// The index of the sequence for the participant who arrives `k`-th (0-based) among `m` sequences.
    pub fn sequence_index(&self, k: u64, m: usize) -> usize {
        if m == 0 {
            return 0;
        }
        match *self {
            Assignment::RoundRobin => (k % m as u64) as usize,
            Assignment::SeededRandom { seed } => {
                let block = k / m as u64;
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ block.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let mut order: Vec<usize> = (0..m).collect();
                order.shuffle(&mut rng);
                order[(k % m as u64) as usize]
            }
        }
    }

    /// A short text recorded with each participant, saying how their sequence was chosen.
    pub fn describe(&self, k: u64, m: usize) -> String {
        match *self {
            Assignment::RoundRobin => {
                format!("round-robin: participant {k} -> sequence {}", k % m.max(1) as u64)
            }
            Assignment::SeededRandom { seed } => format!(
                "seeded-random (seed {seed}, block {}): participant {k} -> sequence {}",
                k / m.max(1) as u64,
                self.sequence_index(k, m)
            ),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn conditions_rotate_so_every_letter_meets_every_condition_equally_often() {
        // NOSE's four sequences × four conditions (1–4 FLSs): 16 participants.
        let (letters, sequences, conditions) = (4usize, 4usize, 4usize);
        let mut count = vec![vec![0usize; conditions]; letters];
        for arrival in 0..(sequences * conditions) as u64 {
            let seen: Vec<usize> =
                (0..letters).map(|l| condition_index(arrival, sequences, conditions, l)).collect();
            let mut sorted = seen.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, vec![0, 1, 2, 3], "participant {arrival} sees every condition once");
            for (l, c) in seen.into_iter().enumerate() {
                count[l][c] += 1;
            }
        }
        assert!(count.iter().flatten().all(|&n| n == sequences), "{count:?}");
        // Two conditions over four letters: each participant sees each twice, still balanced.
        let mut count = vec![vec![0usize; 2]; 4];
        for arrival in 0..8u64 {
            for (l, row) in count.iter_mut().enumerate() {
                row[condition_index(arrival, 4, 2, l)] += 1;
            }
        }
        assert!(count.iter().flatten().all(|&n| n == 4), "{count:?}");
    }

    #[test]
    fn cyclic_square_of_nose_is_the_papers() {
        let rows = cyclic_latin_square(&PAPER_LETTERS).unwrap();
        assert_eq!(rows, PAPER_SEQUENCES);
        assert!(is_position_balanced(&rows));
        // The paper's square is not carry-over balanced: N is always followed by O.
        assert!(!is_carryover_balanced(&rows));
    }

    #[test]
    fn williams_of_four_letters() {
        let rows = williams_design(&PAPER_LETTERS).unwrap();
        assert_eq!(rows, ["NOES", "OSNE", "SEON", "ENSO"]);
        assert!(is_position_balanced(&rows));
        assert!(is_carryover_balanced(&rows));
    }

    #[test]
    fn round_robin_cycles() {
        let a = Assignment::RoundRobin;
        let got: Vec<usize> = (0..8).map(|k| a.sequence_index(k, 4)).collect();
        assert_eq!(got, [0, 1, 2, 3, 0, 1, 2, 3]);
    }

    #[test]
    fn bad_letter_sets_are_refused() {
        assert!(cyclic_latin_square(&[]).is_err());
        assert!(williams_design(&['A', 'A']).is_err());
        assert!(williams_design(&['A', '-']).is_err());
    }

    proptest! {
        #[test]
        fn williams_designs_are_balanced(n in 1usize..12) {
            let letters: Vec<char> = ('A'..='Z').take(n).collect();
            let rows = williams_design(&letters).unwrap();
            prop_assert_eq!(rows.len(), if n % 2 == 0 { n } else { 2 * n });
            prop_assert!(is_position_balanced(&rows));
            if n > 1 { prop_assert!(is_carryover_balanced(&rows)); }
        }

        #[test]
        fn seeded_random_blocks_use_every_sequence_once(seed in any::<u64>(), m in 1usize..9, block in 0u64..50) {
            let a = Assignment::SeededRandom { seed };
            let mut got: Vec<usize> = (0..m as u64).map(|i| a.sequence_index(block * m as u64 + i, m)).collect();
            let again: Vec<usize> = (0..m as u64).map(|i| a.sequence_index(block * m as u64 + i, m)).collect();
            prop_assert_eq!(&got, &again);
            got.sort_unstable();
            prop_assert_eq!(got, (0..m).collect::<Vec<_>>());
        }
    }
}
