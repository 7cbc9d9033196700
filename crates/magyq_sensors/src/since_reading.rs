//! What happened since the last reading of one field sensor: the gyroscope quaternions chained
//! over the propagation steps in between (Eqs 29–31), so MARU and AGU (Eqs 39–46) can compare
//! a reading with the previous one of the same sensor when that one is several epochs old
//! (a magnetometer slower than the gyroscope, a held or dropped sample).

use magyq_geometry::{GeometryError, Quat, c_matrix, identity, m_matrix, normalize, quat_mul};
use nalgebra::{Matrix3x4, Matrix4, Vector3};

use crate::epoch::FieldState;
use crate::propagation::Propagation;

/// Q = q̂_ω,1 ⊗ q̂_ω,2 ⊗ … ⊗ q̂_ω,n, the body rotation over n propagation steps (Eq 31 chained:
/// q_b^n(t_n) = q_b^n(t_0) ⊗ Q), with its first-order dependence on the gyro quaternion bias.
///
/// Step i used q̂_ω,i = normalize(q_yg,i − s_i b̂_i) (Eq 30, s_i = dt_i/Ts₀) with the bias
/// estimate b̂_i of that moment. In the paper's error model (Eq 20, δq_ω = −s·δb_qω) the
/// rotation for a bias b is, to first order,
///
/// ```text
/// Q(b) ≈ Q − J b + E,   J = −∂Q/∂b_qω = Σ_i s_i M(Q_{i−1}) C(q̂_ω,i+1 ⊗ … ⊗ q̂_ω,n),
///                       E = Σ_i s_i M(Q_{i−1}) C(q̂_ω,i+1 ⊗ … ⊗ q̂_ω,n) b̂_i
/// ```
///
/// (M, C of Eq 5), built recursively: J_n = C(q̂_ω,n) J_{n−1} + s_n M(Q_{n−1}), likewise E.
/// E − J b = 0 when every step used b; for one step Q = q̂_ω and J = s·I (Eq 42's −h3
/// column scale). No allocation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AccumulatedRotation {
    q: Quat,
    j: Matrix4<f64>,
    e: Quat,
    steps: u32,
    elapsed_s: f64,
}

impl Default for AccumulatedRotation {
    fn default() -> Self {
        Self::identity()
    }
}

impl AccumulatedRotation {
    /// No rotation yet (zero steps).
    pub fn identity() -> Self {
        Self { q: identity(), j: Matrix4::zeros(), e: Quat::zeros(), steps: 0, elapsed_s: 0.0 }
    }

    /// Appends one step: increment q̂_ω (unit), bias scale s = dt/Ts₀ (0 when the increment
    /// does not depend on b_qω), the bias b̂_qω the step subtracted, and its duration, s.
    pub fn push(&mut self, q_w: &Quat, bias_scale: f64, bias_used: &Quat, dt_s: f64) {
        if self.steps == 0 {
            // From the identity (M(1) = I, J = E = 0): the same values without the products.
            self.q = *q_w;
            self.j = Matrix4::from_diagonal_element(bias_scale);
            self.e = bias_used * bias_scale;
            self.steps = 1;
            self.elapsed_s = dt_s;
            return;
        }
        let c = c_matrix(q_w);
        let m_prev = m_matrix(&self.q) * bias_scale;
        self.j = c * self.j + m_prev;
        self.e = c * self.e + m_prev * bias_used;
        self.q = quat_mul(&self.q, q_w);
        self.steps = self.steps.saturating_add(1);
        self.elapsed_s += dt_s;
    }

    /// The product of the increments as they were propagated.
    pub fn propagated(&self) -> Quat {
        self.q
    }

    /// The rotation re-linearised at the bias `b_qw` of the current state, normalised:
    /// normalize(Q − J b + E).
    ///
    /// # Errors
    /// The corrected quaternion is zero or not finite.
    #[inline]
    pub fn at_bias(&self, b_qw: &Quat) -> Result<Quat, GeometryError> {
        // one step: J = s·I, and J b = s b exactly (the other terms of the product are zeros)
        let jb = if self.steps == 1 { b_qw * self.j[(0, 0)] } else { self.j * b_qw };
        normalize(&(self.q - jb + self.e))
    }

    /// J = −∂Q/∂b_qω (4 × 4); the MARU/AGU bias columns are −h3(Q, ·)·J (Eqs 42, 46).
    pub fn bias_jacobian(&self) -> &Matrix4<f64> {
        &self.j
    }

