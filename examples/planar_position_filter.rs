//! The engine alone, for another navigation problem: a planar PDR position filter that fuses
//! step displacements with occasional position fixes and learns the offset between the
//! device heading and the walking direction.
//!
//! State x = [p_n, p_e (m), δ (rad)]: position north/east and the heading offset, all `Vector`
//! blocks. One step of length L along the measured heading ψ moves the walker along ψ + δ:
//!
//! ```text
//! p⁺ = p + L (cos(ψ+δ), sin(ψ+δ)),   δ⁺ = δ
//! F  = [[1, 0, −L sin(ψ+δ)], [0, 1, L cos(ψ+δ)], [0, 0, 1]]
//! Q  = G diag(σ_L², σ_ψ²) Gᵀ + diag(0, 0, σ_δ²),   G = [[cos, −L sin], [sin, L cos], [0, 0]]
//! ```
//!
//! and a fix z = p + n (σ_fix) gives y = z − p, H = [I2 0]. Run it with
//!
//! ```text
//! cargo run --release --example planar_position_filter
//! ```
//!
//! It prints the mean position errors of dead reckoning and of the filter, and the learned
//! offset; `cargo test --example planar_position_filter` checks them and F against finite
//! differences.

use magyq::ekf::{BlockKind, Ekf, EkfError, MatWriter, MeasurementModel, ModelError};
use magyq::ekf::{ProcessModel, StateLayout};

/// One detected step: its length and the device heading (from north towards east).
#[derive(Debug, Clone, Copy)]
struct Step {
    length_m: f64,
    heading_rad: f64,
}

/// A position fix, north/east metres.
#[derive(Debug, Clone, Copy)]
struct Fix {
    north_m: f64,
    east_m: f64,
}

/// The step process model above.
struct StepModel {
    sigma_length_m: f64,
    sigma_heading_rad: f64,
    sigma_offset_rad: f64,
}

impl StepModel {
    /// p⁺ for state `x` and step `s` (the mean propagation; F is its derivative).
    fn propagate(s: &Step, x: &[f64]) -> [f64; 3] {
        let (sin, cos) = (s.heading_rad + x[2]).sin_cos();
        [x[0] + s.length_m * cos, x[1] + s.length_m * sin, x[2]]
    }

    /// F = ∂p⁺/∂x, row-major.
    fn transition(s: &Step, x: &[f64]) -> [[f64; 3]; 3] {
        let (sin, cos) = (s.heading_rad + x[2]).sin_cos();
        let l = s.length_m;
        [[1.0, 0.0, -l * sin], [0.0, 1.0, l * cos], [0.0, 0.0, 1.0]]
    }
}

impl ProcessModel<Step> for StepModel {
    fn name(&self) -> &str {
        "step"
    }

    fn predict(
        &mut self,
        s: &Step,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        for (i, row) in Self::transition(s, x).iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                if *v != 0.0 {
                    f.set(i, j, *v);
                }
            }
        }
        let (sin, cos) = (s.heading_rad + x[2]).sin_cos();
        let l = s.length_m;
        // G diag(σ_L², σ_ψ²) Gᵀ: along the step σ_L, across it L σ_ψ
        let (a, b) = (self.sigma_length_m.powi(2), (l * self.sigma_heading_rad).powi(2));
        q.set(0, 0, a * cos * cos + b * sin * sin);
        q.set(1, 1, a * sin * sin + b * cos * cos);
        q.set(0, 1, (a - b) * sin * cos);
        q.set(1, 0, (a - b) * sin * cos);
        q.set(2, 2, self.sigma_offset_rad.powi(2));
        x.copy_from_slice(&Self::propagate(s, x));
        Ok(())
    }
}

/// The position-fix measurement model.
struct FixModel {
    sigma_m: f64,
}

impl MeasurementModel<Fix> for FixModel {
    fn name(&self) -> &str {
        "fix"
    }

    fn dim(&self) -> usize {
        2
    }

    fn chi2_gate(&self) -> Option<f64> {
        Some(13.8) // χ²(2 dof) at 99.9 %: a fix 4 σ off is a blunder
    }

    fn measure(
        &mut self,
        z: &Fix,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        y[0] = z.north_m - x[0];
        y[1] = z.east_m - x[1];
        h.set(0, 0, 1.0);
        h.set(1, 1, 1.0);
        r.set_diagonal_block(0, &[self.sigma_m.powi(2); 2]);
        Ok(true)
    }
}

/// A small deterministic generator of standard normal numbers (xorshift64*, Box–Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// What one simulated walk gives.
#[derive(Debug)]
struct Outcome {
    /// Mean position error over the steps of dead reckoning on the measured steps, m.
    dead_reckoning_m: f64,
    /// Mean position error over the steps of the filter, m.
    filter_m: f64,
    /// The learned heading offset, rad.
    offset_rad: f64,
    /// Fixes applied and gated.
    fixes: (usize, usize),
}

