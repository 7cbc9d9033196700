//! No heap allocation in `measure()` of the four updates or in `push()` of the field detectors.
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::sync::atomic::Ordering;

use common::magyq_layout;
use magyq_ekf::{Ekf, UpdateOutcome};
use magyq_geometry::{Frame, Quat, gyro_quaternion, identity};
use magyq_measurement::{
    AguSpec, MaruSpec, MeasurementModelSpec, QsfAccelerationSpec, QsfMagneticSpec,
};
use magyq_sensors::{
    AccelerationFieldSpec, Detector, DetectorInput, Epoch, GyroQuatBiasUsed, ImuSample,
    MagneticFieldSpec, Propagation, SinceReading, StaticWindow,
};
use magyq_spec::KeyPath;
use nalgebra::Vector3;

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCS, TRACKED};

#[test]
fn updates_and_detectors_do_not_allocate_per_sample() {
    let layout = magyq_layout();
    let root = KeyPath::root();
    let mut updates = [
        QsfMagneticSpec::default().build(&root, &layout).unwrap(),
        QsfAccelerationSpec::default().build(&root, &layout).unwrap(),
        MaruSpec { include_gyro_noise: true, ..Default::default() }.build(&root, &layout).unwrap(),
        AguSpec { include_gyro_noise: true, ..Default::default() }.build(&root, &layout).unwrap(),
    ];
    let mut detectors: [Box<dyn Detector>; 2] = [
        Box::new(MagneticFieldSpec::default().build_detector(&root).unwrap()),
        Box::new(AccelerationFieldSpec::default().build_detector(&root).unwrap()),
    ];
    let window = StaticWindow {
        acc_mean_b: Vector3::new(0.0, 0.0, -9.81),
        mag_mean_b_ut: Some(Vector3::new(20.0, 0.0, 40.0)),
        gyro_mean_b: Vector3::zeros(),
        n_samples: 1,
        duration_s: 0.5,
        from_rest: true,
    };
    for d in &mut detectors {
        d.on_initialised(&identity(), &window, Frame::Ned);
    }
    let mut ekf = Ekf::new(layout, 6);
    ekf.set_p_diagonal(0, &[1e-6; 11]);
    let gyro = Vector3::new(1e-3, -2e-3, 1e-3);
    let q_w = gyro_quaternion(&gyro, 0.01);
    let bias = Vector3::zeros();
    let mut previous: Option<ImuSample> = None;
    let (mut mag_since, mut acc_since): (Option<SinceReading>, Option<SinceReading>) = (None, None);
    let mut applied = [0usize; 4];
    TRACKED.with(|t| t.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    for i in 0..200i64 {
        let sample = ImuSample {
            t_ns: i * 10_000_000,
            gyro_b: Some(gyro),
            acc_b: Some(Vector3::new(0.0, 0.0, -9.81)),
            mag_b_ut: Some(Vector3::new(20.0, 0.0, 40.0)),
        };
        let x = ekf.x();
        let q = Quat::new(x[0], x[1], x[2], x[3]);
        let input = DetectorInput { sample: &sample, q_nav_from_body: Some(&q), acc_bias_b: &bias };
        let mag = detectors[0].push(&input);
        let acc = detectors[1].push(&input);
        let mut epoch = Epoch {
            index: i as u64,
            dt_s: 0.01,
            sample,
            previous,
            propagation: Some(Propagation {
                increment: q_w,
                gyro_quat_bias: Some(GyroQuatBiasUsed { bias: Quat::zeros(), scale: 1.0 }),
                accel_bias_decay: Some(Vector3::repeat(1e-4)),
                dt_s: 0.01,
            }),
            mag,
            acc,
            mag_since: None,
            acc_since: None,
        };
        // as the pipeline does: chain this step into the previous readings, every other
        // magnetometer reading dropped (two-step gaps)
        let step = epoch.propagation.unwrap();
        for s in [&mut mag_since, &mut acc_since].into_iter().flatten() {
            s.push(&step);
        }
        if i % 2 == 1 {
            epoch.sample.mag_b_ut = None;
        }
        (epoch.mag_since, epoch.acc_since) = (mag_since, acc_since);
        for (k, u) in updates.iter_mut().enumerate() {
            if ekf.update(u.as_mut(), &epoch).unwrap().outcome == UpdateOutcome::Applied {
                applied[k] += 1;
            }
        }
        if let Some(m) = epoch.sample.mag_b_ut {
            mag_since = Some(SinceReading::new(m, sample.t_ns, &mag, bias));
        }
        if let Some(a) = epoch.sample.acc_b {
            acc_since = Some(SinceReading::new(a, sample.t_ns, &acc, bias));
        }
        previous = Some(sample);
    }
    let allocs = ALLOCS.load(Ordering::Relaxed) - before;
    TRACKED.with(|t| t.set(false));
    assert_eq!(allocs, 0, "heap allocations in measure()/push()");
    // 150 epochs in a period, every other one with a magnetometer reading
    assert!(applied.iter().all(|&n| n > 70), "every update ran: {applied:?}");
    assert!(applied[2] >= 74, "MARU across the two-step gaps: {applied:?}");
}
