//! The Newton iteration's linear solver: LU with partial pivoting, as diffsol's own
//! dense one computes it, replaying a recorded elimination over the entries that
//! can be nonzero.
//!
//! The hydraulics' iteration matrix `I − hγJ` is block-diagonal with a border (each
//! member's states couple to the global ones, not to each other's): of the reference
//! pump's 400 entries, 88 are nonzero after the elimination. The first factorization
//! records the pivots, taken as diffsol's dense LU takes them, and which entries the
//! elimination can make nonzero (the matrix's nonzeros and their fill); later ones
//! replay that record on those entries alone while the matrix has no nonzero outside
//! its pattern and each column's largest entry is the recorded pivot, and record
//! afresh (the pattern grown by the new nonzeros) where either fails. The arithmetic
//! on each entry is the dense elimination's, in its order; the entries skipped are
//! zero, and the dense elimination's updates of them are exact no-ops: the factors and
//! the solutions are the same numbers (tested against diffsol's).
//!
//! By callgrind, for the prescribed pump: a factorization 17,500 → 8,500
//! instructions, a solve 2,800 → 1,600. The free coordinates' matrix (26 states, 250 nonzeros, its pivots
//! moving between nearly equal rows, so that one factorization in five records
//! afresh) costs what the dense one does.

use diffsol::{LaError, NalgebraContext, NalgebraMat, NalgebraVec};
use diffsol_la::{LinearOp, LinearSolver};

/// Entry `(r, c)` of an `n × n` matrix stored column by column, as nalgebra
/// stores diffsol's.
fn at(n: usize, r: usize, c: usize) -> usize {
    c * n + r
}

/// One column's step of the recorded elimination.
#[derive(Debug, Default)]
struct Step {
    /// The pivot row, before the swap (the column's own row if no swap).
    pivot: usize,
    /// The rows from the column's own down whose entry can be nonzero: where the
    /// pivot is sought.
    candidates: Vec<usize>,
    /// The rows below the pivot whose entry can be nonzero, after the swap.
    targets: Vec<usize>,
    /// The pivot row's columns after this one that can be nonzero.
    cols: Vec<usize>,
}

/// The solver's state: the matrix diffsol fills, the working copy factored in
/// place, and the record.
#[derive(Default)]
pub struct SparseLu {
    /// The matrix diffsol fills at each linearisation, dense.
    a: Option<NalgebraMat<f64>>,
    n: usize,
    /// The working copy, column by column ([`at`]), factored in place: `L` below
    /// the diagonal (the multipliers; its diagonal is one), `U` on and above it.
    lu: Vec<f64>,
    /// The entries the recorded matrices had nonzero, column by column.
    pattern: Vec<bool>,
    /// Scratch of a record: the pattern with the elimination's fill.
    fill: Vec<bool>,
    /// Whether there is a record to replay (and factors to solve with).
    recorded: bool,
    /// The recorded elimination, a step per column.
    steps: Vec<Step>,
    /// The row swaps the record takes, `(i, p)` at step `i`, in order.
    swaps: Vec<(usize, usize)>,
    /// `L`'s columns below the diagonal, `U`'s above it, as a solve reads them.
    lower: Columns,
    upper: Columns,
    /// `U`'s diagonal.
    diagonal: Vec<f64>,
    /// How many times it has recorded: the first factorization and each that
    /// could not replay.
    records: usize,
    /// Whether the last factorization found a column without a pivot.
    singular: bool,
}

/// A triangle's entries that can be nonzero, column by column: each with its column
/// and its row, and its value as the last factorization left it (gathered once per
/// factorization, for every solve to read in order, one flat list).
#[derive(Default)]
struct Columns {
    /// `(column, row)`.
    at: Vec<(usize, usize)>,
    /// `(column, row, value)`, in the order of `at`.
    entries: Vec<(usize, usize, f64)>,
}

impl Columns {
    /// The entries of `pattern` (`n × n`, column by column) in the rows `rows(j)` of each
    /// column `j`, the columns in the order of `columns`.
    fn fill(
        &mut self,
        n: usize,
        pattern: &[bool],
        columns: impl Iterator<Item = usize>,
        rows: impl Fn(usize) -> std::ops::Range<usize>,
    ) {
        self.at.clear();
        for j in columns {
            self.at
                .extend(rows(j).filter(|&r| pattern[at(n, r, j)]).map(|r| (j, r)));
        }
    }

