//! One island's contact problem, `u = W x + q` over the constraints of its working set —
//! contacts (three rows: normal, two tangents; the exact Coulomb cone, cut at the contact's
//! largest normal impulse) and scalar rows (joint limits, `x ≥ 0 ⊥ u ≥ 0`; hinges, `x` within
//! bounds, `u = 0` inside) — with the residual both the Gauss–Seidel sweep and the direct solvers
//! stop on (`coulomb::residual`).
//!
//! `W` is kept factored as the island's bodies give it, `W = Zᵀ Z + C`: `Z` (island coordinates
//! × rows) holds each row's half-solve `Ẑ = D^{-1/2} L⁻ᵀ Jᵀ` (`assemble.rs`), so `Zᵀ Z` has the
//! rank of the island's degrees of freedom however many contacts press on them, and `C` holds
//! the pads' compliance, block diagonal over the groups of rows one pad couples (a rigid contact
//! and a limit row are groups of their own, with no compliance). A product with `W` costs
//! `O(rows × coordinates)`, and the direct solvers factorise through that structure
//! (`woodbury.rs`), never a dense `rows × rows` matrix.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use nalgebra::{Matrix3, Vector3};

use super::coulomb::{project_on_capped_cone, residual};

/// A coupling block at least this share of a contact's own compliance block means the two
/// contacts load one pad node (the same node gives exactly 1; neighbouring nodes far less).
const SHARED_NODE: f64 = 0.99;

/// The law of one constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Law {
    /// A contact: the friction coefficient and the largest normal impulse, N·s.
    Contact { mu: f64, cap: f64 },
    /// A scalar row: its impulse within `[lower, upper]` (a limit: `[0, ∞)`), `u = 0` inside,
    /// and its compliance (an entry of `C`).
    Row { lower: f64, upper: f64, compliance: f64 },
}

impl Law {
    /// Rows of the constraint.
    pub fn dim(&self) -> usize {
        match self {
            Law::Contact { .. } => 3,
            Law::Row { .. } => 1,
        }
    }
}

/// `u = (Zᵀ Z + C) x + q` with the constraints' laws.
#[derive(Clone, Debug)]
pub(crate) struct IslandProblem {
    /// The island's coordinates × rows (capacity may exceed the sizes in use).
    pub z: Mat<f64>,
    /// Coordinates and rows in use.
    pub coordinates: usize,
    n: usize,
    /// The pads' compliance: (row block, column block, 3 × 3) by the blocks' first rows,
    /// sorted, the diagonal ones included; per constraint, where its row block's entries start.
    pub compliance: Vec<(usize, usize, Matrix3<f64>)>,
    pub compliance_from: Vec<usize>,
    /// The groups of constraints the compliance couples: `group_of[k]` per constraint, and per
    /// group its constraints (indices into `laws`), ascending (the first `group_count` in use).
    pub group_of: Vec<usize>,
    pub groups: Vec<Vec<usize>>,
    pub group_count: usize,
    pub q: Vec<f64>,
    /// Per constraint: its first row and its law.
    pub laws: Vec<(usize, Law)>,
    /// Per constraint, its diagonal block of `W` (a limit row's in `[0][0]`).
    pub diagonal: Vec<Matrix3<f64>>,
    /// Scratch of `coordinates` entries.
    scratch: Vec<f64>,
}

impl Default for IslandProblem {
    fn default() -> Self {
        IslandProblem {
            z: Mat::zeros(0, 0),
            coordinates: 0,
            n: 0,
            compliance: Vec::new(),
            compliance_from: Vec::new(),
            group_of: Vec::new(),
            groups: Vec::new(),
            group_count: 0,
            q: Vec::new(),
            laws: Vec::new(),
            diagonal: Vec::new(),
            scratch: Vec::new(),
        }
    }
}

impl IslandProblem {
    /// Rows.
    pub fn n(&self) -> usize {
        self.n
    }

    /// An empty problem of `n` rows over `coordinates` island coordinates (`Z` zeroed, laws,
    /// compliance and groups to be filled).
    pub fn reset(&mut self, coordinates: usize, n: usize) {
        if self.z.nrows() < coordinates || self.z.ncols() < n {
            let (r, c) = (coordinates.max(self.z.nrows()), n.max(self.z.ncols() + self.z.ncols() / 2));
            self.z = Mat::zeros(r, c);
        }
        self.z.as_mut().submatrix_mut(0, 0, coordinates, n).fill(0.0);
        self.coordinates = coordinates;
        self.n = n;
        self.compliance.clear();
        self.compliance_from.clear();
        self.group_of.clear();
        self.groups.iter_mut().for_each(Vec::clear);
        self.group_count = 0;
        self.q.clear();
        self.q.resize(n, 0.0);
        self.laws.clear();
        self.diagonal.clear();
        self.scratch.clear();
        self.scratch.resize(coordinates, 0.0);
    }

