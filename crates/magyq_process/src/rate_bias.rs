//! The adapter the three rate-bias kinematics models share (additive quaternion, rotation
//! error, ZYX Euler angles): x = [attitude, b_ω], the TOML fields of the gyroscope noise and
//! the initial uncertainty (`rate_bias_spec!`), the rate hold, the
//! [`Propagation`] record, the saved memory and the engine and pipeline traits. A model
//! supplies only its kinematics ([`Kinematics`]).
//!
//! Every model has F = [[F_aa, G], [0, I3]] and Q = blkdiag(G·diag(N²/Ts)·Gᵀ, diag(σ_bω²)·Ts)
//! on [δattitude, δb] ([`RateBiasModel::assemble`]; math §6, Eq 28 for the σ²·Ts scaling).

use std::fmt::Debug;

use magyq_ekf::{BlockKind, MatWriter, ModelError, ProcessModel, StateLayout};
use magyq_geometry::Quat;
use magyq_sensors::{Epoch, Propagation, blocks};
use magyq_spec::{KeyPath, SpecError};
use magyq_state::{PartState, StateError};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::attitude::{AttitudeProcess, InitialConditions, VarianceCeiling};
use crate::rate_hold::{RateHold, checked_dt};
use crate::rate_noise::RateNoise;
use crate::slots::BlockSlot;
use crate::transition::Transition;

/// Version of the saved memory of a rate-bias model (2: the [`Propagation`] record).
const MEMORY_VERSION: u32 = 2;

/// The rate a step holds: the gyro reading ω (rad/s, body frame) over dt (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateStep {
    /// The gyroscope reading held over the step, rad/s.
    pub gyro_b: Vector3<f64>,
    /// The step, s.
    pub dt_s: f64,
}

/// What [`Kinematics::initial_attitude`] writes: the attitude block of x₀ and of P₀.
pub struct AttitudeInit<'a> {
    /// The initial attitude q_nav_from_body (TRIAD, paper §4.2).
    pub q: &'a Quat,
    /// The initial attitude std of the spec, rad.
    pub std_rad: f64,
    /// Where the attitude block sits.
    pub slot: BlockSlot,
    /// x₀ (the full state).
    pub x: &'a mut [f64],
    /// P₀ (dx × dx, zeroed).
    pub p0: &'a mut DMatrix<f64>,
}

/// The kinematics of one rate-bias model on a state of `NX` components and `NDX` error
/// components: what differs between the three.
pub trait Kinematics<const NX: usize, const NDX: usize>:
    Debug + Clone + Send + Sized + 'static
{
    /// `kind` of the model in TOML, and its name in errors.
    const KIND: &'static str;
    /// Kind and nominal length of the `attitude` block.
    const ATTITUDE: (BlockKind, usize);
    /// What the kinematics remember between steps (saved with the model; `()` for nothing).
    type Memory: Serialize + DeserializeOwned + Default;

    /// x⁺, F, Q and the increment q̂_ω of one step from x (the model's whole state).
    fn transition(
        m: &RateBiasModel<Self, NX, NDX>,
        x: &SVector<f64, NX>,
        rate: &RateStep,
    ) -> Transition<NX, NDX>;

    /// Writes the attitude block of x₀ and P₀.
    fn initial_attitude(&self, init: AttitudeInit<'_>);

    /// The attitude q_nav_from_body held at `slot` of `x` (unit, scalar first).
    fn attitude(&self, slot: BlockSlot, x: &[f64]) -> Quat;

    /// The memory to save (none by default).
    fn memory(&self) -> Self::Memory {
        Self::Memory::default()
    }

    /// Takes a saved memory.
    fn restore_memory(&mut self, memory: Self::Memory) {
        let _ = memory;
    }

    /// Forgets the memory (at initialisation).
    fn reset(&mut self) {}

    /// Whether the model defers its covariance propagation (`ProcessModel::accumulates`).
    fn accumulates() -> bool {
        false
    }

    /// The mean of [`Self::transition`] with F and Q folded into the kinematics' accumulator
    /// (`ProcessModel::accumulate`): propagates `x` in place, returns the increment.
    ///
    /// # Errors
    /// The model cannot defer its covariance propagation (the default).
    fn accumulate(
        m: &mut RateBiasModel<Self, NX, NDX>,
        x: &mut [f64],
        rate: &RateStep,
    ) -> Result<Quat, ModelError> {
        let _ = (m, x, rate);
        Err(ModelError::new("this process model cannot defer its covariance propagation"))
    }

    /// Writes the accumulated Φ and Q and empties the accumulator (no-op by default).
    fn take_accumulated(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        let _ = (f, q);
    }

    /// A ceiling on the variance of the attitude block after every propagation. None by default.
    fn variance_ceiling(&self, attitude_dx: usize) -> Option<VarianceCeiling> {
        let _ = attitude_dx;
        None
    }
}

/// A rate-bias attitude model: x = [attitude, b_ω (3, rad/s)] (`NX` components, `NDX` error
/// components) propagated by the kinematics `K`, with the shared gyroscope noise,
/// initialisation and memory.
#[derive(Debug, Clone)]
pub struct RateBiasModel<K, const NX: usize, const NDX: usize> {
    /// The model's own kinematics and their settings.
    pub(crate) kinematics: K,
    pub(crate) noise: RateNoise,
    layout: StateLayout,
    /// Where the attitude block sits.
    pub(crate) attitude: BlockSlot,
    /// Where the gyro rate bias b_ω sits.
    pub(crate) gyro_bias: BlockSlot,
    hold: RateHold,
    propagation: Option<Propagation>,
}

/// The saved memory of a [`RateBiasModel`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RateBiasMemory<M> {
    hold: RateHold,
    propagation: Option<Propagation>,
    kinematics: M,
}

