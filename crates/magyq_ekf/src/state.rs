//! `EkfState`: what an engine must keep to resume exactly (layout, x, P), apart from its
//! scratch [`Workspace`](crate::workspace::Workspace).

use serde::{Deserialize, Serialize};

use magyq_state::StateError;

use crate::layout::{BlockKind, StateLayout};

/// The state of an [`Ekf`](crate::Ekf): its layout, the nominal state x and the covariance P,
/// with whether P lags x (a deferred propagation not yet flushed) and the count of
/// propagations the variance ceiling shrank. Serde form: the blocks as (name, kind, len), P as
/// n × n rows; reading it checks sizes, finiteness, symmetry and unit quaternions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Repr", into = "Repr")]
pub struct EkfState {
    pub(crate) layout: StateLayout,
    pub(crate) x: Vec<f64>,
    /// P: n × n, column-major with leading dimension n4 = n rounded up to a multiple of 4
    /// (the padding rows stay zero).
    pub(crate) p: Vec<f64>,
    pub(crate) pending: bool,
    pub(crate) capped: u64,
}

impl EkfState {
    /// x = 0 except quaternion blocks = (1, 0, 0, 0); P = 0.
    pub(crate) fn initial(layout: StateLayout) -> Self {
        let (nx, n) = (layout.x_dim(), layout.dx_dim());
        let mut x = vec![0.0; nx];
        for b in layout.blocks().iter().filter(|b| b.kind.is_quaternion()) {
            x[b.x_offset] = 1.0;
        }
        let p = vec![0.0; n.next_multiple_of(4) * n];
        Self { layout, x, p, pending: false, capped: 0 }
    }

    /// The state layout.
    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }

    /// Nominal state x (length `layout().x_dim()`).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Covariance entry P(i, j), or `None` out of range.
    pub fn p(&self, i: usize, j: usize) -> Option<f64> {
        let n = self.layout.dx_dim();
        (i < n && j < n).then(|| self.p[j * n.next_multiple_of(4) + i])
    }

    /// Whether P lags x (a deferred propagation is pending).
    pub fn covariance_pending(&self) -> bool {
        self.pending
    }
}

/// One block of the serde form.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BlockRepr {
    name: String,
    kind: BlockKind,
    len: usize,
}

/// Serde form of [`EkfState`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Repr {
    layout: Vec<BlockRepr>,
    x: Vec<f64>,
    /// Rows of P.
    p: Vec<Vec<f64>>,
    covariance_pending: bool,
    variance_capped: u64,
}

impl From<EkfState> for Repr {
    fn from(s: EkfState) -> Self {
        let n = s.layout.dx_dim();
        let n4 = n.next_multiple_of(4);
        let layout = s
            .layout
            .blocks()
            .iter()
            .map(|b| BlockRepr { name: b.name.clone(), kind: b.kind, len: b.x_len })
            .collect();
        let p = (0..n).map(|i| (0..n).map(|j| s.p[j * n4 + i]).collect()).collect();
        Self { layout, x: s.x, p, covariance_pending: s.pending, variance_capped: s.capped }
    }
}

impl TryFrom<Repr> for EkfState {
    type Error = StateError;

    fn try_from(r: Repr) -> Result<Self, StateError> {
        let mut layout = StateLayout::new();
        for b in r.layout {
            layout = layout
                .with_block(&b.name, b.kind, b.len)
                .map_err(|e| StateError::invalid("ekf.layout", e.to_string()))?;
        }
        let (nx, n) = (layout.x_dim(), layout.dx_dim());
        let n4 = n.next_multiple_of(4);
        if r.x.len() != nx {
            let reason = format!("{} values for a layout of {nx}", r.x.len());
            return Err(StateError::invalid("ekf.x", reason));
        }
        if r.p.len() != n || r.p.iter().any(|row| row.len() != n) {
            return Err(StateError::invalid("ekf.p", format!("not {n} rows of {n} values")));
        }
        let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());
        if !finite(&r.x) || !r.p.iter().all(|row| finite(row)) {
            return Err(StateError::invalid("ekf", "x or P is not finite"));
        }
        if (0..n).any(|i| (0..i).any(|j| r.p[i][j] != r.p[j][i])) {
            return Err(StateError::invalid("ekf.p", "P is not symmetric"));
        }
        for b in layout.blocks().iter().filter(|b| b.kind.is_quaternion()) {
            let q = &r.x[b.x_offset..b.x_offset + 4];
            let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                let reason = format!("quaternion block `{}` has norm {norm}", b.name);
                return Err(StateError::invalid("ekf.x", reason));
            }
        }
        let mut p = vec![0.0; n4 * n];
        for (i, row) in r.p.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                p[j * n4 + i] = v;
            }
        }
        Ok(Self { layout, x: r.x, p, pending: r.covariance_pending, capped: r.variance_capped })
    }
}
