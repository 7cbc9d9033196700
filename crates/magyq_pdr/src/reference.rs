//! Steps visible in a reference trajectory (motion-capture positions of the device), for scoring
//! a step detector on recordings without counted steps (tyrex, docs/pdr.md).
//!
//! Method: the walker's path is the device position averaged over `path_window_s` (about one
//! stride); the device oscillates about it once per step (a hand-held phone's bounce) or once
//! per stride (pocket, swinging arm: the legs alternate). Two rotation-invariant signals carry
//! it: the vertical offset from the path and the horizontal speed's offset from its average,
//! each scaled to unit variance over the recording. In windows of `window_s` (hop `hop_s`) where
//! the path's median speed v is above `min_speed_m_s`, the period L is the first local maximum
//! of their summed normalised autocorrelation within `lag_range_s` that is within 15 % of the
//! strongest one there. L is one step or one stride: when the autocorrelation also has a
//! positive maximum (> 0.2) between 0.4 L and 0.6 L, L is a stride (cadence 2/L); otherwise,
//! of the cadences 1/L and 2/L the one closer (in ratio) to the walk-ratio cadence √(v / W) is
//! taken, W = `walk_ratio_m_s` (step length / cadence, nearly constant over walking speeds:
//! about 0.4 m·s, Sekiya et al. 1997) — that needs the true cadence within √2 of √(v / W). A
//! window without a maximum takes the median cadence of the others. Steps = Σ f·hop.
//!
//! Limits: the factor-two choice fails for a walker far from the walk ratio (running at
//! 3 steps/s is read right only above v ≈ 1.8 m/s); walking shorter than a window is missed or
//! diluted; the count is a rate integral, good to a few per cent, not step by step.

/// A local maximum of the autocorrelation within this fraction of the strongest is taken when
/// its lag is shorter (a step-periodic signal peaks at two and at three steps).
const NEAR_TOP: f64 = 0.85;

/// A maximum of the autocorrelation near half the period above this marks the period as a
/// stride (the two steps of a stride are alike, but not identical).
const HALF_PERIOD_MIN: f64 = 0.2;

/// Parameters of [`reference_steps`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceStepParams {
    /// Path smoothing window (moving average), s. Default 1.2.
    pub path_window_s: f64,
    /// Autocorrelation window, s. Default 6.
    pub window_s: f64,
    /// Hop between windows, s. Default 1.
    pub hop_s: f64,
    /// A window is walking when the path's median speed exceeds this, m/s. Default 0.25.
    pub min_speed_m_s: f64,
    /// Range of periods (step or stride) searched, s. Default [0.3, 2.2].
    pub lag_range_s: [f64; 2],
    /// Walk ratio W = step length / cadence, m·s (resolves step vs stride). Default 0.4.
    pub walk_ratio_m_s: f64,
}

impl Default for ReferenceStepParams {
    fn default() -> Self {
        Self {
            path_window_s: 1.2,
            window_s: 6.0,
            hop_s: 1.0,
            min_speed_m_s: 0.25,
            lag_range_s: [0.3, 2.2],
            walk_ratio_m_s: 0.4,
        }
    }
}

/// What [`reference_steps`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSteps {
    /// Estimated steps over the recording.
    pub steps: f64,
    /// Walking time (windows over the speed threshold × hop), s.
    pub walking_s: f64,
    /// Median cadence of the walking windows, steps/s (NaN without one).
    pub median_cadence_hz: f64,
    /// Path length of the smoothed positions while walking, m.
    pub path_m: f64,
}

fn moving_average(x: &[f64], half: usize) -> Vec<f64> {
    let n = x.len();
    let mut c = vec![0.0; n + 1];
    for i in 0..n {
        c[i + 1] = c[i] + x[i];
    }
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            (c[b] - c[a]) / (b - a) as f64
        })
        .collect()
}

