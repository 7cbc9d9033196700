//! State layout: named blocks of the nominal state x and of the error state δx.

use serde::{Deserialize, Serialize};

use crate::error::EkfError;

/// How a block's nominal part is corrected by its error-state part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockKind {
    /// Euclidean vector: x += δx.
    Vector,
    /// Additive quaternion (scalar first, MAGYQ paper Eq 27): x += δx, then normalise the 4 components.
    Quaternion,
    /// Unit quaternion (scalar first) with a 3-dim rotation error δθ:
    /// q ← normalize(q ⊗ (1, δθ/2)) (multiplicative EKF).
    RotationError,
}

impl BlockKind {
    /// Error-state length for a block of nominal length `len`, or `None` if invalid.
    fn dx_len(self, len: usize) -> Option<usize> {
        match (self, len) {
            (_, 0) => None,
            (BlockKind::Vector, n) => Some(n),
            (BlockKind::Quaternion, 4) => Some(4),
            (BlockKind::RotationError, 4) => Some(3),
            _ => None,
        }
    }

    /// Whether the nominal block is a quaternion that is kept unit.
    pub(crate) fn is_quaternion(self) -> bool {
        matches!(self, BlockKind::Quaternion | BlockKind::RotationError)
    }
}

/// One named block: where it sits in x and in δx.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Block name (unique in the layout).
    pub name: String,
    /// Retraction kind.
    pub kind: BlockKind,
    /// Offset in the nominal state x.
    pub x_offset: usize,
    /// Length in x.
    pub x_len: usize,
    /// Offset in the error state δx (row/column of P).
    pub dx_offset: usize,
    /// Length in δx.
    pub dx_len: usize,
}

/// Ordered list of named blocks; sizes x, P and the engine's workspaces.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StateLayout {
    blocks: Vec<Block>,
    x_dim: usize,
    dx_dim: usize,
}

impl StateLayout {
    /// Empty layout.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a block of nominal length `len` (4 for `Quaternion` and `RotationError`).
    ///
    /// Errors on an empty or duplicate name, `len == 0`, or a quaternion block with `len != 4`.
    pub fn with_block(mut self, name: &str, kind: BlockKind, len: usize) -> Result<Self, EkfError> {
        if name.is_empty() {
            return Err(layout_err("block name is empty".to_owned()));
        }
        if self.block(name).is_some() {
            return Err(layout_err(format!("duplicate block name `{name}`")));
        }
        let dx_len = kind.dx_len(len).ok_or_else(|| {
            layout_err(format!(
                "block `{name}`: length {len} is invalid for {kind:?} (Vector: ≥ 1, quaternions: 4)"
            ))
        })?;
        self.blocks.push(Block {
            name: name.to_owned(),
            kind,
            x_offset: self.x_dim,
            x_len: len,
            dx_offset: self.dx_dim,
            dx_len,
        });
        self.x_dim += len;
        self.dx_dim += dx_len;
        Ok(self)
    }

    /// Nominal state length.
    pub fn x_dim(&self) -> usize {
        self.x_dim
    }

    /// Error-state length (size of P).
    pub fn dx_dim(&self) -> usize {
        self.dx_dim
    }

    /// All blocks, in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// The block with this name.
    pub fn block(&self, name: &str) -> Option<&Block> {
        self.blocks.iter().find(|b| b.name == name)
    }

    /// The block with this name and kind, or a `MissingBlock` error listing the layout's blocks.
    pub fn require(&self, name: &str, kind: BlockKind) -> Result<&Block, EkfError> {
        match self.block(name) {
            Some(b) if b.kind == kind => Ok(b),
            _ => Err(EkfError::MissingBlock {
                name: name.to_owned(),
                kind,
                available: self.blocks.iter().map(|b| b.name.clone()).collect(),
            }),
        }
    }

    /// Names of the nominal state components: `"attitude[0]"`, …
    pub fn x_names(&self) -> Vec<String> {
        self.names(|b| b.x_len)
    }

    /// Names of the error-state components (rows of P).
    pub fn dx_names(&self) -> Vec<String> {
        self.names(|b| b.dx_len)
    }

    fn names(&self, len: impl Fn(&Block) -> usize) -> Vec<String> {
        self.blocks
            .iter()
            .flat_map(|b| (0..len(b)).map(move |i| format!("{}[{i}]", b.name)))
            .collect()
    }
}

fn layout_err(reason: String) -> EkfError {
    EkfError::Layout { reason }
}
