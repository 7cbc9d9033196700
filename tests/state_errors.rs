//! A state that does not fit is a typed error, never a panic nor a silent mis-assignment: a
//! state of another config, a forged one whose fingerprint was changed, a truncated or
//! corrupted JSON text. A refused restore leaves the filter as it was.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

mod common;

use magyq::eval::compare::ConfigEntry;
use magyq::filters::{Filter, FilterState};
use magyq::sensors::ImuSample;
use magyq::state::StateError;

fn shipped() -> Vec<ConfigEntry> {
    magyq::link_all_parts();
    let mut all = magyq::cli::shipped::shipped_configs().unwrap();
    all.extend(
        magyq::cli::shipped::tyrex_configs()
            .unwrap()
            .into_iter()
            .filter(|e| e.source.contains("tyrex")),
    );
    all
}

fn samples(n: usize) -> Vec<ImuSample> {
    let path = common::data("broad/15_undisturbed_fast_translation_A.csv.gz");
    magyq::io::open_input(&path).unwrap().take(n).map(|r| r.unwrap().sample).collect()
}

/// A filter of `entry` run on `samples`.
fn ran(entry: &ConfigEntry, samples: &[ImuSample]) -> Box<dyn Filter> {
    let mut f = entry.config.build().unwrap();
    for s in samples {
        f.step(s).unwrap();
    }
    f
}

/// Bits of the estimates and diagnostics of `f` over `samples`.
fn bits(f: &mut dyn Filter, samples: &[ImuSample]) -> Vec<Vec<u64>> {
    samples
        .iter()
        .map(|s| {
            let q = f.step(s).unwrap().q_nav_from_body.map(|q| q.as_slice().to_vec());
            let mut v: Vec<u64> = q.unwrap_or_default().into_iter().map(f64::to_bits).collect();
            v.extend(f.diagnostics().iter().map(|d| d.to_bits()));
            v
        })
        .collect()
}

/// Restoring `state` into a filter of `entry` run on `head` fails, and that filter then goes
/// on exactly as one that was never asked to restore.
fn refused(
    entry: &ConfigEntry,
    head: &[ImuSample],
    tail: &[ImuSample],
    state: &FilterState,
) -> StateError {
    let mut target = ran(entry, head);
    let e = target.restore(state).expect_err("a state that does not fit is refused");
    let mut untouched = ran(entry, head);
    assert_eq!(
        bits(target.as_mut(), tail),
        bits(untouched.as_mut(), tail),
        "{}: changed by a refused restore",
        entry.source
    );
    e
}

#[test]
fn a_state_of_another_config_is_refused_and_changes_nothing() {
    let all = shipped();
    let s = samples(3000);
    let (head, tail) = s.split_at(2500);
    for (i, from) in all.iter().enumerate() {
        let into = &all[(i + 1) % all.len()];
        let state = ran(from, head).state().unwrap();
        let e = refused(into, head, tail, &state);
        assert!(
            matches!(e, StateError::Config { .. } | StateError::FilterKind { .. }),
            "{} into {}: {e:?}",
            from.source,
            into.source
        );
    }
}

/// With the kind and fingerprint forged to match, the parts themselves refuse what does not
/// fit (layout, part kinds, sizes, missing or extra entries).
#[test]
fn a_forged_state_of_another_config_is_refused_by_its_parts() {
    let all = shipped();
    let s = samples(3000);
    let (head, tail) = s.split_at(2500);
    let mut refusals = 0;
    for from in &all {
        for into in &all {
            if from.source == into.source {
                continue;
            }
            let target_state = ran(into, head).state().unwrap();
            let mut state = ran(from, head).state().unwrap();
            state.kind = target_state.kind.clone();
            state.config = target_state.config.clone();
            let mut target = ran(into, head);
            match target.restore(&state) {
                Err(_) => {
                    refusals += 1;
                    let mut untouched = ran(into, head);
                    assert_eq!(
                        bits(target.as_mut(), tail),
                        bits(untouched.as_mut(), tail),
                        "{} into {}: changed by a refused restore",
                        from.source,
                        into.source
                    );
                }
                // only a config that differs from `into` in its values alone (same parts,
                // same layout) can fit once forged
                Ok(()) => assert_eq!(
                    structure(&state),
                    structure(&target_state),
                    "{} into {}: restored a state of another structure",
                    from.source,
                    into.source
                ),
            }
        }
    }
    assert!(refusals > 0);
}

/// The slots, part kinds and layout of a state.
fn structure(s: &FilterState) -> (Vec<(String, String)>, Option<Vec<String>>) {
    let parts = s.parts.iter().map(|(k, p)| (k.clone(), p.kind().to_owned())).collect();
    (parts, s.ekf.as_ref().map(|e| e.layout().dx_names()))
}

#[test]
fn truncated_or_corrupted_state_text_is_an_error() {
    let entry = shipped().into_iter().find(|e| e.source.ends_with("/magyq.toml")).unwrap();
    let s = samples(3000);
    let json = ran(&entry, &s).state().unwrap().to_json().unwrap();
    assert!(FilterState::from_json(&json).is_ok());
    for cut in [0, 1, json.len() / 3, json.len() / 2, json.len() - 1] {
        let e = FilterState::from_json(&json[..cut]).unwrap_err();
        assert!(matches!(e, StateError::Unreadable { .. }), "cut at {cut}: {e:?}");
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let corrupt = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut w = v.clone();
        edit(&mut w);
        FilterState::from_json(&w.to_string())
    };
    // format version, an unknown field, a wrong type, a short x, a NaN in P, an asymmetric P,
    // a quaternion off the unit sphere
    assert!(matches!(
        corrupt(&|w| w["format"] = 99.into()),
        Err(StateError::Format { found: 99, .. })
    ));
    assert!(corrupt(&|w| w["extra"] = 1.into()).is_err());
    assert!(corrupt(&|w| w["ekf"]["x"] = "x".into()).is_err());
    assert!(
        corrupt(&|w| {
            w["ekf"]["x"].as_array_mut().unwrap().pop();
        })
        .is_err()
    );
    assert!(corrupt(&|w| w["ekf"]["p"][0][0] = "NaN".into()).is_err());
    assert!(corrupt(&|w| w["ekf"]["p"][0][1] = 1.0.into()).is_err());
    assert!(corrupt(&|w| w["ekf"]["x"][0] = 2.0.into()).is_err());
    // part data that parses but does not fit its part: refused by restore, filter unchanged
    let which = &mut v["parts"]["process"]["data"]["hold"]["which"];
    *which = if *which == "current" { "previous" } else { "current" }.into();
    let state = FilterState::from_json(&v.to_string()).unwrap();
    let (head, tail) = s.split_at(2500);
    let e = refused(&entry, head, tail, &state);
    assert!(matches!(e, StateError::Invalid { ref slot, .. } if slot == "process"), "{e:?}");
    let mut missing = FilterState::from_json(&json).unwrap();
    missing.parts.remove("process");
    let e = refused(&entry, head, tail, &missing);
    assert!(matches!(e, StateError::MissingPart { .. }), "{e:?}");
}