impl<K: Kinematics<NX, NDX>, const NX: usize, const NDX: usize> RateBiasModel<K, NX, NDX> {
    /// The model of `kinematics` with the checked `noise` (errors name the key under `path`).
    pub fn new(path: &KeyPath, noise: RateNoise, kinematics: K) -> Result<Self, SpecError> {
        let (kind, len) = K::ATTITUDE;
        let layout = StateLayout::new()
            .with_block(blocks::ATTITUDE, kind, len)
            .and_then(|l| l.with_block(blocks::GYRO_BIAS, BlockKind::Vector, 3))
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        if (layout.x_dim(), layout.dx_dim()) != (NX, NDX) {
            let reason = format!(
                "state of {}/{} components, not {NX}/{NDX}",
                layout.x_dim(),
                layout.dx_dim()
            );
            return Err(SpecError::new(path.clone(), reason));
        }
        Ok(Self {
            attitude: BlockSlot::of(&layout, blocks::ATTITUDE, path)?,
            gyro_bias: BlockSlot::of(&layout, blocks::GYRO_BIAS, path)?,
            kinematics,
            noise,
            layout,
            hold: RateHold::new(noise.gyro_sample),
            propagation: None,
        })
    }

    /// One step from x = [attitude, b] with gyro reading `gyro_b` held for `dt_s`: x⁺, F and
    /// Q (the kinematics' module docs) and the increment q̂_ω.
    pub fn transition(
        &self,
        x: &SVector<f64, NX>,
        gyro_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Transition<NX, NDX> {
        K::transition(self, x, &RateStep { gyro_b: *gyro_b, dt_s })
    }

    /// Propagations that reused the previous gyroscope reading.
    pub fn held_gyro_samples(&self) -> u64 {
        self.hold.held()
    }

    /// b̂_ω read from the state `x` (the full x or the model's own fixed-size copy of it).
    pub(crate) fn gyro_bias_at(&self, x: &[f64]) -> Vector3<f64> {
        self.gyro_bias.vec3(x)
    }

    /// x⁺, F and Q of one step from the attitude part: F = [[F_aa, G], [0, I3]] and
    /// Q = blkdiag(G·diag(N²/Ts)·Gᵀ (with the rate-proportional term at the rate `u`),
    /// diag(σ_bω²)·Ts) on [δattitude (A), δb (3)], the attitude block of x⁺ set to `att_next`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble<const A: usize, const XA: usize>(
        &self,
        x: &SVector<f64, NX>,
        att_next: &SVector<f64, XA>,
        f_aa: &SMatrix<f64, A, A>,
        g: &SMatrix<f64, A, 3>,
        u: &Vector3<f64>,
        dt_s: f64,
        increment: Quat,
    ) -> Transition<NX, NDX> {
        let (a, b) = (self.attitude.dx, self.gyro_bias.dx);
        let mut x_next = *x;
        x_next.fixed_rows_mut::<XA>(self.attitude.x).copy_from(att_next);
        let mut f = SMatrix::<f64, NDX, NDX>::zeros();
        f.fixed_view_mut::<A, A>(a, a).copy_from(f_aa);
        f.fixed_view_mut::<A, 3>(a, b).copy_from(g);
        f.fixed_view_mut::<3, 3>(b, b).copy_from(&Matrix3::identity());
        let mut qn = SMatrix::<f64, NDX, NDX>::zeros();
        qn.fixed_view_mut::<A, A>(a, a).copy_from(&self.noise.attitude_q(g, dt_s, u));
        qn.fixed_view_mut::<3, 3>(b, b).copy_from(&self.noise.bias_q(dt_s));
        Transition { x_next, f, q: qn, increment }
    }
}

