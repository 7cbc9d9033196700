//! `run_filter_timed`: a run without clock reads gives the same estimates and diagnostics, and
//! says that it was not timed.

use std::path::Path;

use magyq_eval::{StepTiming, run_filter_timed};
use magyq_filters::FilterConfig;
use magyq_io::BroadReader;

type TestResult = Result<(), Box<dyn std::error::Error>>;

#[test]
fn an_untimed_run_changes_nothing_but_the_timing() -> TestResult {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let trial = root.join("tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz");
    let cfg = FilterConfig::from_file(&root.join("configs/mekf_robust.toml"))?;
    let mut out = Vec::new();
    for timing in [StepTiming::PerStep, StepTiming::Off] {
        let mut filter = cfg.build()?;
        let mut rows = Vec::new();
        let records = BroadReader::open(&trial)?.take(20_000);
        let report = run_filter_timed(
            filter.as_mut(),
            records,
            |_, est, diag| {
                rows.push((est.q_nav_from_body, diag.to_vec()));
                Ok(())
            },
            timing,
        )?;
        out.push((report, rows));
    }
    let (timed, untimed) = (&out[0], &out[1]);
    assert!(timed.0.timed && timed.0.filter_ns > 0 && timed.0.ns_per_sample().is_finite());
    assert!(!untimed.0.timed && untimed.0.filter_ns == 0 && untimed.0.ns_per_sample().is_nan());
    assert_eq!(timed.0.rows, 20_000);
    assert_eq!(timed.0.rows, untimed.0.rows);
    let score = timed.0.score.ok_or("BROAD records carry truth")?;
    assert!(score.n_scored > 0 && score.total_rmse_deg.is_finite(), "{score:?}");
    assert_eq!(Some(score), untimed.0.score);
    assert_eq!(timed.1.len(), untimed.1.len());
    for (i, (a, b)) in timed.1.iter().zip(&untimed.1).enumerate() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(a.0.map(|c| bits(c.as_slice())), b.0.map(|c| bits(c.as_slice())), "{i}");
        assert_eq!(bits(&a.1), bits(&b.1), "sample {i}");
    }
    Ok(())
}
