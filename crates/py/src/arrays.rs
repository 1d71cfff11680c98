//! Moving (..., 2) arrays between numpy and the Rust crates: any array-like in (copied, so that
//! the computation may run without the GIL while Python threads go on), float64 arrays out in
//! the same leading shape.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray as _, PyArrayDyn, PyArrayLikeDyn, PyUntypedArrayMethods as _,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// From this many rows on, a batch runs with the GIL released (`py.detach`): below it, taking
/// and giving back the GIL costs more than it lets other threads do.
pub(crate) const DETACH_MIN_ROWS: usize = 4096;

/// An input of shape (..., 2), flattened to rows, with its leading shape kept.
pub(crate) struct Rows {
    /// The shape before the last axis; empty for a single pair.
    pub(crate) lead: Vec<usize>,
    /// The pairs, in C order.
    pub(crate) rows: Vec<[f64; 2]>,
}

impl Rows {
    /// Copies an array-like of shape (..., 2) (`what` names it in the error).
    pub(crate) fn from_array_like(
        array: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        what: &str,
    ) -> PyResult<Self> {
        let shape = array.shape();
        let Some((&last, lead)) = shape.split_last() else {
            return Err(PyValueError::new_err(format!(
                "{what} must have shape (..., 2), not a scalar"
            )));
        };
        if last != 2 {
            return Err(PyValueError::new_err(format!(
                "{what} must have shape (..., 2); its last axis has {last} entries"
            )));
        }
        let pairs = |flat: &[f64]| -> Vec<[f64; 2]> {
            flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
        };
        // A C-contiguous array is read as one slice; any other layout element by element.
        // (`as_slice` also accepts Fortran order, whose memory is not in row order.)
        let rows = match array.as_slice() {
            Ok(flat) if array.is_c_contiguous() => pairs(flat),
            _ => pairs(&array.as_array().iter().copied().collect::<Vec<_>>()),
        };
        Ok(Self {
            lead: lead.to_vec(),
            rows,
        })
    }

    /// The multi-index of flat row `i` in the leading shape.
    pub(crate) fn index_of(&self, i: usize) -> Vec<usize> {
        multi_index(&self.lead, i)
    }

    /// The leading shape followed by `tail`.
    pub(crate) fn shape_with(&self, tail: &[usize]) -> Vec<usize> {
        lead_then(&self.lead, tail)
    }
}

/// The multi-index, in a C-ordered array of shape `lead`, of flat element `i`.
fn multi_index(lead: &[usize], mut i: usize) -> Vec<usize> {
    let mut index = vec![0; lead.len()];
    for (slot, &n) in index.iter_mut().zip(lead).rev() {
        *slot = i % n;
        i /= n;
    }
    index
}

/// `lead` followed by `tail`.
fn lead_then(lead: &[usize], tail: &[usize]) -> Vec<usize> {
    lead.iter().chain(tail).copied().collect()
}

/// Runs `f` with the GIL released when `rows` is large enough to be worth it.
pub(crate) fn maybe_detach<T, F>(py: Python<'_>, rows: usize, f: F) -> T
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    if rows >= DETACH_MIN_ROWS {
        py.detach(f)
    } else {
        f()
    }
}

/// A float64 numpy array of `shape` holding `data` (C order).
pub(crate) fn to_numpy<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    ArrayD::from_shape_vec(IxDyn(shape), data)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))
}

/// An input whose trailing axes are a fixed block shape (3 for angles, 4 for a quaternion,
/// 3 x 3 for a rotation), flattened to blocks in C order, with its leading shape kept.
pub(crate) struct Blocks {
    /// The shape before the block's axes; empty for a single block.
    pub(crate) lead: Vec<usize>,
    /// Numbers per block.
    pub(crate) width: usize,
    /// The blocks' numbers, one after the other.
    pub(crate) data: Vec<f64>,
}

impl Blocks {
    /// Copies an array-like whose shape ends in `tail` (`what` names it in the error).
    pub(crate) fn from_array_like(
        array: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        tail: &[usize],
        what: &str,
    ) -> PyResult<Self> {
        let shape = array.shape();
        if !Self::ends_with(shape, tail) {
            return Err(PyValueError::new_err(format!(
                "{what} must have shape (..., {}), not {shape:?}",
                tail.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        // ndarray iterates in logical (C) order whatever the memory layout.
        Ok(Self {
            lead: shape[..shape.len() - tail.len()].to_vec(),
            width: tail.iter().product(),
            data: array.as_array().iter().copied().collect(),
        })
    }

    /// Whether `shape` ends in `tail`.
    pub(crate) fn ends_with(shape: &[usize], tail: &[usize]) -> bool {
        shape.len() >= tail.len() && shape[shape.len() - tail.len()..] == *tail
    }

    /// Number of blocks.
    pub(crate) fn len(&self) -> usize {
        self.data.len() / self.width.max(1)
    }

    /// Block `i`.
    pub(crate) fn block(&self, i: usize) -> &[f64] {
        &self.data[i * self.width..(i + 1) * self.width]
    }

    /// The multi-index of block `i` in the leading shape.
    pub(crate) fn index_of(&self, i: usize) -> Vec<usize> {
        multi_index(&self.lead, i)
    }

    /// The leading shape followed by `tail`.
    pub(crate) fn shape_with(&self, tail: &[usize]) -> Vec<usize> {
        lead_then(&self.lead, tail)
    }
}