    fn gather(&mut self, n: usize, lu: &[f64]) {
        self.entries.clear();
        self.entries
            .extend(self.at.iter().map(|&(j, r)| (j, r, lu[at(n, r, j)])));
    }
}

fn failed(what: &str) -> LaError {
    LaError::Other(format!("sparse LU: {what}"))
}

impl SparseLu {
    /// Copies the matrix into the working copy; whether every nonzero is in the
    /// recorded pattern.
    fn load(&mut self) -> bool {
        use diffsol::MatrixCommon;
        let a = self.a.as_ref().expect("set_sparsity comes first");
        // nalgebra's storage, column by column, as the working copy keeps it: one
        // batch of `n` columns.
        let data = a.inner().as_slice();
        assert_eq!(data.len(), self.lu.len(), "one batch");
        self.lu.copy_from_slice(data);
        data.iter().zip(&self.pattern).all(|(&v, &p)| v == 0.0 || p)
    }

    /// Records the elimination of the working copy while factoring it: at each
    /// column the first row of the largest magnitude is the pivot, as diffsol's
    /// dense LU takes it, and the pattern grows by the fill. A column with no
    /// pivot is left as it is, and a solve then fails.
    fn record(&mut self) {
        self.records += 1;
        let n = self.n;
        for (k, &v) in self.lu.iter().enumerate() {
            self.pattern[k] |= v != 0.0;
        }
        // Each record reuses the last one's storage: a pivot that moves between
        // two nearly equal rows records afresh at every other factorization.
        self.fill.clear();
        self.fill.extend_from_slice(&self.pattern);
        let (a, pattern, steps) = (&mut self.lu, &mut self.fill, &mut self.steps);
        steps.resize_with(n, Step::default);
        self.singular = false;
        for (i, step) in steps.iter_mut().enumerate() {
            step.candidates.clear();
            step.candidates
                .extend((i..n).filter(|&r| pattern[at(n, r, i)]));
            step.targets.clear();
            step.cols.clear();
            step.pivot = pivot(a, n, i, &step.candidates);
            let diag = a[at(n, step.pivot, i)];
            if diag == 0.0 {
                self.singular = true;
                continue;
            }
            swap_rows(a, n, i, step.pivot);
            swap_rows(pattern, n, i, step.pivot);
            step.targets
                .extend((i + 1..n).filter(|&r| pattern[at(n, r, i)]));
            step.cols
                .extend((i + 1..n).filter(|&k| pattern[at(n, i, k)]));
            for &r in &step.targets {
                for &k in &step.cols {
                    pattern[at(n, r, k)] = true;
                }
            }
            eliminate(a, n, i, diag, step);
        }
        self.swaps.clear();
        self.swaps.extend(
            (steps.iter().enumerate())
                .filter(|&(i, s)| s.pivot != i)
                .map(|(i, s)| (i, s.pivot)),
        );
        // In the order the solve reads them: `L` forward, `U` backward.
        self.lower.fill(n, pattern, 0..n, |j| j + 1..n);
        self.upper.fill(n, pattern, (0..n).rev(), |j| 0..j);
        self.gather();
    }

    /// The factors' entries, as the solves read them.
    fn gather(&mut self) {
        let n = self.n;
        self.lower.gather(n, &self.lu);
        self.upper.gather(n, &self.lu);
        self.diagonal.clear();
        self.diagonal.extend((0..n).map(|j| self.lu[at(n, j, j)]));
    }

    /// Replays the record on the working copy; `false`, with the copy part way
    /// through, where a column's pivot is not the recorded one.
    fn replay(&mut self) -> bool {
        let n = self.n;
        let a = &mut self.lu;
        self.singular = false;
        for (i, step) in self.steps.iter().enumerate() {
            let pivot = pivot(a, n, i, &step.candidates);
            let diag = a[at(n, pivot, i)];
            if diag == 0.0 {
                // The record found a pivot here; a column now without one is
                // singular, whatever the record says of the others.
                self.singular = true;
                return true;
            }
            if pivot != step.pivot {
                return false;
            }
            swap_rows(a, n, i, pivot);
            eliminate(a, n, i, diag, step);
        }
        self.gather();
        true
    }
}

