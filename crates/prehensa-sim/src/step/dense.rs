//! Dense square matrices of a changing size and their LU factorisation (faer's blocked LU with
//! partial pivoting, single-threaded), in buffers that grow to the largest size
//! seen and are then reused: the direct solve of an island allocates nothing once warm.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::{Mat, MatMut, MatRef, Par};

/// An `n × n` matrix in a buffer of capacity `≥ n` (column-major, leading dimension the
/// capacity).
#[derive(Clone, Debug)]
pub(crate) struct Square {
    data: Mat<f64>,
    n: usize,
}

impl Default for Square {
    fn default() -> Self {
        Square { data: Mat::zeros(0, 0), n: 0 }
    }
}

impl Square {
    /// Makes this an `n × n` matrix of zeros (growing the buffer by half at least when needed).
    pub fn zeroed(&mut self, n: usize) {
        if n > self.data.nrows() {
            let cap = n.max(self.data.nrows() + self.data.nrows() / 2);
            self.data = Mat::zeros(cap, cap);
        }
        self.n = n;
        self.view_mut().fill(0.0);
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    pub fn view(&self) -> MatRef<'_, f64> {
        self.data.as_ref().submatrix(0, 0, self.n, self.n)
    }

    pub fn view_mut(&mut self) -> MatMut<'_, f64> {
        self.data.as_mut().submatrix_mut(0, 0, self.n, self.n)
    }
}

fn grow_stack(buffer: &mut MemBuffer, capacity: &mut StackReq, needed: StackReq) {
    if needed.size_bytes() > capacity.size_bytes() || needed.align_bytes() > capacity.align_bytes() {
        *buffer = MemBuffer::new(needed);
        *capacity = needed;
    }
}

/// `P A = L U` of a square matrix, for solves with it.
pub(crate) struct Lu {
    lu: Square,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    buffer: MemBuffer,
    capacity: StackReq,
}

impl std::fmt::Debug for Lu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lu({})", self.lu.dim())
    }
}

impl Clone for Lu {
    fn clone(&self) -> Self {
        Lu::default()
    }
}

impl Default for Lu {
    fn default() -> Self {
        Lu { lu: Square::default(), perm: Vec::new(), perm_inv: Vec::new(), buffer: MemBuffer::new(StackReq::EMPTY), capacity: StackReq::EMPTY }
    }
}

impl Lu {
    /// The matrix to factorise: an `n × n` of zeros to fill, then [`Lu::factor`].
    pub fn matrix(&mut self, n: usize) -> MatMut<'_, f64> {
        self.lu.zeroed(n);
        self.lu.view_mut()
    }

    /// The matrix filled through [`Lu::matrix`] (its factors once [`Lu::factor`] ran).
    pub fn matrix_view(&self) -> MatRef<'_, f64> {
        self.lu.view()
    }

    /// Factorises the matrix filled through [`Lu::matrix`]; false when a pivot is zero or the
    /// factor is not finite.
    pub fn factor(&mut self) -> bool {
        let n = self.lu.dim();
        self.perm.resize(n, 0);
        self.perm_inv.resize(n, 0);
        let needed = lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
            .or(faer::linalg::lu::partial_pivoting::solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
        grow_stack(&mut self.buffer, &mut self.capacity, needed);
        let stack = MemStack::new(&mut self.buffer);
        let _ = lu_in_place(self.lu.view_mut(), &mut self.perm, &mut self.perm_inv, Par::Seq, stack, Default::default());
        let a = self.lu.view();
        (0..n).all(|i| a[(i, i)] != 0.0 && a[(i, i)].is_finite())
    }

    /// Solves `A x = b` in place (the first `n` entries of `rhs`).
    pub fn solve(&mut self, rhs: &mut [f64]) {
        let n = self.lu.dim();
        self.solve_columns(MatMut::from_column_major_slice_mut(&mut rhs[..n], n, 1));
    }

    /// Solves `A X = B` in place for every column of `rhs` (`n` rows).
    pub fn solve_columns(&mut self, rhs: MatMut<'_, f64>) {
        let n = self.lu.dim();
        let needed = faer::linalg::lu::partial_pivoting::solve::solve_in_place_scratch::<usize, f64>(n, rhs.ncols(), Par::Seq);
        let needed = needed.or(self.capacity);
        grow_stack(&mut self.buffer, &mut self.capacity, needed);
        let stack = MemStack::new(&mut self.buffer);
        // SAFETY: `perm` and `perm_inv` are the inverse permutations of `n` rows `lu_in_place`
        // wrote in `factor`.
        let perm = unsafe { faer::perm::PermRef::new_unchecked(&self.perm, &self.perm_inv, n) };
        let a = self.lu.view();
        faer::linalg::lu::partial_pivoting::solve::solve_in_place(a, a, perm, rhs, Par::Seq, stack);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_against_nalgebra() {
        for n in [1usize, 3, 17, 40] {
            let a = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 / 17.0 + if i == j { n as f64 } else { 0.0 });
            let b = nalgebra::DVector::<f64>::from_fn(n, |i, _| 1.0 + (i as f64).sin());
            let mut lu = Lu::default();
            let mut m = lu.matrix(n);
            for j in 0..n {
                for i in 0..n {
                    m[(i, j)] = a[(i, j)];
                }
            }
            assert!(lu.factor());
            let mut x: Vec<f64> = b.iter().copied().collect();
            lu.solve(&mut x);
            let expected = a.clone().lu().solve(&b).unwrap();
            assert!((nalgebra::DVector::from_vec(x) - &expected).norm() < 1e-12 * expected.norm());
        }
        // A singular matrix is refused.
        let mut lu = Lu::default();
        let _ = lu.matrix(2);
        assert!(!lu.factor());
    }
}
