//! Config text → `FilterConfig` → built filter → a few hundred steps (the path of `magyq run`
//! and `magyq validate`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use magyq_filters::FilterConfig;

fuzz_target!(|data: &[u8]| {
    magyq_fuzz::link_parts();
    let text = String::from_utf8_lossy(data);
    let Ok(cfg) = FilterConfig::from_toml_str(&text, "fuzz.toml") else { return };
    if let Some(input) = &cfg.input {
        let _ = input.validate();
    }
    if let Ok(effective) = cfg.to_toml() {
        // the effective config written into outputs parses again
        if let Err(e) = FilterConfig::from_toml_str(&effective, "effective.toml") {
            panic!("effective config does not parse again: {e}\n{effective}");
        }
    }
    let Ok(mut filter) = cfg.build() else { return };
    let _ = filter.diagnostic_names().len();
    let _ = filter.required_sensors();
    for s in magyq_fuzz::samples(300) {
        match filter.step(&s) {
            Ok(est) => {
                if let Some(q) = est.q_nav_from_body {
                    assert!(q.iter().all(|c| c.is_finite()), "non-finite estimate {q:?}");
                }
            }
            Err(_) => break,
        }
        let _ = filter.diagnostics().len();
    }
    let _ = filter.summary();
    let _ = filter.why_not_initialised();
});
