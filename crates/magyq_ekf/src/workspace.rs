//! The engine's scratch: every buffer a predict or update writes before its result is
//! committed to the [`EkfState`](crate::EkfState). Sized once from the layout and the
//! measurement capacity ([`WorkspaceReq`]); never part of a saved state.

use crate::kernels::W;
use crate::reference::UpdateScratch;

/// Sizes of the scratch an engine needs, in faer's `*_scratch()` manner: computed from the
/// dimensions alone, before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkspaceReq {
    /// f64 values of scratch.
    pub f64s: usize,
    /// Index entries (`usize`) of scratch.
    pub indices: usize,
}

impl WorkspaceReq {
    /// The scratch in bytes.
    pub fn bytes(&self) -> usize {
        self.f64s * size_of::<f64>() + self.indices * size_of::<usize>()
    }
}

/// Buffer lengths of a workspace: error-state dimension n (leading dimension n4 = n rounded up
/// to a multiple of 4), largest measurement m, stacked rows l, nominal dimension nx.
#[derive(Debug, Clone, Copy)]
struct Sizes {
    n: usize,
    n4: usize,
    m: usize,
    l: usize,
    nx: usize,
}

impl Sizes {
    fn new(nx: usize, n: usize, max_meas_dim: usize, max_stacked_rows: usize) -> Self {
        let m = max_meas_dim.max(1);
        Self { n, n4: n.next_multiple_of(W), m, l: max_stacked_rows.max(m), nx }
    }

    /// f64 buffers, in the order of [`Workspace::new`] (the reference update's scratch apart).
    fn f64s(&self) -> [usize; 12] {
        let Sizes { n, n4, l, nx, .. } = *self;
        [
            nx,     // x_alt
            n4 * n, // p_new
            n4 * n, // f
            n4 * n, // q
            n * n,  // fp
            3 * n4, // ceiling_fp
            l * n,  // h
            l * l,  // r
            l,      // y
            n4 * n, // pw
            n4,     // dx
            2 * n,  // u_dir, dir_w
        ]
    }
}

/// The scratch of an [`Ekf`](crate::Ekf).
#[derive(Debug)]
pub(crate) struct Workspace {
    /// Backup of x during predict / candidate x during update.
    pub x_alt: Vec<f64>,
    /// P's successor, F and Q: n × n, column-major with leading dimension n4 (the padding
    /// rows stay zero).
    pub p_new: Vec<f64>,
    pub f: Vec<f64>,
    pub q: Vec<f64>,
    /// F P of the reference propagation (n × n).
    pub fp: Vec<f64>,
    /// F_b P of the variance ceiling (3 rows, leading dimension n4).
    pub ceiling_fp: Vec<f64>,
    /// H (m × n), R (m × m), y (m): leading dimension m for `update`, L for `update_stacked`.
    pub h: Vec<f64>,
    pub r: Vec<f64>,
    pub y: Vec<f64>,
    /// Working covariance of an update (n × n, leading dimension n4).
    pub pw: Vec<f64>,
    /// Whether every block applied to Pw since it was loaded went through the block kernel,
    /// which leaves Pw exactly symmetric outside its diagonal 4 × 4 tiles.
    pub pw_tiled: bool,
    /// Accumulated correction δx of the update (padded to n4; the padding stays zero).
    pub dx: Vec<f64>,
    /// A consider direction of the current update, and (P − Pw) û: n each, see `consider.rs`.
    pub u_dir: Vec<f64>,
    pub dir_w: Vec<f64>,
    /// The products of the reference update (blocks of up to m rows).
    pub joseph: UpdateScratch,
    /// Row blocks of a stacked update: (model index, first row, rows, columns of H written).
    pub blocks: Vec<(usize, usize, usize, u64)>,
}

impl Workspace {
    /// What a workspace for these dimensions holds.
    pub fn req(nx: usize, n: usize, max_meas_dim: usize, max_stacked_rows: usize) -> WorkspaceReq {
        let s = Sizes::new(nx, n, max_meas_dim, max_stacked_rows);
        let f64s = s.f64s().iter().sum::<usize>() + UpdateScratch::len(n, s.m);
        WorkspaceReq { f64s, indices: 4 * s.l }
    }

    /// A zeroed workspace for these dimensions.
    pub fn new(nx: usize, n: usize, max_meas_dim: usize, max_stacked_rows: usize) -> Self {
        let s = Sizes::new(nx, n, max_meas_dim, max_stacked_rows);
        let [x_alt, p_new, f, q, fp, ceiling_fp, h, r, y, pw, dx, dirs] =
            s.f64s().map(|len| vec![0.0; len]);
        let (u_dir, dir_w) = (dirs[..n].to_vec(), dirs[n..].to_vec());
        Self {
            x_alt,
            p_new,
            f,
            q,
            fp,
            ceiling_fp,
            h,
            r,
            y,
            pw,
            pw_tiled: true,
            dx,
            u_dir,
            dir_w,
            joseph: UpdateScratch::new(n, s.m),
            blocks: Vec::with_capacity(s.l),
        }
    }
}
