//! The shipped configs (`configs/*.toml`) and the tyrex preset of MAGYQ (`configs/tyrex/`),
//! embedded: **the one list of them**, which the CLI (`magyq demo`, `magyq eval`) and the
//! Python presets both read.
//!
//! `magyq demo` and `magyq eval` without `--configs` run [`SHIPPED_CONFIGS`], in this order
//! (which is also the colour order of the plots); `magyq eval --dataset tyrex` runs them with
//! each filter that has a preset in [`TYREX_PRESETS`] replaced by it. A test of `magyq_cli`
//! checks that every config file is listed here with its current text.

use magyq_filters::{ConfigError, overlay};

/// `(path in the repository, TOML text)` of every shipped filter config.
pub const SHIPPED_CONFIGS: &[(&str, &str)] = &[
    ("configs/magyq.toml", include_str!("../../../configs/magyq.toml")),
    ("configs/madgwick.toml", include_str!("../../../configs/madgwick.toml")),
    (
        "configs/madgwick_reference_code.toml",
        include_str!("../../../configs/madgwick_reference_code.toml"),
    ),
    ("configs/mahony.toml", include_str!("../../../configs/mahony.toml")),
    (
        "configs/mahony_reference_code.toml",
        include_str!("../../../configs/mahony_reference_code.toml"),
    ),
    ("configs/gyint.toml", include_str!("../../../configs/gyint.toml")),
    ("configs/marg_ekf.toml", include_str!("../../../configs/marg_ekf.toml")),
    ("configs/mekf.toml", include_str!("../../../configs/mekf.toml")),
    ("configs/mekf_robust.toml", include_str!("../../../configs/mekf_robust.toml")),
    ("configs/euler_dcm.toml", include_str!("../../../configs/euler_dcm.toml")),
    ("configs/quest.toml", include_str!("../../../configs/quest.toml")),
];

/// `(path, TOML text)` of the tyrex presets; a preset replaces the shipped config of the same
/// file name. Every shipped config starts without a static period after 1 s, so only MAGYQ has
/// one: the paper's filter has no parameter set for both datasets (its BROAD values score 55°
/// on the phones, the preset's 14°; README, docs/filters.md).
pub const TYREX_PRESETS: &[(&str, &str)] =
    &[("configs/tyrex/magyq.toml", include_str!("../../../configs/tyrex/magyq.toml"))];

/// Prefix of the source of an embedded config (`embedded:configs/magyq.toml`).
pub const EMBEDDED: &str = "embedded:";

/// `(name, path, TOML text)` of every embedded config: [`SHIPPED_CONFIGS`] then
/// [`TYREX_PRESETS`], named by their path under `configs/` without `.toml` (`tyrex/magyq`).
pub fn presets() -> impl Iterator<Item = (&'static str, &'static str, &'static str)> {
    SHIPPED_CONFIGS.iter().chain(TYREX_PRESETS).map(|&(path, text)| {
        let name = path.strip_prefix("configs/").unwrap_or(path);
        (name.strip_suffix(".toml").unwrap_or(name), path, text)
    })
}

/// The bases of `extends` among the embedded configs: `reference` relative to the embedded
/// file `from` (`embedded:configs/tyrex/magyq.toml` + `../magyq.toml`).
pub fn embedded_loader(reference: &str, from: &str) -> Result<overlay::Source, ConfigError> {
    let path = overlay::join_normalised(from.strip_prefix(EMBEDDED).unwrap_or(from), reference);
    presets()
        .find(|(_, p, _)| *p == path)
        .map(|(_, p, text)| overlay::Source { file: format!("{EMBEDDED}{p}"), text: text.into() })
        .ok_or_else(|| ConfigError::Read {
            file: format!("{EMBEDDED}{path}"),
            reason: "not a shipped config (an embedded config extends shipped ones only)".into(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_named_by_their_path_under_configs() {
        let names: Vec<&str> = presets().map(|(n, _, _)| n).collect();
        assert_eq!(names.len(), SHIPPED_CONFIGS.len() + TYREX_PRESETS.len());
        assert_eq!(names[0], "magyq");
        assert_eq!(names.last(), Some(&"tyrex/magyq"));
        let base = embedded_loader("../magyq.toml", "embedded:configs/tyrex/magyq.toml").unwrap();
        assert_eq!(base.file, "embedded:configs/magyq.toml");
        assert_eq!(base.text, SHIPPED_CONFIGS[0].1);
        let e = embedded_loader("elsewhere.toml", "embedded:configs/magyq.toml").unwrap_err();
        assert!(e.to_string().contains("embedded:configs/elsewhere.toml"), "{e}");
    }
}