fn standardised(x: &[f64]) -> Vec<f64> {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    let sd = (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt();
    let k = if sd > 0.0 { 1.0 / sd } else { 0.0 };
    x.iter().map(|v| (v - m) * k).collect()
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Steps in a reference trajectory sampled at a constant `dt_s`: `pos` are (east or north,
/// the other horizontal axis, up) in metres, every sample finite (interpolate gaps first).
pub fn reference_steps(dt_s: f64, pos: &[[f64; 3]], p: &ReferenceStepParams) -> ReferenceSteps {
    let n = pos.len();
    let empty =
        ReferenceSteps { steps: 0.0, walking_s: 0.0, median_cadence_hz: f64::NAN, path_m: 0.0 };
    let win = (p.window_s / dt_s).round() as usize;
    if n < win.max(3) || dt_s.is_nan() || dt_s <= 0.0 {
        return empty;
    }
    let half = ((p.path_window_s / dt_s).round() as usize / 2).max(1);
    let axis = |k: usize| pos.iter().map(|q| q[k]).collect::<Vec<_>>();
    let (x, y, z) = (axis(0), axis(1), axis(2));
    let (px, py, pz) =
        (moving_average(&x, half), moving_average(&y, half), moving_average(&z, half));
    let speed_of = |a: &[f64], b: &[f64]| {
        (0..n)
            .map(|i| {
                let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n - 1));
                let h = (i1 - i0).max(1) as f64 * dt_s;
                ((a[i1] - a[i0]) / h).hypot((b[i1] - b[i0]) / h)
            })
            .collect::<Vec<_>>()
    };
    let path_speed = speed_of(&px, &py);
    let device_speed = speed_of(&x, &y);
    let device_speed_avg = moving_average(&device_speed, half);
    let vert: Vec<f64> = (0..n).map(|i| z[i] - pz[i]).collect();
    let horiz: Vec<f64> = (0..n).map(|i| device_speed[i] - device_speed_avg[i]).collect();
    let (vert, horiz) = (standardised(&vert), standardised(&horiz));
    let lag0 = ((p.lag_range_s[0] / dt_s).round() as usize).max(2);
    let lag1 = ((p.lag_range_s[1] / dt_s).round() as usize).min(win.saturating_sub(2));
    let hop = ((p.hop_s / dt_s).round() as usize).max(1);
    let mut windows: Vec<(usize, Option<f64>)> = Vec::new();
    let mut path_m = 0.0;
    let mut s = 0;
    while s + win <= n {
        let mut sp = path_speed[s..s + win].to_vec();
        let v = median(&mut sp);
        if v <= p.min_speed_m_s {
            s += hop;
            continue;
        }
        let seg = |v: &[f64]| {
            let w = &v[s..s + win];
            let m = w.iter().sum::<f64>() / win as f64;
            w.iter().map(|a| a - m).collect::<Vec<_>>()
        };
        let (a, b) = (seg(&vert), seg(&horiz));
        let energy: f64 = a.iter().chain(&b).map(|v| v * v).sum();
        // r[l] for lags 0 ..= lag1 + 1 (the half-period check looks below lag0)
        let r: Vec<f64> = (0..=lag1 + 1)
            .map(|l| {
                let c: f64 = (0..win - l).map(|i| a[i] * a[i + l] + b[i] * b[i + l]).sum();
                c / energy.max(f64::MIN_POSITIVE) * win as f64 / (win - l) as f64
            })
            .collect();
        let is_peak = |l: usize| l >= 1 && r[l] > r[l - 1] && r[l] >= r[l + 1];
        let peaks: Vec<usize> = (lag0..=lag1).filter(|&l| is_peak(l)).collect();
        let top = peaks.iter().map(|&l| r[l]).fold(f64::NEG_INFINITY, f64::max);
        // the shortest lag among the strong maxima: a step-periodic signal also peaks at three steps
        let best = peaks.into_iter().find(|&l| r[l] >= NEAR_TOP * top);
        let expected = (v / p.walk_ratio_m_s).sqrt();
        windows.push((
            s,
            best.map(|l| {
                let f = 1.0 / (l as f64 * dt_s);
                // a positive maximum near half the period: the period is a stride of two steps
                let half =
                    ((2 * l) / 5..=(3 * l) / 5).any(|h| is_peak(h) && r[h] > HALF_PERIOD_MIN);
                if half || (f / expected).ln().abs() > (2.0 * f / expected).ln().abs() {
                    2.0 * f
                } else {
                    f
                }
            }),
        ));
        for i in s..(s + hop).min(n - 1) {
            path_m += (px[i + 1] - px[i]).hypot(py[i + 1] - py[i]);
        }
        s += hop;
    }
    let mut found: Vec<f64> = windows.iter().filter_map(|(_, w)| *w).collect();
    let med = median(&mut found);
    let fill = if med.is_finite() { med } else { 0.0 };
    let mut steps = windows.iter().map(|(_, w)| w.unwrap_or(fill)).sum::<f64>() * p.hop_s;
    // a window stands for its central hop; at the recording's ends it also stands for the
    // half window before (after) it
    let edge = 0.5 * (win as f64 * dt_s - p.hop_s);
    if let Some((0, w)) = windows.first() {
        steps += w.unwrap_or(fill) * edge;
    }
    if let Some(&(s_last, w)) = windows.last()
        && s_last + win + hop > n
    {
        steps += w.unwrap_or(fill) * edge;
    }
    ReferenceSteps {
        steps,
        walking_s: windows.len() as f64 * p.hop_s,
        median_cadence_hz: med,
        path_m,
    }
}
