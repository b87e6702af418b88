//! The reactions that the last few evaluations of the accelerations converged to, one
//! per time, and a start for the next evaluation's friction drawn through them.

use super::Solved;

/// How many times the start is drawn through: a parabola. Over the braking event's
/// first 0.1 s an evaluation at a new time (the first Newton iterate of a step)
/// started from the last evaluation's reactions took three reaction solves in 94 %
/// of cases; from the line through the last two times 51 %, from the parabola
/// through three 28 %, from the cubic through four 22 % with more right-hand sides,
/// and a few of its starts, past a port's kink, took six or seven solves.
const POINTS: usize = 3;

/// The most the start's weights may add up to in magnitude (`Σ|wₖ|`, 1 for the last
/// solution itself): beyond it, a step that is long against the spacing of the last
/// times (or times nearly equal) would amplify their differences, and the start is
/// the last solution. A parabola through equal spacings, one spacing ahead, weighs
/// them 3, −3 and 1 (7); two ahead, 6, −8 and 3 (17).
const MOST_WEIGHT: f64 = 17.0;

/// The converged reactions of the last evaluations at `POINTS` (three) distinct times,
/// newest first.
#[derive(Default)]
pub struct Recent {
    points: Vec<(f64, Solved)>,
}

impl Recent {
    /// The newest solution.
    pub fn last(&self) -> Option<&Solved> {
        self.points.first().map(|(_, s)| s)
    }

    /// Keeps `solved`, converged at `t`: in place of the newest where that is at
    /// the same time (a Newton iterate's), else as the newest.
    pub fn keep(&mut self, t: f64, solved: Solved) {
        match self.points.first_mut() {
            Some((newest, s)) if *newest == t => *s = solved,
            _ => {
                self.points.truncate(POINTS - 1);
                self.points.insert(0, (t, solved));
            }
        }
    }

    /// Forgets every solution.
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// A start for the friction's fixed point at `t`: the polynomial in time through
    /// the kept solutions, component by component, written into `out`; `false`
    /// (with `out` as it was) where there is no such start: at the newest time itself,
    /// with fewer than two solutions, solutions of different shapes, or weights
    /// beyond `MOST_WEIGHT` (17). The reactions vary smoothly with the state along a
    /// step, so that the start is nearer their fixed point than the newest solution;
    /// it is only a start, and the iterates converge from it as from any other.
    pub fn start_into(&self, t: f64, out: &mut Solved) -> bool {
        let n = self.points.len();
        if n < 2 || self.points[0].0 == t {
            return false;
        }
        let mut weights = [0.0; POINTS];
        for (k, (tk, _)) in self.points.iter().enumerate() {
            weights[k] = self
                .points
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, (tj, _))| (t - tj) / (tk - tj))
                .product();
        }
        // NaN, from times that coincide, is beyond the bound too (a weight not
        // drawn stays zero).
        let bounded = weights.iter().map(|w| w.abs()).sum::<f64>() <= MOST_WEIGHT;
        let newest = &self.points[0].1;
        if !bounded || !self.points.iter().all(|(_, s)| same_shape(s, newest)) {
            return false;
        }
        // With two solutions, the third term is the newest's at a weight of zero: one
        // pass over the components either way.
        let third = self.points.get(2).unwrap_or(&self.points[0]);
        let solutions = [&self.points[0].1, &self.points[1].1, &third.1];
        let [w0, w1, w2] = weights;
        let combine = |out: &mut Vec<f64>, slice: &dyn Fn(&Solved) -> &[f64]| {
            let [a, b, c] = solutions.map(slice);
            out.clear();
            out.extend(
                a.iter()
                    .zip(b)
                    .zip(c)
                    .map(|((a, b), c)| w0 * a + w1 * b + w2 * c),
            );
        };
        out.family
            .resize_with(newest.family.len(), Default::default);
        for (m, (o, (family, index, _))) in out.family.iter_mut().zip(&newest.family).enumerate() {
            (o.0, o.1) = (*family, *index);
            combine(&mut o.2, &|s: &Solved| &s.family[m].2);
        }
        combine(&mut out.global, &|s: &Solved| &s.global);
        combine(&mut out.sums, &|s: &Solved| &s.sums);
        out.iterations = newest.iterations;
        true
    }
}