    /// `h`·J for a 3 × 4 `h`: the MARU/AGU bias columns −h3(Q, ·)·J (Eqs 42, 46). For one
    /// step J = s·I and this is s·h, the product without its zero terms.
    #[inline]
    pub fn times_bias_jacobian(&self, h: &Matrix3x4<f64>) -> Matrix3x4<f64> {
        if self.steps == 1 { h * self.j[(0, 0)] } else { h * self.j }
    }

    /// Propagation steps chained.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Time covered, s.
    pub fn elapsed_s(&self) -> f64 {
        self.elapsed_s
    }
}

/// The last reading of one field sensor (magnetometer or accelerometer) and the propagation
/// since: what MARU (Eqs 40–42) and AGU (Eqs 44–46) need when that reading is several epochs
/// old. The pipeline starts one at every epoch that has the sensor's reading (after its
/// updates) and chains every following propagation into it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SinceReading {
    /// The reading y(t_j), body frame (µT or m/s²).
    pub reading: Vector3<f64>,
    /// Time stamp of the reading, ns.
    pub t_ns: i64,
    /// The sensor's detector was in a quasi-static period at t_j.
    pub in_period: bool,
    /// That period's id (MARU/AGU need the same period at t_j and now).
    pub period_id: u64,
    /// b̂_a(t_j), the accelerometer bias estimate after the updates of t_j (Eq 45), m/s².
    pub accel_bias_b: Vector3<f64>,
    /// The gyroscope quaternions chained since t_j.
    pub rotation: AccumulatedRotation,
    /// Accumulated β·Ts of Eq 28 per axis: b_a(now) = (1 − d) b_a(t_j), d = 1 − Π(1 − β_i dt).
    pub accel_bias_decay: Vector3<f64>,
}

impl SinceReading {
    /// Starts at a reading, with its detector state and the bias estimate after its updates.
    pub fn new(
        reading: Vector3<f64>,
        t_ns: i64,
        state: &FieldState,
        accel_bias_b: Vector3<f64>,
    ) -> Self {
        Self {
            reading,
            t_ns,
            in_period: state.in_period,
            period_id: state.period_id,
            accel_bias_b,
            rotation: AccumulatedRotation::identity(),
            accel_bias_decay: Vector3::zeros(),
        }
    }

    /// Chains one propagation step (math §8: the rotation of Eqs 40, 44 and the decay of
    /// Eq 46 over several steps).
    pub fn push(&mut self, step: &Propagation) {
        let (bias_scale, bias) = step.bias_terms();
        self.rotation.push(&step.increment, bias_scale, &bias, step.dt_s);
        if let Some(d) = step.accel_bias_decay {
            self.accel_bias_decay += d - self.accel_bias_decay.component_mul(&d);
        }
    }

    /// Both ends lie in one quasi-static period of the detector: in a period at t_j and now,
    /// with the same id (a period that closed and reopened has a new id).
    pub fn same_period(&self, now: &FieldState) -> bool {
        self.in_period && now.in_period && self.period_id == now.period_id
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_geometry::gyro_quaternion;

    /// Gyro quaternions, bias scales and the bias b̂_i each step used: b0 + eps·(varying).
    fn steps(eps: f64) -> Vec<(Quat, f64, Quat)> {
        let b0 = Quat::new(0.0, 1e-4, -2e-4, 0.5e-4);
        [(0.3, -0.5, 0.8), (1.2, 0.4, -0.9), (-2.0, 0.1, 0.3), (0.05, 3.0, -1.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y, z))| {
                let k = i as f64 - 1.5;
                let b = b0 + Quat::new(0.0, k, -1.0, 0.5 * k * k) * eps;
                let s = 1.0 + 0.25 * i as f64;
                (gyro_quaternion(&Vector3::new(x, y, z), 0.01 * s), s, b)
            })
            .collect()
    }

    /// Π normalize(q_yg,i − s_i b) with one bias `b` for every step.
    fn product(eps: f64, b: &Quat) -> Quat {
        steps(eps).iter().fold(identity(), |acc, (q_yg, s, _)| {
            quat_mul(&acc, &normalize(&(q_yg - b * *s)).unwrap())
        })
    }

    fn accumulate(eps: f64) -> AccumulatedRotation {
        let mut acc = AccumulatedRotation::identity();
        for (q_yg, s, b) in steps(eps) {
            acc.push(&normalize(&(q_yg - b * s)).unwrap(), s, &b, 0.01 * s);
        }
        acc
    }

