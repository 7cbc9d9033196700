//! The detector on the Oxford step-counter fixtures (30 s excerpts of two real walks).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use magyq_pdr::oxford::{count_steps, read_dataset, read_trace};
use magyq_pdr::{DetectorParams, PdrError};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/oxford-step-counter")
}

#[test]
fn reads_the_fixture_layout() {
    let traces = read_dataset(&fixtures()).unwrap();
    assert_eq!(traces.len(), 2);
    let hand = &traces[0];
    assert_eq!(hand.name, "user1_hand");
    assert_eq!(hand.user, "user1");
    assert_eq!(hand.samples.len(), 3000); // the all-zero warm-up row is skipped
    assert_eq!(hand.samples[0].0, 0.0);
    assert_eq!((hand.gt_steps, hand.app_steps, hand.hw_steps), (50, 48, None));
    let pocket = &traces[1];
    assert_eq!((pocket.gt_steps, pocket.app_steps, pocket.hw_steps), (51, 58, Some(58)));
}

#[test]
fn counts_real_steps_within_three() {
    // Within ±3 steps of the ground truth on each 30 s excerpt (the excerpt ends mid-walk, so
    // the last step may fall either side of the cut; the missed-step rule adds 3 on the pocket
    // excerpt, +1 on the whole walk); the app algorithm is +7 on the pocket one.
    for t in read_dataset(&fixtures()).unwrap() {
        let n = count_steps(DetectorParams::default(), &t).unwrap() as i64;
        assert!((n - t.gt_steps as i64).abs() <= 3, "{}: {n} vs {}", t.name, t.gt_steps);
    }
}

#[test]
fn malformed_rows_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("user9_hand_1.csv");
    std::fs::write(&p, "0,0.0,0.0,0.0,0,0,0\n10,1.0,2.0,x,0,0,0\n").unwrap();
    match read_trace(&p) {
        Err(PdrError::Data { line, .. }) => assert_eq!(line, 2),
        other => panic!("{other:?}"),
    }
    std::fs::write(&p, "0,0.0,0.0,0.0,0,0,0\n10,1.0,2.0\n").unwrap();
    assert!(read_trace(&p).unwrap_err().to_string().contains(":2:"));
    let empty = tempfile::tempdir().unwrap();
    assert!(read_dataset(empty.path()).is_err());
}
