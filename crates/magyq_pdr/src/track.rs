//! Position propagation per step and the device-to-walking-direction misalignment.

use std::f64::consts::PI;

/// Position in the navigation frame's horizontal plane (NED: north, east), metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Track {
    /// North, m.
    pub north_m: f64,
    /// East, m.
    pub east_m: f64,
    /// Distance walked, m.
    pub distance_m: f64,
}

impl Track {
    /// A track starting at (north, east).
    pub fn new(north_m: f64, east_m: f64) -> Self {
        Self { north_m, east_m, distance_m: 0.0 }
    }

    /// One step of `length_m` along `heading_rad` (from north towards east), math §9:
    /// `N += s cos ψ, E += s sin ψ`. A non-finite heading moves nothing but the distance.
    pub fn step(&mut self, length_m: f64, heading_rad: f64) {
        self.distance_m += length_m;
        if heading_rad.is_finite() {
            self.north_m += length_m * heading_rad.cos();
            self.east_m += length_m * heading_rad.sin();
        }
    }

    /// Moves the track to a matching point (a known position, e.g. a building entrance).
    pub fn match_point(&mut self, north_m: f64, east_m: f64) {
        self.north_m = north_m;
        self.east_m = east_m;
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let mut x = (a + PI).rem_euclid(2.0 * PI) - PI;
    if x <= -PI {
        x += 2.0 * PI;
    }
    x
}

/// Device yaw ψ (rotation about the navigation z axis, NED: from north towards east) of a
/// Hamilton quaternion `[w, x, y, z]` mapping body to navigation coordinates (ZYX Euler).
pub fn yaw_of(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// `v` rotated from body to navigation coordinates by the unit quaternion `q = [w, x, y, z]`.
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    // t = 2 q_vec × v; v' = v + w t + q_vec × t
    let t = [2.0 * (y * v[2] - z * v[1]), 2.0 * (z * v[0] - x * v[2]), 2.0 * (x * v[1] - y * v[0])];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

/// Misalignment between the device's heading and the walking direction, from the principal
/// direction of the horizontal acceleration (the forward-backward oscillation of the gait is its
/// largest horizontal component; the lateral sway is at half the step frequency and smaller).
///
/// The horizontal acceleration (navigation frame) is turned by −ψ (the device yaw) into the
/// device's heading frame, where the misalignment of a carrying mode is constant through turns;
/// its second moments (mean removed) are averaged with time constant `tau_s` (several strides),
/// and the principal axis `θ = ½ atan2(2 S_xy, S_xx − S_yy)` is the walking line in that frame.
/// Of its two directions the one within ±90° of the device's is taken (the phone is not carried
/// backwards): `α` in (−π/2, π/2], walking heading `ψ + α`.
#[derive(Debug, Clone, Copy)]
pub struct Misalignment {
    tau_s: f64,
    started: bool,
    t_prev: f64,
    /// Δt and averaging coefficient last used (recomputed only when Δt changes).
    coef: (f64, f64),
    mean: [f64; 2],
    s_nn: f64,
    s_ee: f64,
    s_ne: f64,
}

impl Misalignment {
    /// An estimator averaging over `tau_s` seconds.
    pub fn new(tau_s: f64) -> Self {
        Self {
            tau_s,
            started: false,
            t_prev: 0.0,
            coef: (f64::NAN, 0.0),
            mean: [0.0; 2],
            s_nn: 0.0,
            s_ee: 0.0,
            s_ne: 0.0,
        }
    }

    /// One horizontal acceleration sample (north, east; m/s²) with the device yaw ψ (rad).
    pub fn push(&mut self, t_s: f64, acc_ne: [f64; 2], device_heading_rad: f64) {
        let (s, c) = device_heading_rad.sin_cos();
        self.push_sin_cos(t_s, acc_ne, s, c);
    }

    /// [`Self::push`] with sin ψ and cos ψ given.
    pub fn push_sin_cos(&mut self, t_s: f64, acc_ne: [f64; 2], s: f64, c: f64) {
        if !(acc_ne[0].is_finite() && acc_ne[1].is_finite() && t_s.is_finite()) {
            return;
        }
        // into the device's heading frame: x along ψ, y 90° to its right
        let acc_ne = [c * acc_ne[0] + s * acc_ne[1], -s * acc_ne[0] + c * acc_ne[1]];
        if !self.started {
            self.started = true;
            self.t_prev = t_s;
            self.mean = acc_ne;
            return;
        }
        let dt = (t_s - self.t_prev).clamp(0.0, 0.1);
        self.t_prev = t_s;
        if (dt - self.coef.0).abs() > crate::detector::COEF_RTOL * dt || self.coef.0.is_nan() {
            self.coef = (dt, crate::detector::one_minus_exp_neg(dt / self.tau_s));
        }
        let g = self.coef.1;
        self.mean[0] += g * (acc_ne[0] - self.mean[0]);
        self.mean[1] += g * (acc_ne[1] - self.mean[1]);
        let dn = acc_ne[0] - self.mean[0];
        let de = acc_ne[1] - self.mean[1];
        self.s_nn += g * (dn * dn - self.s_nn);
        self.s_ee += g * (de * de - self.s_ee);
        self.s_ne += g * (dn * de - self.s_ne);
    }

    /// The walking line's direction θ in the device's heading frame (rad, modulo π) and how
    /// elongated the horizontal acceleration is (1 − λ_min/λ_max; 0 = no preferred direction).
    pub fn principal(&self) -> (f64, f64) {
        let theta = 0.5 * (2.0 * self.s_ne).atan2(self.s_nn - self.s_ee);
        let tr = self.s_nn + self.s_ee;
        let det = self.s_nn * self.s_ee - self.s_ne * self.s_ne;
        let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
        let l1 = 0.5 * tr + disc;
        let l2 = 0.5 * tr - disc;
        let elong = if l1 > 0.0 { 1.0 - (l2 / l1).max(0.0) } else { 0.0 };
        (theta, elong)
    }

    /// The misalignment α in (−π/2, π/2]; 0 before any sample.
    pub fn alpha(&self) -> f64 {
        if !self.started {
            return 0.0;
        }
        let (theta, _) = self.principal();
        let mut a = wrap_pi(theta);
        if a > PI / 2.0 {
            a -= PI;
        } else if a <= -PI / 2.0 {
            a += PI;
        }
        a
    }
}
