//! A spike inside the initial static window (a dropped accelerometer sample of 100 m/s², a
//! 500 µT magnetometer spike) does not enter the starting attitude: the filters that start
//! from TRIAD on the static window start where they would without it, and count the readings
//! they left out.

mod common;

use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::geometry::Quat;
use magyq::sensors::ImuSample;
use nalgebra::Vector3;

/// 3 s at rest at 100 Hz, tilted and turned (no reading along an axis alone).
fn static_start(spikes: bool) -> Vec<ImuSample> {
    (0..300)
        .map(|k| {
            let mut acc = Vector3::new(1.2, -2.1, 9.5);
            // alternating by 1e-4 µT: a triad repeated exactly would be a held reading
            let mut mag = Vector3::new(18.0 + if k % 2 == 0 { 1e-4 } else { -1e-4 }, 9.0, 41.0);
            if spikes && k == 20 {
                acc = Vector3::new(100.0, 0.0, 0.0);
            }
            if spikes && k == 35 {
                mag = Vector3::new(500.0, 0.0, 0.0);
            }
            ImuSample {
                t_ns: k * 10_000_000,
                gyro_b: Some(Vector3::new(1e-3, -2e-3, 5e-4)),
                acc_b: Some(acc),
                mag_b_ut: Some(mag),
            }
        })
        .collect()
}

/// The first estimate, the index it came at, and the filter.
fn start(config: &str, samples: &[ImuSample]) -> (Quat, u64, Box<dyn Filter>) {
    magyq::link_all_parts();
    let path = common::config(config);
    let (_, mut f) = FilterConfig::load_and_build(&path).unwrap_or_else(|e| panic!("{e}"));
    for s in samples {
        if let Some(q) = f.step(s).unwrap_or_else(|e| panic!("{config}: {e}")).q_nav_from_body {
            let at = f.summary().initialised_at.unwrap_or(u64::MAX);
            return (q, at, f);
        }
    }
    panic!("{config} never initialised");
}

fn counter(f: &dyn Filter, name: &str) -> u64 {
    let c = f.summary().counters;
    c.iter().find(|(n, _)| n == name).map_or_else(|| panic!("no {name} in {c:?}"), |(_, v)| *v)
}

#[test]
fn spikes_in_the_static_window_leave_the_initial_attitude_unchanged() {
    for config in ["gyint.toml", "magyq.toml", "quest.toml", "mekf.toml"] {
        let (clean, at_clean, f_clean) = start(config, &static_start(false));
        let (spiked, at_spiked, f) = start(config, &static_start(true));
        // the rest detector waits until the spikes have left its window
        assert!(at_spiked > at_clean, "{config}: {at_spiked} vs {at_clean}");
        let angle_rad = 2.0 * clean.dot(&spiked).abs().min(1.0).acos();
        assert!(angle_rad < 1e-6, "{config}: starts {:.3}° apart", angle_rad.to_degrees());
        assert_eq!(counter(f.as_ref(), "init.rejected_acc"), 1, "{config}");
        assert_eq!(counter(f.as_ref(), "init.rejected_mag"), 1, "{config}");
        assert_eq!(counter(f_clean.as_ref(), "init.rejected_acc"), 0, "{config}");
    }
}