    #[test]
    fn one_step_is_the_increment_with_scale_times_identity() {
        let (q_yg, s, b) = steps(1e-5)[1];
        let q_w = normalize(&(q_yg - b * s)).unwrap();
        let mut acc = AccumulatedRotation::identity();
        acc.push(&q_w, s, &b, 0.0125);
        assert_eq!(acc.propagated(), q_w);
        assert!((acc.bias_jacobian() - Matrix4::identity() * s).abs().max() < 1e-15);
        assert!((acc.at_bias(&b).unwrap() - q_w).norm() < 1e-15);
        assert_eq!((acc.steps(), acc.elapsed_s()), (1, 0.0125));
    }

    #[test]
    fn bias_jacobian_matches_finite_differences_over_four_steps() {
        let acc = accumulate(1e-5);
        // the unnormalised chain Π (q̂_ω,i − s_i δb) of the paper's error model (Eq 20)
        let q_hats: Vec<(Quat, f64)> =
            steps(1e-5).iter().map(|(q, s, b)| (normalize(&(q - b * *s)).unwrap(), *s)).collect();
        let chain =
            |d: &Quat| q_hats.iter().fold(identity(), |a, (q, s)| quat_mul(&a, &(q - d * *s)));
        let h = 1e-6;
        for k in 0..4 {
            let mut d = Quat::zeros();
            d[k] = h;
            let fd = (chain(&d) - chain(&-d)) / (2.0 * h);
            let col = -acc.bias_jacobian().column(k);
            assert!((fd - col).norm() < 1e-8, "column {k}: {fd} vs {col}");
        }
    }

    #[test]
    fn relinearised_rotation_tracks_a_changed_bias_to_second_order() {
        // each step used its own b̂_i (spread eps); at a common b (eps away from all of them)
        // the re-linearised rotation must match the product recomputed with b far better
        // than the propagated product, which is off by O(eps)
        let b0 = Quat::new(0.0, 1e-4, -2e-4, 0.5e-4);
        for eps in [1e-5, 1e-6] {
            let acc = accumulate(eps);
            let b = b0 + Quat::new(0.0, -0.7, 0.4, 0.9) * eps;
            let truth = product(eps, &b);
            let naive = (acc.propagated() - truth).norm();
            let relin = (acc.at_bias(&b).unwrap() - truth).norm();
            assert!(naive > 1.0 * eps, "eps {eps:e}: the bias change matters: {naive:e}");
            assert!(relin < 1e-4 * naive, "eps {eps:e}: {relin:e} vs {naive:e}");
        }
    }

    #[test]
    fn push_chains_the_record_and_compounds_the_decay() {
        let state = FieldState { in_period: true, period_id: 4, ..FieldState::default() };
        let mut since = SinceReading::new(Vector3::new(1.0, 2.0, 3.0), 5, &state, Vector3::zeros());
        let step = Propagation {
            accel_bias_decay: Some(Vector3::new(0.1, 0.0, 0.5)),
            ..Propagation::rotation_only(identity(), 0.01)
        };
        since.push(&step);
        since.push(&step);
        let d = since.accel_bias_decay;
        assert!((d - Vector3::new(1.0 - 0.81, 0.0, 0.75)).norm() < 1e-15);
        assert_eq!((since.rotation.steps(), since.rotation.elapsed_s()), (2, 0.02));
        // no bias in the record: the chain does not depend on b_qω
        assert_eq!(*since.rotation.bias_jacobian(), Matrix4::zeros());
        assert!(since.same_period(&state));
        assert!(!since.same_period(&FieldState { period_id: 5, ..state }));
        assert!(!since.same_period(&FieldState { in_period: false, ..state }));
    }

    #[test]
    fn push_takes_the_bias_and_its_scale_from_the_record() {
        let b = Quat::new(0.0, 1e-4, -2e-4, 3e-4);
        let step = Propagation {
            gyro_quat_bias: Some(crate::propagation::GyroQuatBiasUsed { bias: b, scale: 1.5 }),
            ..Propagation::rotation_only(identity(), 0.015)
        };
        let mut since =
            SinceReading::new(Vector3::x(), 0, &FieldState::default(), Vector3::zeros());
        since.push(&step);
        assert_eq!(*since.rotation.bias_jacobian(), Matrix4::from_diagonal_element(1.5));
        // one step at its own bias: Q − J b + E = Q
        assert!((since.rotation.at_bias(&b).unwrap() - identity()).norm() < 1e-15);
        assert_eq!(since.accel_bias_decay, Vector3::zeros());
    }
}
