//! K-fold assignment by recording: a seeded shuffle per dataset, dealt round-robin.

use crate::rng::{Stream, Uniform};

/// Folds cannot be formed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FoldError {
    /// K below 2.
    #[error("--cv {0}: K-fold cross-validation needs K >= 2")]
    TooFew(usize),
    /// More folds than recordings.
    #[error("--cv {k}: only {n} recordings, K must not exceed the number of recordings")]
    MoreFoldsThanRecordings {
        /// K.
        k: usize,
        /// Recordings.
        n: usize,
    },
}

/// The fold (0-based) of every recording. `group[i]` is recording i's dataset: each dataset's
/// recordings are shuffled (ChaCha8 seeded by `seed`) and dealt to folds 0, 1, …, K−1, 0, …
/// continuing across datasets, so folds differ in size by at most one and mix the datasets.
pub fn assign_folds(group: &[usize], k: usize, seed: u64) -> Result<Vec<usize>, FoldError> {
    if k < 2 {
        return Err(FoldError::TooFew(k));
    }
    if k > group.len() {
        return Err(FoldError::MoreFoldsThanRecordings { k, n: group.len() });
    }
    let mut rng = Uniform::new(seed, Stream::Folds);
    let mut groups: Vec<usize> = group.to_vec();
    groups.sort_unstable();
    groups.dedup();
    let mut fold = vec![0; group.len()];
    let mut next = 0;
    for g in groups {
        let mut members: Vec<usize> = (0..group.len()).filter(|&i| group[i] == g).collect();
        // Fisher–Yates
        for i in (1..members.len()).rev() {
            let j = rng.below(i + 1);
            members.swap(i, j);
        }
        for m in members {
            fold[m] = next % k;
            next += 1;
        }
    }
    Ok(fold)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_by_seed_every_recording_in_one_fold() {
        let group = [0, 0, 0, 0, 0, 0, 0, 1, 1, 1];
        let a = assign_folds(&group, 3, 7).unwrap();
        assert_eq!(a, assign_folds(&group, 3, 7).unwrap(), "same seed, same folds");
        assert_eq!(a.len(), group.len());
        let mut sizes = [0; 3];
        for &f in &a {
            sizes[f] += 1;
        }
        assert_eq!(sizes.iter().sum::<usize>(), 10);
        assert!(sizes.iter().all(|&s| s == 3 || s == 4), "{sizes:?}");
        let other: Vec<Vec<usize>> = (0..8).map(|s| assign_folds(&group, 3, s).unwrap()).collect();
        assert!(other.iter().any(|o| *o != a), "the seed changes the shuffle");
        // dataset 1 (3 recordings) is spread over 3 folds
        let mut f1: Vec<usize> = a[7..].to_vec();
        f1.sort_unstable();
        f1.dedup();
        assert_eq!(f1.len(), 3, "{a:?}");
    }

    #[test]
    fn too_many_or_too_few_folds_are_errors() {
        let e = assign_folds(&[0, 0, 0, 0], 5, 0).unwrap_err();
        assert_eq!(e, FoldError::MoreFoldsThanRecordings { k: 5, n: 4 });
        assert!(e.to_string().contains("only 4 recordings"), "{e}");
        assert_eq!(assign_folds(&[0, 0], 1, 0).unwrap_err(), FoldError::TooFew(1));
        assert_eq!(assign_folds(&[0, 0, 0, 0], 4, 3).unwrap().len(), 4);
    }
}