    /// The groups in use.
    pub fn groups(&self) -> &[Vec<usize>] {
        &self.groups[..self.group_count]
    }

    /// Column `j` of `Z` (row `j`'s half-solve over the island's coordinates).
    pub fn z_column(&self, j: usize) -> &[f64] {
        &self.z.col_as_slice(j)[..self.coordinates]
    }

    /// `y = Z x` (island coordinates).
    pub fn z_times(&self, x: &[f64], y: &mut [f64]) {
        let m = self.coordinates;
        y[..m].fill(0.0);
        for (j, &xj) in x[..self.n].iter().enumerate() {
            if xj != 0.0 {
                for (yi, zi) in y[..m].iter_mut().zip(self.z_column(j)) {
                    *yi += zi * xj;
                }
            }
        }
    }

    /// `u = W x` (no `q`), through `Z` and the pads' blocks.
    pub fn w_times(&mut self, x: &[f64], u: &mut [f64]) {
        let mut y = std::mem::take(&mut self.scratch);
        self.z_times(x, &mut y);
        // u = Zᵀ y: one dot product per row, SIMD through faer (a scalar sum does not vectorise).
        let (m, n) = (self.coordinates, self.n);
        matmul(
            MatMut::from_column_major_slice_mut(&mut u[..n], n, 1),
            Accum::Replace,
            self.z.as_ref().submatrix(0, 0, m, n).transpose(),
            MatRef::from_column_major_slice(&y[..m], m, 1),
            1.0,
            Par::Seq,
        );
        self.scratch = y;
        for &(o, law) in &self.laws {
            if let Law::Row { compliance, .. } = law {
                u[o] += compliance * x[o];
            }
        }
        for (r, c, block) in &self.compliance {
            let p = Vector3::new(x[*c], x[c + 1], x[c + 2]);
            let v = block * p;
            u[*r] += v[0];
            u[r + 1] += v[1];
            u[r + 2] += v[2];
        }
    }

    /// `u = W x + q`.
    pub fn velocity(&mut self, x: &[f64], u: &mut [f64]) {
        self.w_times(x, u);
        for (ui, qi) in u[..self.n].iter_mut().zip(&self.q) {
            *ui += qi;
        }
    }

    /// The largest diagonal entry of `W`.
    /// Constraint `k`'s mean diagonal entry of `W` (its rows' inverse effective mass, the scale
    /// of its impulse-to-velocity map).
    pub fn mean_diagonal(&self, k: usize) -> f64 {
        let (_, law) = self.laws[k];
        let d = &self.diagonal[k];
        (0..law.dim()).map(|i| d[(i, i)]).sum::<f64>() / law.dim() as f64
    }

    pub fn largest_diagonal(&self) -> f64 {
        self.laws.iter().zip(&self.diagonal).map(|((_, law), d)| (0..law.dim()).map(|i| d[(i, i)]).fold(0.0, f64::max)).fold(0.0, f64::max)
    }

    /// The residual of constraint `k` at `x` with velocity `u` (De Saxcé's natural map with
    /// `ρ = 3 / tr W_kk` for a contact, `|min(x W_kk, u)|` for a row), m/s.
    pub fn constraint_residual(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let (o, law) = self.laws[k];
        match law {
            Law::Contact { mu, cap } => {
                let p = Vector3::new(x[o], x[o + 1], x[o + 2]);
                let v = Vector3::new(u[o], u[o + 1], u[o + 2]);
                residual(&self.diagonal[k], &p, &v, mu, cap)
            }
            Law::Row { lower, upper, .. } => {
                let d = self.diagonal[k][(0, 0)];
                if !(d > 0.0) {
                    return u[o].min(0.0).abs();
                }
                (x[o] - (x[o] - u[o] / d).clamp(lower, upper)).abs() * d
            }
        }
    }

    /// The largest residual over the constraints, with `u` the velocity at `x`.
    pub fn residual(&self, x: &[f64], u: &[f64]) -> f64 {
        (0..self.laws.len()).map(|k| self.constraint_residual(k, x, u)).fold(0.0, f64::max)
    }

    /// Projects `x` onto the admissible set (cones cut at their caps, rows non-negative).
    pub fn project(&self, x: &mut [f64]) {
        for &(o, law) in &self.laws {
            match law {
                Law::Contact { mu, cap } => {
                    let p = project_on_capped_cone(&Vector3::new(x[o], x[o + 1], x[o + 2]), mu, cap);
                    x[o..o + 3].copy_from_slice(p.as_slice());
                }
                Law::Row { lower, upper, .. } => x[o] = x[o].clamp(lower, upper),
            }
        }
    }