/// Column `i`'s pivot row among `candidates` (ascending, from row `i`): the first of
/// the largest magnitude, as diffsol's dense LU takes it; row `i` if all are zero.
fn pivot(a: &[f64], n: usize, i: usize, candidates: &[usize]) -> usize {
    let (mut pivot, mut max) = (i, 0.0);
    for &r in candidates {
        let v = a[at(n, r, i)].abs();
        if v > max {
            (pivot, max) = (r, v);
        }
    }
    pivot
}

/// Swaps whole rows `i` and `p` of an `n × n` matrix stored by [`at`].
fn swap_rows<T>(a: &mut [T], n: usize, i: usize, p: usize) {
    if p != i {
        for k in 0..n {
            a.swap(at(n, i, k), at(n, p, k));
        }
    }
}

/// Step `i` of the elimination on the rows and columns it can change: each target
/// row's multiplier, then its update by the pivot row, as the dense LU computes
/// them (the multiplier by the pivot's reciprocal).
fn eliminate(a: &mut [f64], n: usize, i: usize, diag: f64, step: &Step) {
    let inv = 1.0 / diag;
    for &r in &step.targets {
        let l = a[at(n, r, i)] * inv;
        a[at(n, r, i)] = l;
        if l != 0.0 {
            for &k in &step.cols {
                a[at(n, r, k)] -= a[at(n, i, k)] * l;
            }
        }
    }
}

impl SparseLu {
    fn state<'b>(&self, b: &'b mut NalgebraVec<f64>) -> Result<&'b mut [f64], LaError> {
        if self.singular {
            return Err(failed("a singular matrix"));
        }
        if !self.recorded {
            return Err(failed("a solve before a linearisation"));
        }
        let b = b.batch_as_mut_slice(0);
        if b.len() != self.n {
            return Err(failed("a vector of another length than the matrix"));
        }
        Ok(b)
    }
}

impl LinearSolver<NalgebraMat<f64>> for SparseLu {
    fn set_sparsity<
        C: LinearOp<T = f64, V = NalgebraVec<f64>, M = NalgebraMat<f64>, C = NalgebraContext>,
    >(
        &mut self,
        op: &C,
    ) {
        use diffsol::Matrix;
        let n = op.nrows();
        assert_eq!(n, op.ncols(), "the Newton iteration's matrix is square");
        self.a = Some(NalgebraMat::new_from_sparsity(
            n,
            n,
            op.sparsity(),
            *op.context(),
        ));
        self.n = n;
        self.lu = vec![0.0; n * n];
        self.pattern = vec![false; n * n];
        self.recorded = false;
        self.singular = false;
    }

    fn set_linearisation<
        C: LinearOp<T = f64, V = NalgebraVec<f64>, M = NalgebraMat<f64>, C = NalgebraContext>,
    >(
        &mut self,
        op: &C,
    ) {
        op.matrix_inplace(self.a.as_mut().expect("set_sparsity comes first"));
        if self.load() && self.recorded {
            if self.replay() {
                return;
            }
            // The replay stopped part way: start again from the matrix.
            self.load();
        }
        self.record();
        // A column without a pivot left the record without its fill: the next
        // matrix records afresh.
        self.recorded = !self.singular;
    }

    fn solve_in_place(&self, b: &mut NalgebraVec<f64>) -> Result<(), LaError> {
        let b = self.state(b)?;
        for &(i, p) in &self.swaps {
            b.swap(i, p);
        }
        // L y = b by columns: b[i] is final once the columns before it are done.
        for &(i, r, l) in &self.lower.entries {
            b[r] -= b[i] * l;
        }
        // U x = y by columns from the last: each b[j] divided by its pivot before
        // the rows above take its part.
        let mut next = self.n;
        for &(j, r, u) in &self.upper.entries {
            while next > j {
                next -= 1;
                b[next] /= self.diagonal[next];
            }
            b[r] -= b[j] * u;
        }
        while next > 0 {
            next -= 1;
            b[next] /= self.diagonal[next];
        }
        Ok(())
    }

