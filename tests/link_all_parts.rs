//! `link_all_parts` links every crate that holds parts: the registry it returns has parts of
//! each of them and of every category, in a stable order.

use magyq::spec::Category;

#[test]
fn every_part_crate_is_linked_and_every_category_has_parts() {
    let parts = magyq::link_all_parts();
    for cat in Category::ALL {
        assert!(parts.iter().any(|p| p.category == cat), "no {cat:?}");
    }
    for krate in ["magyq_sensors", "magyq_process", "magyq_measurement", "magyq_filters"] {
        let n = parts.iter().filter(|p| (p.type_name)().starts_with(krate)).count();
        assert!(n > 0, "no part of {krate}: {parts:?}");
    }
    let keys: Vec<_> = parts.iter().map(|p| (p.category, p.kind)).collect();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted, "by category, then kind");
}