/// Applies a transition to the engine's x, F and Q; returns its increment.
fn apply<const NX: usize, const NDX: usize>(
    step: &Transition<NX, NDX>,
    x: &mut [f64],
    f: &mut MatWriter<'_>,
    q: &mut MatWriter<'_>,
) -> Quat {
    x[..NX].copy_from_slice(step.x_next.as_slice());
    f.set_block(0, 0, &step.f);
    q.set_block(0, 0, &step.q);
    step.increment
}

impl<K: Kinematics<NX, NDX>, const NX: usize, const NDX: usize> ProcessModel<Epoch>
    for RateBiasModel<K, NX, NDX>
{
    fn name(&self) -> &str {
        K::KIND
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = RateBiasMemory {
            hold: self.hold.clone(),
            propagation: self.propagation,
            kinematics: self.kinematics.memory(),
        };
        PartState::new(self.name(), MEMORY_VERSION, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: RateBiasMemory<K::Memory> = magyq_state::load(slot, state, K::KIND, MEMORY_VERSION)?;
        self.hold.restore_from(&m.hold).map_err(|r| StateError::invalid(slot, r))?;
        self.propagation = m.propagation;
        self.kinematics.restore_memory(m.kinematics);
        Ok(())
    }

    fn predict(
        &mut self,
        ctx: &Epoch,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        let dt_s = checked_dt(ctx)?;
        let gyro_b = self.hold.rate(ctx)?;
        let x0 = SVector::<f64, NX>::from_column_slice(&x[..NX]);
        let increment = apply(&K::transition(self, &x0, &RateStep { gyro_b, dt_s }), x, f, q);
        self.propagation = Some(Propagation::rotation_only(increment, dt_s));
        Ok(())
    }

    fn accumulates(&self) -> bool {
        K::accumulates()
    }

    fn accumulate(&mut self, ctx: &Epoch, x: &mut [f64]) -> Result<(), ModelError> {
        let dt_s = checked_dt(ctx)?;
        let gyro_b = self.hold.rate(ctx)?;
        let increment = K::accumulate(self, x, &RateStep { gyro_b, dt_s })?;
        self.propagation = Some(Propagation::rotation_only(increment, dt_s));
        Ok(())
    }

    fn take_accumulated(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        self.kinematics.take_accumulated(f, q);
    }
}

impl<K: Kinematics<NX, NDX>, const NX: usize, const NDX: usize> AttitudeProcess
    for RateBiasModel<K, NX, NDX>
{
    fn layout(&self) -> &StateLayout {
        &self.layout
    }

    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>) {
        p0.fill(0.0);
        self.kinematics.initial_attitude(AttitudeInit {
            q: init.q_nav_from_body,
            std_rad: self.noise.attitude_std,
            slot: self.attitude,
            x,
            p0,
        });
        let b = self.gyro_bias;
        b.set_vec3(x, &self.noise.initial_bias(init.window));
        for i in 0..3 {
            p0[(b.dx + i, b.dx + i)] = self.noise.bias_std.powi(2);
        }
        self.hold.reset();
        self.propagation = None;
        self.kinematics.reset();
    }

    fn q_nav_from_body(&self, x: &[f64]) -> Quat {
        self.kinematics.attitude(self.attitude, x)
    }

    fn propagation(&self) -> Option<Propagation> {
        self.propagation
    }

    fn variance_ceiling(&self) -> Option<VarianceCeiling> {
        self.kinematics.variance_ceiling(self.attitude.dx)
    }
}

