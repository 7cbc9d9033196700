//! Config overlays (`extends = "base.toml"`, issue 18 item 7): what merges, what replaces, and
//! where the errors of a merged config stand.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_filters::overlay::{self, Source, join_normalised};
use magyq_filters::{ConfigError, FilterConfig};

const BASE: &str = include_str!("../../../configs/mekf_robust.toml");

/// A loader over in-memory files named by path.
fn files(list: Vec<(&'static str, String)>) -> impl Fn(&str, &str) -> Result<Source, ConfigError> {
    move |reference: &str, from: &str| {
        let path = join_normalised(from, reference);
        list.iter()
            .find(|(p, _)| *p == path)
            .map(|(p, t)| Source { file: (*p).to_owned(), text: t.clone() })
            .ok_or(ConfigError::Read { file: path, reason: "no such file".into() })
    }
}

fn value(text: &str) -> toml::Value {
    toml::from_str(text).unwrap()
}

/// The base with `edit` applied to its parsed form.
fn edited(edit: impl FnOnce(&mut toml::Value)) -> toml::Value {
    let mut v = value(BASE);
    edit(&mut v);
    v
}

fn merged(overlay_text: &str) -> toml::Value {
    let load = files(vec![("configs/mekf_robust.toml", BASE.to_owned())]);
    let r = overlay::resolve(overlay_text, "configs/tyrex/x.toml", &load).unwrap().unwrap();
    assert_eq!(r.sources.len(), 2);
    value(&r.text)
}

#[test]
fn an_overlay_changes_its_keys_and_keeps_the_rest() {
    let text = "extends = \"../mekf_robust.toml\"\nname = \"x\"\n\
                [filter.process]\ninitial_attitude_std_rad = 0.2\n\
                [filter.updates.1]\nsigma_density_rad_sqrt_s = 0.07\n";
    let want = edited(|v| {
        v["name"] = "x".into();
        v["filter"]["process"]["initial_attitude_std_rad"] = 0.2.into();
        v["filter"]["updates"][1]["sigma_density_rad_sqrt_s"] = 0.07.into();
    });
    assert_eq!(merged(text), want);
    // the same keys as the base: the base itself
    let same = merged("extends = \"../mekf_robust.toml\"\n");
    assert_eq!(same, value(BASE));
    // and it parses and builds as a filter config, reading the base from `load`
    let load = files(vec![("configs/mekf_robust.toml", BASE.to_owned())]);
    let cfg = FilterConfig::from_toml_str_with(text, "configs/tyrex/x.toml", &load).unwrap();
    assert_eq!(cfg.name, "x");
    cfg.build().unwrap();
}

#[test]
fn a_part_of_another_kind_or_an_array_replaces_the_base_whole() {
    // another kind: none of the old process model's keys survive
    let text = "extends = \"../mekf_robust.toml\"\n[filter.process]\nkind = \"gyro_quaternion\"\n";
    let m = merged(text);
    let process = m["filter"]["process"].as_table().unwrap();
    assert_eq!(process.len(), 1, "{process:?}");
    // the same kind merges
    let text = "extends = \"../mekf_robust.toml\"\n[filter.process]\n\
                kind = \"rotation_error_kinematics\"\ninitial_attitude_std_rad = 0.3\n";
    let m = merged(text);
    assert_eq!(m["filter"]["process"]["gyro_sample"].as_str(), Some("current"));
    assert_eq!(m["filter"]["process"]["initial_attitude_std_rad"].as_float(), Some(0.3));
    // an array replaces the array
    let text = "extends = \"../mekf_robust.toml\"\n[[filter.updates]]\nkind = \"zero_rate\"\n";
    let m = merged(text);
    let kinds: Vec<_> = m["filter"]["updates"].as_array().unwrap().iter().collect();
    assert_eq!(kinds.len(), 1);
    // an element of another kind replaces that element
    let text = "extends = \"../mekf_robust.toml\"\n[filter.updates.2]\nkind = \"agu\"\n";
    let m = merged(text);
    assert_eq!(m["filter"]["updates"][2].as_table().unwrap().len(), 1);
    assert_eq!(m["filter"]["updates"][1]["kind"].as_str(), Some("heading_magnetic"));
}

#[test]
fn chains_are_followed_and_cycles_refused() {
    let mid = "extends = \"../mekf_robust.toml\"\nname = \"mid\"\n\
               [filter.process]\ninitial_attitude_std_rad = 0.2\n";
    let top = "extends = \"mid.toml\"\nname = \"top\"\n";
    let load = files(vec![
        ("configs/mekf_robust.toml", BASE.to_owned()),
        ("configs/tyrex/mid.toml", mid.to_owned()),
    ]);
    let r = overlay::resolve(top, "configs/tyrex/top.toml", &load).unwrap().unwrap();
    let files_read: Vec<&str> = r.sources.iter().map(|s| s.file.as_str()).collect();
    assert_eq!(
        files_read,
        ["configs/tyrex/top.toml", "configs/tyrex/mid.toml", "configs/mekf_robust.toml"]
    );
    let m = value(&r.text);
    assert_eq!(m["name"].as_str(), Some("top"));
    assert_eq!(m["filter"]["process"]["initial_attitude_std_rad"].as_float(), Some(0.2));
    // a → b → a
    let load = files(vec![
        ("c/a.toml", "extends = \"b.toml\"\n".to_owned()),
        ("c/b.toml", "extends = \"a.toml\"\n".to_owned()),
    ]);
    let e = overlay::resolve("extends = \"b.toml\"\n", "c/a.toml", &load).unwrap_err();
    assert!(e.to_string().contains("extends itself"), "{e}");
}

#[test]
fn errors_name_the_file_line_and_key() {
    let load = files(vec![("configs/mekf_robust.toml", BASE.to_owned())]);
    let parse = |text: &str| {
        FilterConfig::from_toml_str_with(text, "configs/tyrex/x.toml", &load)
            .unwrap_err()
            .to_string()
    };
    // a missing base
    let e = parse("extends = \"../nope.toml\"\n");
    assert!(e.contains("configs/nope.toml") && e.contains("no such file"), "{e}");
    // extends must be a string
    let e = parse("name = \"x\"\nextends = 3\n");
    assert!(e.starts_with("configs/tyrex/x.toml:2:") && e.contains("extends"), "{e}");
    // an index beyond the base's array
    let e = parse("extends = \"../mekf_robust.toml\"\n[filter.updates.7]\nkind = \"agu\"\n");
    assert!(
        e.contains("filter.updates") && e.contains("index 7") && e.contains("3 elements"),
        "{e}"
    );
    // a misspelled key of the overlay: at its line in the overlay
    let e = parse("extends = \"../mekf_robust.toml\"\n\n[filter.process]\ninitial_atitude = 0.2\n");
    assert!(e.starts_with("configs/tyrex/x.toml:4:"), "{e}");
    assert!(e.contains("initial_atitude"), "{e}");
    // a value of the overlay out of range: a build error at the overlay's line
    let text = "extends = \"../mekf_robust.toml\"\n[filter.updates.1]\n\
                sigma_density_rad_sqrt_s = -1.0\n";
    let cfg = FilterConfig::from_toml_str_with(text, "configs/tyrex/x.toml", &load).unwrap();
    let Err(e) = cfg.build() else { panic!("builds") };
    let e = ConfigError::spec_with("configs/tyrex/x.toml", text, e, &load).to_string();
    assert!(e.starts_with("configs/tyrex/x.toml:3:"), "{e}");
    assert!(e.contains("filter.updates[1].sigma_density_rad_sqrt_s"), "{e}");
    // a key the overlay does not write: at its line in the base
    let bad_base = BASE.replace("tau_s = 3.0 ", "tau_s = -3.0 ");
    assert_ne!(bad_base, BASE);
    let load = files(vec![("configs/mekf_robust.toml", bad_base.clone())]);
    let text = "extends = \"../mekf_robust.toml\"\nname = \"x\"\n";
    let cfg = FilterConfig::from_toml_str_with(text, "configs/tyrex/x.toml", &load).unwrap();
    let Err(e) = cfg.build() else { panic!("builds") };
    let e = ConfigError::spec_with("configs/tyrex/x.toml", text, e, &load).to_string();
    let line = bad_base.lines().position(|l| l.starts_with("tau_s = -3.0")).unwrap() + 1;
    assert!(e.starts_with(&format!("configs/mekf_robust.toml:{line}:")), "{e}");
}

#[test]
fn the_disk_loader_reads_the_base_beside_the_config() {
    let dir = std::env::temp_dir().join(format!("magyq-overlay-{}", std::process::id()));
    let sub = dir.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let top = sub.join("top.toml");
    std::fs::write(&top, "extends = \"../base.toml\"\nname = \"top\"\n").unwrap();
    let cfg = FilterConfig::from_file(&top).unwrap();
    assert_eq!(cfg.name, "top");
    assert_eq!(cfg.to_toml().unwrap(), {
        let mut full = FilterConfig::from_toml_str(BASE, "base.toml").unwrap();
        full.name = "top".into();
        full.to_toml().unwrap()
    });
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_toml_is_reported_as_before_and_a_malformed_base_at_its_line() {
    let load = files(vec![("c/base.toml", "name = \"b\"\n[filter\nkind = 1\n".to_owned())]);
    // the config itself: the parser's error at its line, whether or not it would extend
    let e = FilterConfig::from_toml_str_with("name = \"x\"\nfilter = [\n", "c/x.toml", &load)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("c/x.toml:"), "{e}");
    // a base that is not TOML: its own file and line
    let e = FilterConfig::from_toml_str_with("extends = \"base.toml\"\n", "c/x.toml", &load)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("c/base.toml:2:"), "{e}");
}
