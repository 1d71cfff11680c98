//! Moving arrays between numpy and the Rust crates without copies.
//!
//! An input whose trailing axes are a fixed block shape (2 for a point or a pair of motor
//! angles, 3 for wrist angles, 4 for a quaternion, 3 x 3 for a rotation) is read in place when
//! it is a C-contiguous float64 array, and converted once otherwise (lists, integers, Fortran
//! order, strided views). Answers are written in place into new numpy arrays of the input's
//! leading shape, with the GIL released for large batches ([`map_rows`]).
//!
//! While the GIL is released another Python thread could write into the input array, as it
//! could during numpy's own GIL-free loops; the bindings never write into an input.

use std::borrow::Cow;
use std::convert::Infallible;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, Element, IntoPyArray as _, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods as _,
    PyReadwriteArrayDyn, PyUntypedArrayMethods as _,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// From this many rows on, a batch runs with the GIL released (`py.detach`): below it, taking
/// and giving back the GIL costs more than it lets other threads do.
pub(crate) const DETACH_MIN_ROWS: usize = 4096;

/// An input whose trailing axes are a fixed block shape, flattened to blocks in C order, with
/// its leading shape kept. Borrows the numpy buffer when its layout allows.
pub(crate) struct Blocks<'a> {
    /// The shape before the block's axes; empty for a single block.
    pub(crate) lead: Vec<usize>,
    /// Numbers per block.
    pub(crate) width: usize,
    /// The blocks' numbers, one after the other.
    pub(crate) data: Cow<'a, [f64]>,
}

impl<'a> Blocks<'a> {
    /// Reads an array-like whose shape ends in `tail` (`what` names it in the error).
    pub(crate) fn from_array_like(
        array: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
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
        // A C-contiguous array is its own row-major buffer; any other layout is copied in
        // logical (C) order. (`as_slice` also accepts Fortran order, whose memory is not.)
        let data = match array.as_slice() {
            Ok(flat) if array.is_c_contiguous() => Cow::Borrowed(flat),
            _ => Cow::Owned(array.as_array().iter().copied().collect()),
        };
        Ok(Self {
            lead: shape[..shape.len() - tail.len()].to_vec(),
            width: tail.iter().product(),
            data,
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

    /// The blocks as arrays of `N` numbers (`N` is the block's width).
    pub(crate) fn rows<const N: usize>(&self) -> &[[f64; N]] {
        debug_assert_eq!(N, self.width, "rows of the block's width");
        self.data.as_chunks::<N>().0
    }

    /// The multi-index of block `i` in the leading shape; None for a single block.
    pub(crate) fn index_of(&self, mut i: usize) -> Option<Vec<usize>> {
        if self.lead.is_empty() {
            return None;
        }
        let mut index = vec![0; self.lead.len()];
        for (slot, &n) in index.iter_mut().zip(&self.lead).rev() {
            *slot = i % n;
            i /= n;
        }
        Some(index)
    }

    /// The leading shape followed by `tail`.
    pub(crate) fn shape_with(&self, tail: &[usize]) -> Vec<usize> {
        self.lead.iter().chain(tail).copied().collect()
    }

    /// A new numpy array of the leading shape followed by `tail`, to be written in place.
    pub(crate) fn output<'py>(&self, py: Python<'py>, tail: &[usize]) -> F64Array<'py> {
        zeros(py, &self.shape_with(tail))
    }
}

/// A float64 numpy array of any shape.
pub(crate) type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A new zero-filled numpy array of `shape` (C order): numpy takes its memory from `calloc`,
/// so the zeros cost nothing until the answer is written over them.
pub(crate) fn zeros<'py, T: Element>(
    py: Python<'py>,
    shape: &[usize],
) -> Bound<'py, PyArrayDyn<T>> {
    PyArrayDyn::zeros(py, IxDyn(shape), false)
}

/// The buffer of an array made by [`zeros`], for writing in place.
pub(crate) fn buffer<'a, T: Element>(
    array: &'a mut PyReadwriteArrayDyn<'_, T>,
) -> PyResult<&'a mut [T]> {
    array
        .as_slice_mut()
        .map_err(|e| PyValueError::new_err(format!("internal layout error: {e}")))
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

/// Maps `f` over `rows` into numpy arrays, in place: each answer's `W` numbers are dealt out
/// to `outputs` in order, each taking as many per row as it is wide (its length over the
/// number of rows). Strict: stops at the first refusal and returns its row; otherwise a
/// refused row is NaN in every output. Runs without the GIL for large batches.
pub(crate) fn map_rows<const N: usize, const W: usize, E: Send>(
    py: Python<'_>,
    rows: &[[f64; N]],
    outputs: &[F64Array<'_>],
    strict: bool,
    f: impl Fn(&[f64; N]) -> Result<[f64; W], E> + Sync,
) -> PyResult<Result<(), (usize, E)>> {
    let mut guards: Vec<_> = outputs.iter().map(|a| a.readwrite()).collect();
    let mut buffers = guards
        .iter_mut()
        .map(buffer)
        .collect::<PyResult<Vec<_>>>()?;
    let n = rows.len().max(1);
    debug_assert_eq!(
        buffers.iter().map(|b| b.len()).sum::<usize>(),
        W * rows.len()
    );
    Ok(maybe_detach(py, rows.len(), || {
        match buffers.as_mut_slice() {
            // One output: rows of W numbers, written whole.
            [only] => fill(rows, only.as_chunks_mut::<W>().0, strict, &f),
            many => {
                let widths: Vec<usize> = many.iter().map(|b| b.len() / n).collect();
                for (i, row) in rows.iter().enumerate() {
                    let answer = match f(row) {
                        Ok(v) => v,
                        Err(why) if strict => return Err((i, why)),
                        Err(_) => [f64::NAN; W],
                    };
                    let mut from = 0;
                    for (out, &w) in many.iter_mut().zip(&widths) {
                        out[i * w..(i + 1) * w].copy_from_slice(&answer[from..from + w]);
                        from += w;
                    }
                }
                Ok(())
            }
        }
    }))
}

/// [`map_rows`] for an `f` that answers every row.
pub(crate) fn map_all<const N: usize, const W: usize>(
    py: Python<'_>,
    rows: &[[f64; N]],
    outputs: &[F64Array<'_>],
    f: impl Fn(&[f64; N]) -> [f64; W] + Sync,
) -> PyResult<()> {
    let Ok(()) = map_rows(py, rows, outputs, true, |row| Ok::<_, Infallible>(f(row)))?;
    Ok(())
}

/// [`map_rows`] into a single output of rows `W` wide.
fn fill<const N: usize, const W: usize, E>(
    rows: &[[f64; N]],
    out: &mut [[f64; W]],
    strict: bool,
    f: impl Fn(&[f64; N]) -> Result<[f64; W], E>,
) -> Result<(), (usize, E)> {
    for (i, (row, slot)) in rows.iter().zip(out).enumerate() {
        *slot = match f(row) {
            Ok(v) => v,
            Err(why) if strict => return Err((i, why)),
            Err(_) => [f64::NAN; W],
        };
    }
    Ok(())
}

/// A numpy array of `shape` holding `data` (C order), taking over its memory.
pub(crate) fn to_numpy<'py, T: Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    ArrayD::from_shape_vec(IxDyn(shape), data)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))
}
