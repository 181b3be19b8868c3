//! Solves with `E + U V` where `E` is block diagonal over small groups of rows and `U V` has
//! the low rank of an island's degrees of freedom (`U`: rows × m, `V`: m × rows): the
//! Sherman–Morrison–Woodbury identity
//!
//! ```text
//! (E + U V)⁻¹ b = E⁻¹ b − G (I + V G)⁻¹ V E⁻¹ b,     G = E⁻¹ U,
//! ```
//!
//! one LU per group, one `m × m` LU of the capacitance `I + V G`. With a contact problem's
//! `W = Zᵀ Z + C` (`ncp.rs`) it costs `O(Σ g³ + rows · m²)` for groups of `g` rows and `m`
//! coordinates, where a dense LU would cost `O(rows³)`: a sheet pressed on a hundred corners
//! has nine coordinates, two hands holding it sixty-one.
//!
//! With no more rows than the rank the identity saves nothing, and where `E` is tiny against
//! `U V` (a rigid constraint's block of a Newton Jacobian is `r η`, `η` a part in 1e8 of `W`)
//! its solution is the difference of two vectors 1e8 times larger: `E + U V` is then formed and
//! factorised as it is (a phalanx's island: a dozen rows on some twenty coordinates).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use super::dense::Lu;

/// The factorisation's buffers.
#[derive(Clone, Debug)]
pub(crate) struct Woodbury {
    /// Per group: its rows (indices into the system), and its block's LU.
    rows: Vec<Vec<usize>>,
    blocks: Vec<Lu>,
    groups: usize,
    /// `Gᵀ = (E⁻¹ U)ᵀ` and `V`, both m × rows: a row's numbers contiguous.
    gt: Mat<f64>,
    v: Mat<f64>,
    capacitance: Lu,
    /// `E + U V` itself, factorised when the rows are no more than the rank (`dense`).
    whole: Lu,
    dense: bool,
    n: usize,
    m: usize,
    gathered: Vec<f64>,
    small: Vec<f64>,
}

impl Default for Woodbury {
    fn default() -> Self {
        Woodbury {
            rows: Vec::new(),
            blocks: Vec::new(),
            groups: 0,
            gt: Mat::zeros(0, 0),
            v: Mat::zeros(0, 0),
            capacitance: Lu::default(),
            whole: Lu::default(),
            dense: false,
            n: 0,
            m: 0,
            gathered: Vec::new(),
            small: Vec::new(),
        }
    }
}

fn ensure(mat: &mut Mat<f64>, rows: usize, cols: usize) {
    if mat.nrows() < rows || mat.ncols() < cols {
        *mat = Mat::zeros(rows.max(mat.nrows()), cols.max(mat.ncols() + mat.ncols() / 2));
    }
}

impl Woodbury {
    /// Factorises `E + U V` for a system of `n` rows and rank `m`: `groups` lists each group's
    /// rows, `fill_block(k, rows, block)` writes group `k`'s block of `E` (its rows in the order
    /// given), `u_row(i, out)` row `i` of `U` and `v_column(j, out)` column `j` of `V` (`m`
    /// entries each). False when a block or the capacitance is singular.
    pub fn factor<'g>(
        &mut self,
        n: usize,
        m: usize,
        groups: impl Iterator<Item = &'g [usize]>,
        mut fill_block: impl FnMut(usize, &[usize], MatMut<'_, f64>),
        mut u_row: impl FnMut(usize, &mut [f64]),
        mut v_column: impl FnMut(usize, &mut [f64]),
    ) -> bool {
        self.n = n;
        self.m = m;
        self.groups = 0;
        // No more rows than the rank: the identity saves nothing and can cancel (the module's
        // note), so `E + U V` is formed and factorised as it is.
        self.dense = n <= m;
        for rows in groups {
            if self.groups == self.rows.len() {
                self.rows.push(Vec::new());
                self.blocks.push(Lu::default());
            }
            let k = self.groups;
            self.rows[k].clear();
            self.rows[k].extend_from_slice(rows);
            fill_block(k, rows, self.blocks[k].matrix(rows.len()));
            if !self.dense && !self.blocks[k].factor() {
                return false;
            }
            self.groups += 1;
        }
        ensure(&mut self.gt, m, n);
        ensure(&mut self.v, m, n);
        for i in 0..n {
            // Uᵀ, overwritten by Gᵀ below unless the system is dense.
            u_row(i, &mut self.gt.col_as_slice_mut(i)[..m]);
            v_column(i, &mut self.v.col_as_slice_mut(i)[..m]);
        }
        if self.dense {
            let mut whole = self.whole.matrix(n);
            matmul(whole.as_mut(), Accum::Replace, self.gt.as_ref().submatrix(0, 0, m, n).transpose(), self.v.as_ref().submatrix(0, 0, m, n), 1.0, Par::Seq);
            for (rows, block) in self.rows.iter().zip(&self.blocks).take(self.groups) {
                let block = block.matrix_view();
                for (c, &j) in rows.iter().enumerate() {
                    for (r, &i) in rows.iter().enumerate() {
                        whole[(i, j)] += block[(r, c)];
                    }
                }
            }
            return self.whole.factor();
        }
        // G = E⁻¹ U, group by group (its rows gathered as a column-major g × m block).
        for k in 0..self.groups {
            let rows = &self.rows[k];
            let g = rows.len();
            self.gathered.clear();
            self.gathered.resize(g * m, 0.0);
            for (a, &i) in rows.iter().enumerate() {
                for (c, x) in self.gt.col_as_slice(i)[..m].iter().enumerate() {
                    self.gathered[c * g + a] = *x;
                }
            }
            self.blocks[k].solve_columns(MatMut::from_column_major_slice_mut(&mut self.gathered, g, m));
            for (a, &i) in rows.iter().enumerate() {
                for (c, x) in self.gt.col_as_slice_mut(i)[..m].iter_mut().enumerate() {
                    *x = self.gathered[c * g + a];
                }
            }
        }
        // I + V G = I + V (Gᵀ)ᵀ.
        let mut k = self.capacitance.matrix(m);
        matmul(k.as_mut(), Accum::Replace, self.v.as_ref().submatrix(0, 0, m, n), self.gt.as_ref().submatrix(0, 0, m, n).transpose(), 1.0, Par::Seq);
        for i in 0..m {
            k[(i, i)] += 1.0;
        }
        self.capacitance.factor()
    }

