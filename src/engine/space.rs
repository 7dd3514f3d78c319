//! The dimension of the event core: what it needs of a position or velocity vector.
//!
//! Owns: [`Vector`], implemented for glam's `DVec2` (disks) and `DVec3` (spheres), and
//! the counts that follow from the dimension (a 3^d block of neighbour cells, the 3^(d-1)
//! cells of a block's face, the d fixed-point coordinates of a DSMC position). Everything else in the core is written once over it.

use glam::{DVec2, DVec3};
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, MulAssign, Sub, SubAssign};

/// A vector of f64 in `D` dimensions.
pub trait Vector:
    Copy
    + Default
    + PartialEq
    + std::fmt::Debug
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
    + Index<usize, Output = f64>
    + IndexMut<usize>
    + std::iter::Sum
    + Cells
{
    /// The dimension.
    const D: usize;
    /// Cells in a block of neighbours, 3^D.
    const BLOCK: usize;
    /// Cells entering a block when it moves one cell along an axis, 3^(D-1).
    const FACE: usize;
    /// The zero vector.
    const ZERO: Self;
    /// Scalar product.
    fn dot(self, o: Self) -> f64;
    /// Squared length.
    #[inline]
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    /// Length.
    #[inline]
    fn length(self) -> f64 {
        self.length_squared().sqrt()
    }
    /// The unit vector along `self` (glam's own rounding).
    fn normalize(self) -> Self;
    /// The vector whose component `k` is `f(k)`, called for k = 0, 1, ... in order.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The components, as a slice.
    fn as_slice(&self) -> &[f64];
}

impl crate::theory::Dim {
    /// The dimension of the vector type `V`.
    #[inline]
    pub fn of<V: Vector>() -> Self {
        match V::D {
            2 => Self::Two,
            3 => Self::Three,
            d => panic!("gran-node runs in 2 or 3 dimensions, not {d}"),
        }
    }
}

/// Cell indices of a block of 3^D cells, or of one of its faces (3^(D-1)).
pub trait CellList: Copy + Default + AsRef<[u32]> + AsMut<[u32]> {}
impl<const K: usize> CellList for [u32; K] where [u32; K]: Default {}

/// The block and face arrays of a dimension.
pub trait Cells {
    /// 3^D cell indices.
    type Block: CellList;
    /// 3^(D-1) cell indices.
    type Face: CellList;
    /// D fixed-point coordinates (a DSMC position in units of L / 2^32).
    type Fixed: CellList + PartialEq + std::fmt::Debug + Send + Sync;
}

impl Cells for DVec2 {
    type Block = [u32; 9];
    type Face = [u32; 3];
    type Fixed = [u32; 2];
}

impl Cells for DVec3 {
    type Block = [u32; 27];
    type Face = [u32; 9];
    type Fixed = [u32; 3];
}

impl Vector for DVec2 {
    const D: usize = 2;
    const BLOCK: usize = 9;
    const FACE: usize = 3;
    const ZERO: Self = DVec2::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    #[inline]
    fn normalize(self) -> Self {
        DVec2::normalize(self)
    }
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let x = f(0);
        DVec2::new(x, f(1))
    }
    #[inline]
    fn as_slice(&self) -> &[f64] {
        AsRef::<[f64; 2]>::as_ref(self)
    }
}

impl Vector for DVec3 {
    const D: usize = 3;
    const BLOCK: usize = 27;
    const FACE: usize = 9;
    const ZERO: Self = DVec3::ZERO;
    #[inline]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    #[inline]
    fn normalize(self) -> Self {
        DVec3::normalize(self)
    }
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let x = f(0);
        let y = f(1);
        DVec3::new(x, y, f(2))
    }
    #[inline]
    fn as_slice(&self) -> &[f64] {
        AsRef::<[f64; 3]>::as_ref(self)
    }
}