/// Whether two solutions hold the same members and components.
fn same_shape(a: &Solved, b: &Solved) -> bool {
    a.global.len() == b.global.len()
        && a.sums.len() == b.sums.len()
        && a.family.len() == b.family.len()
        && a.family
            .iter()
            .zip(&b.family)
            .all(|(x, y)| x.0 == y.0 && x.1 == y.1 && x.2.len() == y.2.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A solution whose every component is `f` of `t`, with a member's slice and
    /// the global one.
    fn at(t: f64, f: impl Fn(f64, usize) -> f64) -> Solved {
        Solved {
            family: vec![(0, 1, (0..3).map(|k| f(t, k)).collect())],
            global: (3..5).map(|k| f(t, k)).collect(),
            sums: vec![f(t, 5)],
            iterations: 2,
        }
    }

    fn components(s: &Solved) -> Vec<f64> {
        let mut all = s.family[0].2.clone();
        all.extend(&s.global);
        all.extend(&s.sums);
        all
    }

    #[test]
    fn a_parabola_in_time_is_extrapolated_exactly() {
        let f = |t: f64, k: usize| 1.0 + k as f64 - 3.0 * t + (k as f64 + 0.5) * t * t;
        let mut recent = Recent::default();
        // Unequal spacings, and a Newton iterate that replaces the newest.
        for t in [0.0, 0.3, 0.7, 0.7] {
            recent.keep(t, at(t, f));
        }
        let mut out = Solved::default();
        assert!(recent.start_into(1.1, &mut out));
        for (got, k) in components(&out).into_iter().zip(0..) {
            let want = f(1.1, k);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{got} against {want}"
            );
        }
        assert_eq!(
            (out.family[0].0, out.family[0].1, out.iterations),
            (0, 1, 2)
        );
        // A rejected step's shorter retry lies between the kept times.
        assert!(recent.start_into(0.5, &mut out));
        assert!((components(&out)[0] - f(0.5, 0)).abs() <= 1e-12);
    }

    #[test]
    fn two_solutions_give_the_line_through_them() {
        let mut recent = Recent::default();
        recent.keep(1.0, at(1.0, |t, k| t * k as f64));
        recent.keep(2.0, at(2.0, |t, k| t * k as f64));
        let mut out = Solved::default();
        assert!(recent.start_into(2.5, &mut out));
        assert_eq!(components(&out), [0.0, 2.5, 5.0, 7.5, 10.0, 12.5]);
    }

    #[test]
    fn no_start_where_it_would_amplify_or_cannot_be_drawn() {
        let mut recent = Recent::default();
        let mut out = Solved::default();
        recent.keep(0.0, at(0.0, |_, _| 1.0));
        assert!(!recent.start_into(1.0, &mut out), "one solution");
        recent.keep(1.0, at(1.0, |_, _| 2.0));
        recent.keep(2.0, at(2.0, |_, _| 4.0));
        assert!(!recent.start_into(2.0, &mut out), "the newest time itself");
        assert!(recent.start_into(4.0, &mut out), "two spacings ahead: 17");
        assert!(
            !recent.start_into(4.5, &mut out),
            "beyond the weights' bound"
        );
        assert!(
            out.family[0].2.iter().all(|&v| v == 11.0),
            "out is left as it was"
        );
        recent.keep(3.0, Solved::default());
        assert!(
            !recent.start_into(4.0, &mut out),
            "solutions of other shapes"
        );
        recent.clear();
        assert!(recent.last().is_none());
    }
}