    fn solve_transpose_in_place(&self, b: &mut NalgebraVec<f64>) -> Result<(), LaError> {
        let b = self.state(b)?;
        let n = self.n;
        // Uᵀ z = b: z[j] = (b[j] − Σ u[r][j] z[r]) / u[j][j], from the first column.
        let mut upper = self.upper.entries.iter().rev().peekable();
        for j in 0..n {
            let mut s = 0.0;
            while let Some(&(_, r, u)) = upper.next_if(|e| e.0 == j) {
                s += u * b[r];
            }
            b[j] = (b[j] - s) / self.diagonal[j];
        }
        // Lᵀ w = z: w[i] = z[i] − Σ l[r][i] w[r], from the last column.
        let mut lower = self.lower.entries.iter().rev().peekable();
        for i in (0..n).rev() {
            let mut s = 0.0;
            while let Some(&(_, r, l)) = lower.next_if(|e| e.0 == i) {
                s += l * b[r];
            }
            b[i] -= s;
        }
        for &(i, p) in self.swaps.iter().rev() {
            b.swap(i, p);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use diffsol::{Matrix, NalgebraLU, Vector};

    /// A matrix as a linear operator, for both solvers to factor.
    struct Fixed(NalgebraMat<f64>, usize);

    impl LinearOp for Fixed {
        type T = f64;
        type V = NalgebraVec<f64>;
        type M = NalgebraMat<f64>;
        type C = NalgebraContext;
        fn nrows(&self) -> usize {
            self.1
        }
        fn ncols(&self) -> usize {
            self.1
        }
        fn context(&self) -> &NalgebraContext {
            self.0.context()
        }
        fn matrix_inplace(&self, y: &mut NalgebraMat<f64>) {
            for r in 0..self.nrows() {
                for c in 0..self.ncols() {
                    y[(r, c)] = self.0[(r, c)];
                }
            }
        }
        fn sparsity(&self) -> Option<<NalgebraMat<f64> as Matrix>::Sparsity> {
            None
        }
    }

    /// A small generator of the test's numbers, the same on every run.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn matrix(n: usize, entry: impl Fn(usize, usize) -> f64) -> Fixed {
        let mut m = NalgebraMat::zeros(n, n, NalgebraContext::default());
        for r in 0..n {
            for c in 0..n {
                m[(r, c)] = entry(r, c);
            }
        }
        Fixed(m, n)
    }

    /// A solver's solutions of `a x = b` and `aᵀ x = b`, or its error.
    type Solutions = Result<(Vec<f64>, Vec<f64>), String>;

    /// A solve in place, transposed or not.
    type Solve<'s> = &'s dyn Fn(&mut NalgebraVec<f64>, bool) -> Result<(), LaError>;

    /// Both solvers' solutions, `sparse` factoring `a` after whatever it factored
    /// before (a replay, where it can).
    fn both(sparse: &mut SparseLu, a: &Fixed, b: &[f64]) -> [Solutions; 2] {
        let ctx = NalgebraContext::default();
        let solve = |s: Solve| {
            let (mut x, mut y) = (
                NalgebraVec::from_vec(b.to_vec(), ctx),
                NalgebraVec::from_vec(b.to_vec(), ctx),
            );
            s(&mut x, false).map_err(|e| e.to_string())?;
            s(&mut y, true).map_err(|e| e.to_string())?;
            Ok((x.batch_as_slice(0).to_vec(), y.batch_as_slice(0).to_vec()))
        };
        if sparse.a.is_none() {
            sparse.set_sparsity(a);
        }
        sparse.set_linearisation(a);
        let mut dense = NalgebraLU::<f64>::default();
        dense.set_sparsity(a);
        dense.set_linearisation(a);
        let sparse = &*sparse;
        [
            solve(&|v, t| {
                if t {
                    sparse.solve_transpose_in_place(v)
                } else {
                    sparse.solve_in_place(v)
                }
            }),
            solve(&|v, t| {
                if t {
                    dense.solve_transpose_in_place(v)
                } else {
                    dense.solve_in_place(v)
                }
            }),
        ]
    }

    /// The forward solves the same numbers, the transpose's within round-off (it
    /// sums in another order).
    fn agree(sparse: &[Solutions; 2], within: f64) {
        let (s, d) = (sparse[0].as_ref().unwrap(), sparse[1].as_ref().unwrap());
        assert_eq!(s.0, d.0);
        for (s, d) in s.1.iter().zip(&d.1) {
            assert!(
                (s - d).abs() <= within * d.abs().max(1.0),
                "{s} against {d}"
            );
        }
    }

    /// The hydraulics' shape: nine members of two states each, coupled to two
    /// global states and not to each other, as `I − hγJ`; one solver for all the
    /// matrices, which replays its record on each, with an entry of the first
    /// pattern at zero in some (the record keeps it) and, once, a new coupling
    /// between two members (outside the record: it records afresh).
    #[test]
    fn a_bordered_block_diagonal_matrix_solves_as_the_dense_lu_does() {
        let mut rng = Lcg(7);
        let mut sparse = SparseLu::default();
        let mut grown = 0;
        for k in 0..50 {
            let n = 20;
            let values: Vec<f64> = (0..n * n).map(|_| rng.next()).collect();
            let a = matrix(n, |r, c| {
                let coupled = r / 2 == c / 2 || r >= 18 || c >= 18;
                let closed = k % 3 == 1 && (r, c) == (4, 5);
                let new = k == 30 && (r, c) == (3, 8);
                let j = if (coupled && !closed) || new {
                    values[r * n + c]
                } else {
                    0.0
                };
                f64::from(u8::from(r == c)) - 0.3 * j
            });
            let before = sparse.pattern.iter().filter(|&&p| p).count();
            let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            agree(&both(&mut sparse, &a, &b), 1e-12);
            grown += usize::from(sparse.pattern.iter().filter(|&&p| p).count() != before);
        }
        // The first matrix's pattern, then the new coupling's; every other matrix
        // replayed (its pivots the diagonal's).
        assert_eq!((grown, sparse.records), (2, 2));
    }

    /// Dense matrices with no structure, whose pivots swap rows, one solver for all:
    /// a pivot that is not the recorded one records afresh.
    #[test]
    fn a_dense_matrix_pivots_as_the_dense_lu_does() {
        let mut rng = Lcg(11);
        let mut sparse = SparseLu::default();
        let mut swapped = 0;
        for _ in 0..50 {
            let n = 7;
            let values: Vec<f64> = (0..n * n).map(|_| rng.next()).collect();
            let a = matrix(n, |r, c| values[r * n + c]);
            let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            agree(&both(&mut sparse, &a, &b), 1e-10);
            swapped += sparse
                .steps
                .iter()
                .enumerate()
                .filter(|(i, s)| s.pivot != *i)
                .count();
        }
        assert!(swapped > 50, "{swapped} row swaps in 50 matrices");
    }

    /// A zero column has no pivot: both solvers fail to solve, recording or
    /// replaying; and a solve before any matrix, or of a vector of another length,
    /// is an error.
    #[test]
    fn a_singular_matrix_fails_to_solve() {
        let regular = matrix(3, |r, c| (r * r + 2 * c + 1 + usize::from(r == c)) as f64);
        let singular = matrix(3, |r, c| if c == 1 { 0.0 } else { (r + 2 * c + 1) as f64 });
        let mut sparse = SparseLu::default();
        let mut v = NalgebraVec::from_vec(vec![1.0], NalgebraContext::default());
        assert!(
            sparse.solve_in_place(&mut v).is_err(),
            "a solve before a matrix"
        );
        for a in [&singular, &regular, &singular] {
            let [s, d] = both(&mut sparse, a, &[1.0, 2.0, 3.0]);
            assert_eq!(s.is_err(), d.is_err(), "{s:?} {d:?}");
        }
        assert!(both(&mut sparse, &singular, &[1.0, 2.0, 3.0])[0].is_err());
        assert!(
            sparse.solve_in_place(&mut v).is_err(),
            "a vector of another length"
        );
    }
}