/// Declares the TOML spec of a rate-bias model: the fields every one has (gyro noise, bias
/// random walk, held sample, initial uncertainty, rate-proportional noise; defaults from
/// `rate_noise`), then the model's own fields with their defaults; its `Kind`, registry entry
/// and typetag build. The spec must have a `build_model(&self, &KeyPath)` returning the model;
/// `rate_noise(&self, &KeyPath)` checks the shared fields.
macro_rules! rate_bias_spec {
    (
        $(#[$meta:meta])*
        pub struct $name:ident;
        kind: $kind:tt,
        summary: $summary:expr,
        attitude_std_doc: $attitude_doc:expr,
        fields: { $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty = $default:expr ),* $(,)? }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            /// Gyro white-noise density N (ARW) per axis, rad/s/√Hz. Default: paper Table 2
            /// read as °/s/√Hz (0.00413, 0.00445, 0.00442 °/s/√Hz).
            pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
            /// Gyro bias random-walk density σ_bω per axis, rad/s/√s (Eq 15). Default: Table 2
            /// rate random walk read in degrees (0.00158, 0.00142, 0.00157 °/s/√s).
            pub gyro_bias_rw_rad_s_sqrt_s: [f64; 3],
            /// Which reading is held over [t_{k−1}, t_k]: `"previous"` (default, zero-order
            /// hold of y_g(t_{k−1}), math §10.2) or `"current"` (y_g(t_k), a rate averaged over
            /// the interval).
            pub gyro_sample: $crate::GyroSample,
            #[doc = $attitude_doc]
            pub initial_attitude_std_rad: f64,
            /// Initial gyro bias std, rad/s. Default 0.5 °/s.
            pub initial_gyro_bias_std_rad_s: f64,
            /// Where the bias starts: `"static_window"` (default, the mean rate of a static
            /// window) or `"zero"`.
            pub initial_gyro_bias: $crate::InitialGyroBias,
            /// Rate-proportional gyro noise density k, 1/√Hz: each axis' white-noise density
            /// becomes √(N² + (k‖ω̂‖)²), for scale-factor and misalignment errors that grow
            /// with the rate. Default 0.
            pub gyro_scale_noise_sqrt_s: f64,
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                use $crate::rate_noise;
                Self {
                    gyro_noise_rad_s_sqrt_hz: rate_noise::DEFAULT_GYRO_NOISE,
                    gyro_bias_rw_rad_s_sqrt_s: rate_noise::DEFAULT_GYRO_BIAS_RW,
                    gyro_sample: $crate::GyroSample::Previous,
                    initial_attitude_std_rad: rate_noise::DEFAULT_ATTITUDE_STD,
                    initial_gyro_bias_std_rad_s: rate_noise::DEFAULT_BIAS_STD,
                    initial_gyro_bias: $crate::InitialGyroBias::StaticWindow,
                    gyro_scale_noise_sqrt_s: 0.0,
                    $( $field: $default, )*
                }
            }
        }

        impl $name {
            /// The shared fields, checked (errors name the key under `path`).
            fn rate_noise(
                &self,
                path: &magyq_spec::KeyPath,
            ) -> Result<$crate::rate_noise::RateNoise, magyq_spec::SpecError> {
                $crate::rate_noise::RateNoise::new(
                    path,
                    &$crate::rate_noise::RateNoiseFields {
                        gyro_noise: self.gyro_noise_rad_s_sqrt_hz,
                        bias_rw: self.gyro_bias_rw_rad_s_sqrt_s,
                        attitude_std: self.initial_attitude_std_rad,
                        bias_std: self.initial_gyro_bias_std_rad_s,
                        initial_bias: self.initial_gyro_bias,
                        gyro_sample: self.gyro_sample,
                        scale_noise: self.gyro_scale_noise_sqrt_s,
                    },
                )
            }
        }

        impl magyq_spec::Kind for $name {
            const KIND: &'static str = $kind;
        }

        magyq_spec::inventory::submit!($crate::process_part::<$name>($summary));

        #[typetag::serde(name = $kind)]
        impl $crate::ProcessModelSpec for $name {
            fn build(
                &self,
                path: &magyq_spec::KeyPath,
            ) -> Result<Box<dyn $crate::AttitudeProcess>, magyq_spec::SpecError> {
                Ok(Box::new(self.build_model(path)?))
            }
        }
    };
}

pub(crate) use rate_bias_spec;