    /// De Saxcé's shift of velocity `u`: `μ ‖u_t‖` on each contact's normal row, zero elsewhere.
    pub fn shift(&self, u: &[f64], s: &mut [f64]) {
        s[..self.n].fill(0.0);
        for &(o, law) in &self.laws {
            if let Law::Contact { mu, .. } = law {
                s[o] = mu * u[o + 1].hypot(u[o + 2]);
            }
        }
    }

    /// The pads' compliance blocks on constraint `k`'s rows: (its first row, the column block's
    /// first row, 3 × 3).
    pub fn compliance_row(&self, k: usize) -> &[(usize, usize, Matrix3<f64>)] {
        let end = self.compliance_from.get(k + 1).copied().unwrap_or(self.compliance.len());
        &self.compliance[self.compliance_from[k]..end]
    }

    /// The smallest diagonal entry of constraint `k`'s own compliance (a pad's, a surface's, a
    /// compliant row's): 0 for a rigid constraint.
    pub fn own_compliance(&self, k: usize) -> f64 {
        let (o, law) = self.laws[k];
        match law {
            Law::Row { compliance, .. } => compliance,
            Law::Contact { .. } => {
                self.compliance_row(k).iter().find(|(_, c, _)| *c == o).map_or(0.0, |(_, _, entry)| entry[(0, 0)].min(entry[(1, 1)]).min(entry[(2, 2)]))
            }
        }
    }

    /// Whether contact `k` loads a pad node that another of the island's contacts loads as much
    /// (their coupling block as large as `k`'s own: a node pinched between two tools). The pad's
    /// compliance over the two is then singular — it sees only the sum of their forces — so it
    /// does not make `k`'s rows regular.
    pub fn shares_compliance(&self, k: usize) -> bool {
        let (o, law) = self.laws[k];
        if !matches!(law, Law::Contact { .. }) {
            return false;
        }
        let blocks = self.compliance_row(k);
        let Some(own) = blocks.iter().find(|(_, c, _)| *c == o).map(|(_, _, entry)| entry.norm()) else {
            return false;
        };
        blocks.iter().any(|(_, c, entry)| *c != o && entry.norm() >= SHARED_NODE * own)
    }

    /// Fills the block of `B (C + σ_k I)` (+ `A` on each constraint's own rows) over `rows`
    /// (problem rows, each constraint's rows together) into `block`, with `local` a scratch of
    /// `n` entries set to `usize::MAX` (left so): the part of a direct solver's matrix that one
    /// group of rows contributes. `ab(k)`: constraint `k`'s blocks `(A, B)`; `sigma(k)` its
    /// regularisation.
    pub fn fill_group_block(
        &self,
        rows: &[usize],
        local: &mut [usize],
        sigma: impl Fn(usize) -> f64,
        owner: &[(usize, usize)],
        ab: impl Fn(usize) -> (Matrix3<f64>, Matrix3<f64>),
        mut block: faer::MatMut<'_, f64>,
    ) {
        for (i, &r) in rows.iter().enumerate() {
            local[r] = i;
        }
        for (i, &r) in rows.iter().enumerate() {
            let (k, la) = owner[r];
            let (o, law) = self.laws[k];
            let (ak, bk) = ab(k);
            let sigma_k = sigma(k);
            for lb in 0..law.dim() {
                block[(i, local[o + lb])] += ak[(la, lb)] + bk[(la, lb)] * sigma_k;
            }
            if let Law::Row { compliance, .. } = law {
                block[(i, local[o])] += bk[(0, 0)] * compliance;
            }
            for (_, c, entry) in self.compliance_row(k) {
                for lrow in 0..3 {
                    let bl = bk[(la, lrow)];
                    if bl == 0.0 {
                        continue;
                    }
                    for col in 0..3 {
                        let j = local[c + col];
                        if j != usize::MAX {
                            block[(i, j)] += bl * entry[(lrow, col)];
                        }
                    }
                }
            }
        }
        for &r in rows {
            local[r] = usize::MAX;
        }
    }

    /// The compliance entry `C[i][j]` between two rows (0 if none).
    pub fn compliance_entry(&self, i: usize, j: usize) -> f64 {
        let (ki, kj) = (self.constraint_of(i), self.constraint_of(j));
        let (oi, oj) = (self.laws[ki].0, self.laws[kj].0);
        if let Law::Row { compliance, .. } = self.laws[ki].1 {
            return if i == j { compliance } else { 0.0 };
        }
        match self.compliance_row(ki).binary_search_by(|(_, c, _)| c.cmp(&oj)) {
            Ok(k) => self.compliance_row(ki)[k].2[(i - oi, j - oj)],
            Err(_) => 0.0,
        }
    }

    /// The constraint holding row `i`.
    fn constraint_of(&self, i: usize) -> usize {
        self.laws.partition_point(|(o, _)| *o <= i) - 1
    }
}
