//! The shipped configs parsed and built, for `magyq demo` and `magyq eval`; the list itself is
//! [`magyq_eval::shipped`] (shared with the Python presets). A test checks that every config
//! file is listed there.

use magyq_eval::compare::ConfigEntry;
#[cfg(test)]
use magyq_filters::overlay;

pub use magyq_eval::shipped::{EMBEDDED, SHIPPED_CONFIGS, TYREX_PRESETS, embedded_loader};

fn entries(list: &[(&str, &str)]) -> Result<Vec<ConfigEntry>, magyq_filters::ConfigError> {
    list.iter()
        .map(|(path, text)| {
            ConfigEntry::from_toml_with(text, &format!("{EMBEDDED}{path}"), &embedded_loader)
        })
        .collect()
}

fn file_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The shipped configs, parsed and built (source `embedded:configs/x.toml`).
pub fn shipped_configs() -> Result<Vec<ConfigEntry>, magyq_filters::ConfigError> {
    entries(SHIPPED_CONFIGS)
}

/// The default configs of `magyq eval --dataset tyrex`: [`SHIPPED_CONFIGS`] in their order,
/// each replaced by its [`TYREX_PRESETS`] entry where there is one.
pub fn tyrex_configs() -> Result<Vec<ConfigEntry>, magyq_filters::ConfigError> {
    let list: Vec<(&str, &str)> = SHIPPED_CONFIGS
        .iter()
        .map(|&(path, text)| {
            TYREX_PRESETS
                .iter()
                .find(|(p, _)| file_name(p) == file_name(path))
                .copied()
                .unwrap_or((path, text))
        })
        .collect();
    entries(&list)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo() -> std::path::PathBuf {
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
    }

    /// `configs/<sub>/*.toml` (or `configs/*.toml` for ""), as repository paths, sorted.
    fn tomls_in(sub: &str) -> Vec<String> {
        let dir = repo().join("configs").join(sub);
        let prefix = if sub.is_empty() { "configs/".to_owned() } else { format!("configs/{sub}/") };
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let name = e.ok()?.file_name().to_string_lossy().into_owned();
                name.ends_with(".toml").then(|| format!("{prefix}{name}"))
            })
            .collect();
        v.sort();
        v
    }

    fn check_listed_and_current(list: &[(&str, &str)], sub: &str) {
        let mut listed: Vec<String> = list.iter().map(|(p, _)| (*p).to_owned()).collect();
        listed.sort();
        assert_eq!(
            listed,
            tomls_in(sub),
            "magyq_eval::shipped must list every configs/{sub}*.toml"
        );
        for (path, text) in list {
            let file = std::fs::read_to_string(repo().join(path)).unwrap();
            assert_eq!(&file, text, "{path} embedded text is current");
        }
    }

    #[test]
    fn every_config_file_is_embedded_and_builds() {
        check_listed_and_current(SHIPPED_CONFIGS, "");
        check_listed_and_current(TYREX_PRESETS, "tyrex");
        let built = shipped_configs().unwrap();
        assert_eq!(built.len(), SHIPPED_CONFIGS.len());
        assert!(built.iter().all(|e| !e.name.is_empty()));
        // a new folder of filter configs must be listed here too (search/ holds `magyq tune`
        // search specs, checked in tests/tune.rs; pdr/ holds `magyq pdr` configs, checked in
        // crates/magyq_cli/tests/pdr_cli.rs)
        let mut subfolders: Vec<String> = std::fs::read_dir(repo().join("configs"))
            .unwrap()
            .filter_map(|e| {
                let e = e.ok()?;
                e.file_type().ok()?.is_dir().then(|| e.file_name().to_string_lossy().into_owned())
            })
            .collect();
        subfolders.sort();
        assert_eq!(
            subfolders,
            ["pdr", "scenarios", "search", "sensors", "tyrex"],
            "config folders"
        );
    }

    /// `value` without the keys at the dotted `paths`; a numeric segment indexes an array
    /// (`filter.updates.2.sigma_ut`: `sigma_ut` of the third `[[filter.updates]]`).
    fn without(mut value: toml::Value, paths: &[&str]) -> toml::Value {
        for path in paths {
            let keys: Vec<&str> = path.split('.').collect();
            let mut v = Some(&mut value);
            for k in &keys[..keys.len() - 1] {
                v = v.and_then(|v| match v {
                    toml::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
                    other => other.get_mut(*k),
                });
            }
            if let Some(t) = v.and_then(toml::Value::as_table_mut) {
                t.remove(keys[keys.len() - 1]);
            }
        }
        value
    }

    #[test]
    fn without_removes_table_and_array_entries_only() {
        let v: toml::Value = toml::from_str(
            "a = 1\n[t]\nb = 2\nc = 3\n[[u]]\nkind = \"x\"\ns = 1.0\n[[u]]\nkind = \"y\"\ns = 2.0\n",
        )
        .unwrap();
        let w = without(v, &["t.b", "u.1.s", "u.7.s", "nope.z"]);
        assert_eq!(w["a"].as_integer(), Some(1));
        assert!(w["t"].get("b").is_none() && w["t"]["c"].as_integer() == Some(3));
        assert_eq!(w["u"][0]["s"].as_float(), Some(1.0), "other array entries are kept");
        assert!(w["u"][1].get("s").is_none() && w["u"][1]["kind"].as_str() == Some("y"));
    }

    /// Keys every tyrex preset may change: the start without a static period.
    const START_KEYS: [&str; 4] =
        ["name", "description", "filter.init.timeout_s", "filter.init.on_timeout"];

    /// Further keys a preset may change, per preset (each one documented in the preset file).
    /// MAGYQ: a phone carried while walking (README, tyrex). Updates 2 and 3 are QSF-mag and
    /// QSF-acc; their `kind`s are still compared.
    const TYREX_TUNED_KEYS: &[(&str, &[&str])] = &[(
        "configs/tyrex/magyq.toml",
        &[
            "filter.process.initial_attitude_std_rad",
            "filter.process.initial_gyro_bias_std_rad_s",
            "filter.detectors.mag.earth_norm_tolerance",
            "filter.detectors.mag.earth_reference",
            "filter.detectors.acc.gamma1",
            "filter.detectors.acc.gamma2",
            "filter.detectors.acc.earth_norm_tolerance",
            "filter.detectors.acc.earth_reference",
            "filter.updates.2.sigma_ut",
            "filter.updates.2.r_inflation",
            "filter.updates.2.only_earth_reference",
            "filter.updates.3.sigma_m_s2",
            "filter.updates.3.r_inflation",
            "filter.updates.3.only_earth_reference",
        ],
    )];

    #[test]
    fn tyrex_presets_change_only_the_start_of_their_base() {
        for (path, _) in TYREX_TUNED_KEYS {
            assert!(TYREX_PRESETS.iter().any(|(p, _)| p == path), "{path} is a tyrex preset");
        }
        for (path, text) in TYREX_PRESETS {
            let tuned: &[&str] =
                TYREX_TUNED_KEYS.iter().find(|(p, _)| p == path).map_or(&[], |(_, k)| k);
            let allowed: Vec<&str> = START_KEYS.iter().chain(tuned).copied().collect();
            let (base_path, base_text) = SHIPPED_CONFIGS
                .iter()
                .find(|(p, _)| file_name(p) == file_name(path))
                .unwrap_or_else(|| panic!("{path}: no shipped config of that file name"));
            let source = format!("{EMBEDDED}{path}");
            let merged = overlay::resolve(text, &source, &embedded_loader).unwrap();
            let merged = merged.unwrap_or_else(|| panic!("{path} extends its base"));
            assert_eq!(merged.sources[1].file, format!("{EMBEDDED}{base_path}"));
            let preset: toml::Value = toml::from_str(&merged.text).unwrap();
            let base: toml::Value = toml::from_str(base_text).unwrap();
            let base_name = base["name"].as_str().unwrap();
            assert_eq!(preset["name"].as_str(), Some(format!("{base_name}_tyrex").as_str()));
            assert_eq!(preset["filter"]["init"]["on_timeout"].as_str(), Some("use_current_sample"));
            assert_eq!(
                without(preset, &allowed),
                without(base, &allowed),
                "{path} changes {base_path} beyond {allowed:?}"
            );
        }
        // the MAGYQ preset's QSF updates are where the allowed keys say
        let magyq: toml::Value = toml::from_str(&tyrex_configs().unwrap()[0].toml).unwrap();
        assert_eq!(TYREX_PRESETS[0].0, "configs/tyrex/magyq.toml");
        let kinds: Vec<&str> = magyq["filter"]["updates"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|u| u["kind"].as_str())
            .collect();
        assert_eq!(kinds, ["maru", "agu", "qsf_magnetic", "qsf_acceleration"]);
        let tyrex = tyrex_configs().unwrap();
        let names: Vec<&str> = tyrex.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names.len(), SHIPPED_CONFIGS.len());
        assert_eq!(names[0], "magyq_tyrex", "same order as the shipped list");
        assert!(names.contains(&"madgwick") && names.contains(&"gyint"), "{names:?}");
        assert!(tyrex[0].source.ends_with("configs/tyrex/magyq.toml"), "{}", tyrex[0].source);
    }
}
