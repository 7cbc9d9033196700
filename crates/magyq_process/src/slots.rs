//! Where a process model's blocks sit in x and δx, read from its own layout at build time (so
//! that no offset is written by hand, math §6 Eq 26).

use magyq_ekf::StateLayout;
use magyq_geometry::Quat;
use magyq_spec::{KeyPath, SpecError};
use nalgebra::Vector3;

/// The offsets of one named block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockSlot {
    /// Offset in the nominal state x.
    pub x: usize,
    /// Offset in the error state δx (row/column of P, F and Q).
    pub dx: usize,
}

impl BlockSlot {
    /// The block `name` of `layout`; a SpecError at `path` when it has none.
    pub fn of(layout: &StateLayout, name: &str, path: &KeyPath) -> Result<Self, SpecError> {
        layout.block(name).map(|b| Self { x: b.x_offset, dx: b.dx_offset }).ok_or_else(|| {
            SpecError::new(path.clone(), format!("the process layout has no block `{name}`"))
        })
    }

    /// The quaternion (4 components, scalar first) at this block of `x`.
    #[inline]
    pub fn quat(&self, x: &[f64]) -> Quat {
        Quat::from_column_slice(&x[self.x..self.x + 4])
    }

    /// The 3-vector at this block of `x`.
    #[inline]
    pub fn vec3(&self, x: &[f64]) -> Vector3<f64> {
        Vector3::from_column_slice(&x[self.x..self.x + 3])
    }

    /// Writes the quaternion `q` at this block of `x`.
    #[inline]
    pub fn set_quat(&self, x: &mut [f64], q: &Quat) {
        x[self.x..self.x + 4].copy_from_slice(q.as_slice());
    }

    /// Writes the 3-vector `v` at this block of `x`.
    #[inline]
    pub fn set_vec3(&self, x: &mut [f64], v: &Vector3<f64>) {
        x[self.x..self.x + 3].copy_from_slice(v.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_ekf::BlockKind;

    #[test]
    fn offsets_come_from_the_layout_and_a_missing_block_is_an_error() {
        let layout = StateLayout::new()
            .with_block("attitude", BlockKind::RotationError, 4)
            .and_then(|l| l.with_block("gyro_bias", BlockKind::Vector, 3))
            .unwrap();
        let p = KeyPath::root();
        assert_eq!(BlockSlot::of(&layout, "gyro_bias", &p).unwrap(), BlockSlot { x: 4, dx: 3 });
        let e = BlockSlot::of(&layout, "accel_bias", &p).unwrap_err();
        assert!(e.reason.contains("accel_bias"), "{e}");
        let slot = BlockSlot { x: 4, dx: 3 };
        let mut x = [0.0; 7];
        slot.set_vec3(&mut x, &Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(x, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        assert_eq!(slot.vec3(&x), Vector3::new(1.0, 2.0, 3.0));
        let q = BlockSlot { x: 0, dx: 0 };
        q.set_quat(&mut x, &Quat::new(0.5, 0.5, 0.5, 0.5));
        assert_eq!(q.quat(&x), Quat::new(0.5, 0.5, 0.5, 0.5));
    }
}