    /// Solves `(E + U V) y = b` in place (the first `n` entries of `b`).
    pub fn solve(&mut self, b: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        if self.dense {
            self.whole.solve(&mut b[..n]);
            return;
        }
        for k in 0..self.groups {
            let rows = &self.rows[k];
            self.gathered.clear();
            self.gathered.extend(rows.iter().map(|&i| b[i]));
            self.blocks[k].solve(&mut self.gathered);
            for (a, &i) in rows.iter().enumerate() {
                b[i] = self.gathered[a];
            }
        }
        // s = (I + V G)⁻¹ V y; y −= G s.
        self.small.clear();
        self.small.resize(m, 0.0);
        for (j, bj) in b[..n].iter().enumerate() {
            if *bj != 0.0 {
                for (s, v) in self.small.iter_mut().zip(&self.v.col_as_slice(j)[..m]) {
                    *s += v * bj;
                }
            }
        }
        self.capacitance.solve(&mut self.small);
        // y −= G s: one dot product per row, SIMD through faer.
        matmul(
            MatMut::from_column_major_slice_mut(&mut b[..n], n, 1),
            Accum::Add,
            self.gt.as_ref().submatrix(0, 0, m, n).transpose(),
            MatRef::from_column_major_slice(&self.small[..m], m, 1),
            -1.0,
            Par::Seq,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use rand::{Rng, SeedableRng};

    /// A random system of `n` rows and rank `m`: groups of up to eight rows, `E`'s blocks
    /// `2 I + noise`, `U` and `V` entries in ±1.
    struct System {
        groups: Vec<Vec<usize>>,
        e: DMatrix<f64>,
        u: DMatrix<f64>,
        v: DMatrix<f64>,
        b: DVector<f64>,
    }

    fn system(seed: u64, n: usize, m: usize) -> System {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let groups: Vec<Vec<usize>> = (0..n).step_by(8).map(|s| (s..(s + 8).min(n)).collect()).collect();
        let mut e = DMatrix::<f64>::zeros(n, n);
        for g in &groups {
            for &i in g {
                for &j in g {
                    e[(i, j)] = rng.random_range(-0.3..0.3) + if i == j { 2.0 } else { 0.0 };
                }
            }
        }
        let u = DMatrix::<f64>::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
        let v = DMatrix::<f64>::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0));
        let b = DVector::<f64>::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
        System { groups, e, u, v, b }
    }

    fn factor(w: &mut Woodbury, groups: &[Vec<usize>], e: &DMatrix<f64>, u: &DMatrix<f64>, v: &DMatrix<f64>) -> bool {
        let fill = |_, rows: &[usize], mut block: MatMut<'_, f64>| {
            for (a, &i) in rows.iter().enumerate() {
                for (b, &j) in rows.iter().enumerate() {
                    block[(a, b)] = e[(i, j)];
                }
            }
        };
        w.factor(
            e.nrows(),
            u.ncols(),
            groups.iter().map(|g| g.as_slice()),
            fill,
            |i, out| out.copy_from_slice(u.row(i).transpose().as_slice()),
            |j, out| out.copy_from_slice(v.column(j).as_slice()),
        )
    }

    #[test]
    fn solves_as_the_dense_system_does() {
        // More rows than the rank (the identity) and no more (the whole matrix factorised).
        for (n, m) in [(23, 5), (9, 14)] {
            let System { groups, e, u, v, b } = system(5, n, m);
            let mut w = Woodbury::default();
            assert!(factor(&mut w, &groups, &e, &u, &v));
            let mut y: Vec<f64> = b.iter().copied().collect();
            w.solve(&mut y);
            let expected = (&e + &u * &v).lu().solve(&b).unwrap();
            let error = (DVector::from_vec(y) - &expected).norm();
            assert!(error < 1e-10 * expected.norm(), "{n} x {m}: {error}");
        }
    }
}
