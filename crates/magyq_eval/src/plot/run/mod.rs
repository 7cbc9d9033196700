//! The timeline plot of one run (`magyq run --plot`): attitude vs truth, heading error, bias
//! estimates, detector flags and gated updates, on one time axis.

mod columns;
mod draw;
mod events;
mod recorder;

pub use draw::write_run_plot;
pub use recorder::{RunPlotData, RunPlotRecorder};

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_filters::Estimate;
    use magyq_geometry::{EulerZyx, Frame, quat_from_euler_zyx};
    use magyq_io::{Record, Truth};
    use magyq_sensors::ImuSample;

    #[test]
    fn records_and_draws_every_panel() {
        let names: Vec<String> =
            ["initialised", "det.mag.in_period", "upd.0.qsf_magnetic.status", "x.gyro_bias[2]"]
                .map(String::from)
                .to_vec();
        let mut rec = RunPlotRecorder::new(&names, Frame::Ned, 200);
        for k in 0..5000 {
            let t = k as f64 * 0.01;
            let q = quat_from_euler_zyx(&EulerZyx {
                roll_rad: 0.1,
                pitch_rad: 0.2,
                yaw_rad: 0.3 * t.sin(),
            });
            let record = Record {
                index: k,
                sample: ImuSample { t_ns: (t * 1e9) as i64, ..Default::default() },
                truth: Some(Truth { q_nav_from_body: Some(q), frame: Frame::Ned, scored: true }),
            };
            let est =
                Estimate { t_ns: record.sample.t_ns, q_nav_from_body: (k > 100).then_some(q) };
            let status = if k == 2345 { 2.0 } else { f64::from(u8::from(k % 7 == 0)) };
            rec.push(&record, &est, &[1.0, f64::from(u8::from(k > 1000)), status, 1e-3]);
        }
        let d = rec.finish();
        assert!(d.has_truth && d.t_s.len() <= 400);
        assert_eq!(d.bias.len(), 1);
        assert_eq!(
            d.updates[0].1.iter().filter(|c| **c == 2.0).count(),
            1,
            "the gated epoch is kept"
        );
        let dir = tempfile::tempdir().unwrap();
        let p = std::env::var_os("MAGYQ_KEEP_PLOT")
            .map_or_else(|| dir.path().join("run.svg"), Into::into);
        write_run_plot(&p, "magyq on test", &d).unwrap().publish().unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        for needle in [
            "magyq on test",
            "attitude: estimate vs reference",
            "heading error",
            "bias estimate: gyro_bias",
            "rad/s",
            "update 0.qsf_magnetic",
            "det.mag.in_period",
            "#D62728",
        ] {
            assert!(svg.to_uppercase().contains(&needle.to_uppercase()), "{needle}");
        }
    }
}
