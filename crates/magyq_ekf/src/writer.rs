//! `MatWriter`: write access for models to one engine matrix (F, Q, H or R).

use nalgebra::{Dim, Matrix, RawStorage};

/// Write access to one dense matrix of the engine (F, Q, H or R), sized exactly for the call.
///
/// The matrix is zeroed by the engine before the model is called. Indices are
/// `(row, column)`, zero-based.
///
/// # Panics
/// An index or block outside the matrix panics (a programming error in the model, not bad input).
pub struct MatWriter<'a> {
    /// Column-major storage: entry (i, j) at `data[j * ld + i]`.
    data: &'a mut [f64],
    nrows: usize,
    ncols: usize,
    ld: usize,
    /// What the model wrote (lets the engine skip untouched columns and diagonal rows).
    footprint: Footprint,
}

/// Which columns a model wrote, and which rows got a write off the diagonal: bit k stands for
/// index k; an index of 64 or more sets no bit (the engine uses footprints only when n ≤ 64).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Footprint {
    pub cols: u64,
    pub off_diagonal_rows: u64,
}

/// Bits `start..start + len` (those below 64).
#[inline]
fn bits(start: usize, len: usize) -> u64 {
    if start >= 64 || len == 0 {
        return 0;
    }
    let top = (start + len).min(64);
    let upto = |k: usize| if k >= 64 { u64::MAX } else { (1u64 << k) - 1 };
    upto(top) & !upto(start)
}

impl Footprint {
    /// Records a write of the `nr × nc` block at `(r0, c0)`.
    #[inline]
    fn block(&mut self, r0: usize, c0: usize, nr: usize, nc: usize) {
        self.cols |= bits(c0, nc);
        if !(nr == 1 && nc == 1 && r0 == c0) {
            self.off_diagonal_rows |= bits(r0, nr);
        }
    }
}

impl<'a> MatWriter<'a> {
    /// An `nrows × ncols` column-major matrix with column stride `ld` (≥ nrows) at the start
    /// of `data` (engine-internal).
    pub(crate) fn new(data: &'a mut [f64], nrows: usize, ncols: usize, ld: usize) -> Self {
        let len = if ncols == 0 { 0 } else { (ncols - 1) * ld + nrows };
        Self { data: &mut data[..len], nrows, ncols, ld, footprint: Footprint::default() }
    }

    /// What has been written so far.
    pub(crate) fn footprint(&self) -> Footprint {
        self.footprint
    }

    /// Storage index of entry (i, j); panics outside the matrix.
    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        assert!(
            i < self.nrows && j < self.ncols,
            "entry ({i}, {j}) outside {}×{}",
            self.nrows,
            self.ncols
        );
        j * self.ld + i
    }
}

