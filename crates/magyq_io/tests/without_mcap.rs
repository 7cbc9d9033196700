//! magyq_io built without its `mcap` feature (`cargo test -p magyq_io --no-default-features`,
//! run by `.ci/run`): CSV layouts still read, an MCAP file, a bag folder and an MCAP output are
//! refused naming the feature, nothing is written.
#![cfg(not(feature = "mcap"))]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_io::{IoError, OutputHeader, create_output, open_input};

#[test]
fn mcap_inputs_and_outputs_are_refused_naming_the_feature_and_csv_still_reads() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("rec.bin");
    std::fs::write(&mcap, b"\x89MCAP0\r\n rest of a recording").unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    for (path, what) in [(&mcap, "an MCAP recording"), (&bag, "a ROS 2 bag folder")] {
        match open_input(path) {
            Err(e @ IoError::FeatureOff { .. }) => {
                let text = e.to_string();
                assert!(text.contains(what) && text.contains("`mcap` feature"), "{text}");
                assert!(text.contains(&path.display().to_string()), "{text}");
            }
            Err(e) => panic!("{}: {e}", path.display()),
            Ok(_) => panic!("{} opened", path.display()),
        }
    }
    let out = dir.path().join("est.mcap");
    let header = OutputHeader {
        version: "test",
        filter: "f",
        frame: magyq_geometry::Frame::Ned,
        diagnostic_names: &[],
        config_toml: None,
        input: "",
    };
    let err = create_output(&out, &header).err().expect("refused");
    assert!(err.to_string().contains("an MCAP output"), "{err}");
    assert!(!out.exists(), "nothing written");
    // a magyq-sim CSV still reads
    let csv = dir.path().join("sim.csv");
    std::fs::write(
        &csv,
        "# magyq-sim 0.1.0; scenario=t; rate_hz=100; seed=1; frame=ned; north=magnetic\n\
         t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,mag_x_ut,mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,field_n_ut,field_e_ut,field_d_ut,step,phase\n\
         0,0,0,0,0,0,-9.81,20,0,40,1,0,0,0,0,0,0,20,0,40,0,0\n\
         0.01,0,0,0,0,0,-9.81,20,0,40,1,0,0,0,0,0,0,20,0,40,0,0\n",
    )
    .unwrap();
    let rows: Vec<_> = open_input(&csv).unwrap().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 2);
}
