//! The engine's scratch: every buffer a predict or update writes before its result is
//! committed to the [`EkfState`](crate::EkfState). Sized once from the layout and the
//! measurement capacity ([`WorkspaceReq`]); never part of a saved state.

/// Sizes of the scratch an engine needs, in faer's `*_scratch()` manner: computed from the
/// dimensions alone, before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkspaceReq {
    /// f64 values of scratch.
    pub f64s: usize,
    /// Index entries (`usize`) of scratch.
    pub indices: usize,
    /// Flags (`bool`) of scratch.
    pub flags: usize,
}

impl WorkspaceReq {
    /// The scratch in bytes.
    pub fn bytes(&self) -> usize {
        self.f64s * size_of::<f64>() + self.indices * size_of::<usize>() + self.flags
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
        Self { n, n4: n.next_multiple_of(4), m, l: max_stacked_rows.max(m), nx }
    }

    /// f64 buffers, in the order of [`Workspace::new`].
    fn f64s(&self) -> [usize; 19] {
        let Sizes { n, n4, m, l, nx } = *self;
        [
            nx,        // x_alt
            n4 * n,    // p_new
            n4 * n,    // f
            n4 * n,    // q
            n * n,     // tmp
            2 * n * n, // tmp2
            n,         // f_diag
            l * n,     // h
            l * l,     // r
            l,         // y
            m,         // r_diag
            m * m,     // chol
            n,         // nz_val
            3 * n4,    // kb
            n4 * n,    // pw
            n4 * n,    // pw_ck
            n4,        // dx
            n4,        // dx_ck
            2 * n,     // u_dir, dir_w
        ]
    }

    /// Index buffers: f_rows (capacity), f_slot, nz_idx, and the blocks of a stacked update
    /// (4 entries each).
    fn indices(&self) -> usize {
        3 * self.n + 4 * self.l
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
    /// Scratch of the propagation (F·P, or the structured path's pieces).
    pub tmp: Vec<f64>,
    pub tmp2: Vec<f64>,
    /// Rows of F that are not diagonal (structured propagation), and each row's slot in them.
    pub f_rows: Vec<usize>,
    pub f_slot: Vec<usize>,
    /// diag(F), and which rows of F are general (not diagonal).
    pub f_diag: Vec<f64>,
    pub f_general: Vec<bool>,
    /// H (m × n), R (m × m), y (m): leading dimension m for `update`, L for `update_stacked`.
    pub h: Vec<f64>,
    pub r: Vec<f64>,
    pub y: Vec<f64>,
    /// Noise variances of the rows of the block being applied (after decorrelation).
    pub r_diag: Vec<f64>,
    /// Cholesky factor of a non-diagonal block R (max_m × max_m).
    pub chol: Vec<f64>,
    /// Column indices and values of the non-zeros of one row of H.
    pub nz_idx: Vec<usize>,
    pub nz_val: Vec<f64>,
    /// Scratch of a scalar row (b, k, v; 3 × n4) for large n.
    pub kb: Vec<f64>,
    /// Working covariance of an update (n × n, leading dimension n4), and its checkpoint
    /// before a stacked block.
    pub pw: Vec<f64>,
    pub pw_ck: Vec<f64>,
    /// Whether every block applied to Pw since it was loaded went through the small-block
    /// kernel, which leaves Pw exactly symmetric outside its diagonal 4 × 4 tiles.
    pub pw_tiled: bool,
    /// Accumulated correction δx of the update (padded to n4; the padding stays zero), and
    /// its checkpoint before a stacked block.
    pub dx: Vec<f64>,
    pub dx_ck: Vec<f64>,
    /// A consider direction of the current update, and (P − Pw) û: n each, see `consider.rs`.
    pub u_dir: Vec<f64>,
    pub dir_w: Vec<f64>,
    /// Row blocks of a stacked update: (model index, first row, rows, columns of H written).
    pub blocks: Vec<(usize, usize, usize, u64)>,
}

impl Workspace {
    /// What a workspace for these dimensions holds.
    pub fn req(nx: usize, n: usize, max_meas_dim: usize, max_stacked_rows: usize) -> WorkspaceReq {
        let s = Sizes::new(nx, n, max_meas_dim, max_stacked_rows);
        WorkspaceReq { f64s: s.f64s().iter().sum(), indices: s.indices(), flags: n }
    }

    /// A zeroed workspace for these dimensions.
    pub fn new(nx: usize, n: usize, max_meas_dim: usize, max_stacked_rows: usize) -> Self {
        let s = Sizes::new(nx, n, max_meas_dim, max_stacked_rows);
        let [
            x_alt,
            p_new,
            f,
            q,
            tmp,
            tmp2,
            f_diag,
            h,
            r,
            y,
            r_diag,
            chol,
            nz_val,
            kb,
            pw,
            pw_ck,
            dx,
            dx_ck,
            dirs,
        ] = s.f64s().map(|len| vec![0.0; len]);
        let (u_dir, dir_w) = (dirs[..n].to_vec(), dirs[n..].to_vec());
        Self {
            x_alt,
            p_new,
            f,
            q,
            tmp,
            tmp2,
            f_rows: Vec::with_capacity(n),
            f_slot: vec![0; n],
            f_diag,
            f_general: vec![false; n],
            h,
            r,
            y,
            r_diag,
            chol,
            nz_idx: vec![0; n],
            nz_val,
            kb,
            pw,
            pw_ck,
            pw_tiled: true,
            dx,
            dx_ck,
            u_dir,
            dir_w,
            blocks: Vec::with_capacity(s.l),
        }
    }
}