impl MatWriter<'_> {
    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.ncols
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[self.at(i, j)]
    }

    /// Sets entry `(i, j)` to `v`.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        let k = self.at(i, j);
        self.data[k] = v;
        self.footprint.block(i, j, 1, 1);
    }

    /// Adds `v` to entry `(i, j)`.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.at(i, j);
        self.data[k] += v;
        self.footprint.block(i, j, 1, 1);
    }

    /// Copies `m` into the block whose top-left corner is `(r0, c0)`.
    pub fn set_block<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        r0: usize,
        c0: usize,
        m: &Matrix<f64, R, C, S>,
    ) {
        self.block_op(r0, c0, m, |d, s| *d = s);
    }

    /// Adds `m` to the block whose top-left corner is `(r0, c0)`.
    pub fn add_block<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        r0: usize,
        c0: usize,
        m: &Matrix<f64, R, C, S>,
    ) {
        self.block_op(r0, c0, m, |d, s| *d += s);
    }

    /// Writes `values` on the diagonal, starting at `(r0, r0)`.
    pub fn set_diagonal_block(&mut self, r0: usize, values: &[f64]) {
        for (k, &v) in values.iter().enumerate() {
            let e = self.at(r0 + k, r0 + k);
            self.data[e] = v;
        }
        self.footprint.cols |= bits(r0, values.len());
    }

    /// Writes `scale · I` (n × n) into the block at `(r0, c0)`; off-diagonal entries are set to 0.
    pub fn set_identity_block(&mut self, r0: usize, c0: usize, n: usize, scale: f64) {
        if n == 0 {
            return;
        }
        let _ = self.at(r0 + n - 1, c0 + n - 1);
        self.footprint.cols |= bits(c0, n);
        if r0 != c0 {
            self.footprint.off_diagonal_rows |= bits(r0, n);
        }
        for j in 0..n {
            let col = (c0 + j) * self.ld + r0;
            let dst = &mut self.data[col..col + n];
            dst.fill(0.0);
            dst[j] = scale;
        }
    }

    fn block_op<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        r0: usize,
        c0: usize,
        m: &Matrix<f64, R, C, S>,
        op: impl Fn(&mut f64, f64),
    ) {
        let (nr, nc) = m.shape();
        if nr == 0 || nc == 0 {
            return;
        }
        let _ = self.at(r0 + nr - 1, c0 + nc - 1);
        self.footprint.block(r0, c0, nr, nc);
        for j in 0..nc {
            let col = (c0 + j) * self.ld + r0;
            for (i, d) in self.data[col..col + nr].iter_mut().enumerate() {
                op(d, m[(i, j)]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2x3;

    fn footprint(nrows: usize, ncols: usize, write: impl FnOnce(&mut MatWriter<'_>)) -> Footprint {
        let mut data = vec![0.0; nrows * ncols];
        let mut w = MatWriter::new(&mut data, nrows, ncols, nrows);
        write(&mut w);
        w.footprint()
    }

    #[test]
    fn bit_ranges_stop_at_64() {
        assert_eq!(bits(0, 0), 0);
        assert_eq!(bits(2, 3), 0b11100);
        assert_eq!(bits(60, 10), 0xf << 60);
        assert_eq!(bits(0, 64), u64::MAX);
        assert_eq!(bits(64, 3), 0);
    }

    #[test]
    fn each_write_records_its_columns_and_off_diagonal_rows() {
        let f = footprint(8, 8, |w| w.set_diagonal_block(2, &[1.0, 2.0, 3.0]));
        assert_eq!(f, Footprint { cols: 0b11100, off_diagonal_rows: 0 });
        let f = footprint(8, 8, |w| w.set_block(1, 4, &Matrix2x3::repeat(1.0)));
        assert_eq!(f, Footprint { cols: 0b111_0000, off_diagonal_rows: 0b110 });
        let f = footprint(8, 8, |w| {
            w.set(3, 3, 1.0);
            w.add(5, 5, 1.0);
        });
        assert_eq!(f, Footprint { cols: 0b10_1000, off_diagonal_rows: 0 });
        let f = footprint(8, 8, |w| w.add(6, 1, 1.0));
        assert_eq!(f, Footprint { cols: 0b10, off_diagonal_rows: 0b100_0000 });
        let f = footprint(8, 8, |w| w.set_identity_block(0, 0, 3, 2.0));
        assert_eq!(f, Footprint { cols: 0b111, off_diagonal_rows: 0 });
        let f = footprint(8, 8, |w| w.set_identity_block(4, 0, 2, 2.0));
        assert_eq!(f, Footprint { cols: 0b11, off_diagonal_rows: 0b11_0000 });
        // A 1 × 1 block on the diagonal is a diagonal write; off it, it marks its row.
        let one = nalgebra::Matrix1::new(1.0);
        assert_eq!(footprint(8, 8, |w| w.set_block(2, 2, &one)).off_diagonal_rows, 0);
        assert_eq!(footprint(8, 8, |w| w.add_block(2, 3, &one)).off_diagonal_rows, 0b100);
    }
}