/// Walks three laps of a 40 m × 20 m rectangle with the phone turned `offset_rad` from the
/// walking direction, a position fix every `fix_every` steps (and one blunder), and runs the
/// filter beside plain dead reckoning.
fn walk(offset_rad: f64, fix_every: usize, seed: u64) -> Result<Outcome, EkfError> {
    let layout = StateLayout::new().with_block("position", BlockKind::Vector, 2)?.with_block(
        "heading_offset",
        BlockKind::Vector,
        1,
    )?;
    let mut ekf = Ekf::new(layout, 2);
    ekf.set_p_diagonal(0, &[0.01, 0.01, 0.3f64.powi(2)]);
    let mut steps =
        StepModel { sigma_length_m: 0.03, sigma_heading_rad: 0.03, sigma_offset_rad: 1e-4 };
    let mut fixes = FixModel { sigma_m: 1.5 };
    let mut rng = Normal(seed);
    let (mut truth, mut dr) = ([0.0f64; 2], [0.0f64; 2]);
    let (mut applied, mut gated) = (0, 0);
    let legs = [(0.0, 40.0), (90.0f64, 20.0), (180.0, 40.0), (270.0, 20.0)];
    let mut k = 0usize;
    let err = |p: [f64; 2], t: [f64; 2]| ((p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2)).sqrt();
    let (mut sum_dr, mut sum_filter) = (0.0, 0.0);
    for _lap in 0..3 {
        for (course_deg, leg_m) in legs {
            let course = course_deg.to_radians();
            for _ in 0..(leg_m / 0.7) as usize {
                k += 1;
                let length = 0.7;
                truth[0] += length * course.cos();
                truth[1] += length * course.sin();
                let step = Step {
                    length_m: length * (1.0 + 0.03 * rng.sample()),
                    heading_rad: course - offset_rad + 0.03 * rng.sample(),
                };
                dr[0] += step.length_m * step.heading_rad.cos();
                dr[1] += step.length_m * step.heading_rad.sin();
                ekf.predict(&mut steps, &step)?;
                if k.is_multiple_of(fix_every) {
                    let blunder = if k == 5 * fix_every { 30.0 } else { 0.0 };
                    let fix = Fix {
                        north_m: truth[0] + 1.5 * rng.sample() + blunder,
                        east_m: truth[1] + 1.5 * rng.sample(),
                    };
                    match ekf.update(&mut fixes, &fix)?.outcome {
                        magyq::ekf::UpdateOutcome::Applied => applied += 1,
                        magyq::ekf::UpdateOutcome::Gated => gated += 1,
                        _ => {}
                    }
                }
                sum_dr += err(dr, truth);
                sum_filter += err([ekf.x()[0], ekf.x()[1]], truth);
            }
        }
    }
    Ok(Outcome {
        dead_reckoning_m: sum_dr / k as f64,
        filter_m: sum_filter / k as f64,
        offset_rad: ekf.x()[2],
        fixes: (applied, gated),
    })
}

fn main() -> Result<(), EkfError> {
    let o = walk(8f64.to_radians(), 20, 7)?;
    println!(
        "dead reckoning {:.2} m, filter {:.2} m, learned offset {:.2}° (true 8°), fixes applied {} gated {}",
        o.dead_reckoning_m,
        o.filter_m,
        o.offset_rad.to_degrees(),
        o.fixes.0,
        o.fixes.1
    );
    Ok(())
}

#[cfg(test)]
#[allow(clippy::expect_used)] // tests: failing loudly is the point
mod tests {
    use super::*;
    use magyq::ekf::numdiff::jacobian_central;

    #[test]
    fn transition_matches_finite_differences() {
        let s = Step { length_m: 0.8, heading_rad: 2.1 };
        let x = [3.0, -4.0, 0.2];
        let f = StepModel::transition(&s, &x);
        let num = jacobian_central(
            |x, out| out.copy_from_slice(&StepModel::propagate(&s, x)),
            &x,
            3,
            1e-6,
        );
        for (i, row) in f.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!((v - num[(i, j)]).abs() < 1e-8, "F({i},{j}) {v} vs {}", num[(i, j)]);
            }
        }
    }

    #[test]
    fn fixes_bound_the_error_and_teach_the_offset() {
        let o = walk(8f64.to_radians(), 20, 7).expect("walk");
        assert!(o.dead_reckoning_m > 3.0, "dead reckoning drifts with the offset: {o:?}");
        assert!(o.filter_m < 0.5 * o.dead_reckoning_m && o.filter_m < 1.5, "{o:?}");
        assert!((o.offset_rad.to_degrees() - 8.0).abs() < 1.5, "{o:?}");
        assert_eq!(o.fixes.1, 1, "the blunder is gated: {o:?}");
    }
}
