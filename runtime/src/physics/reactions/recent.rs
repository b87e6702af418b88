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
/// them 3, −3 and 1 (7); two ahead, 6, −8 and 3 (17), the last start drawn.
const MOST_WEIGHT: f64 = 17.0;

/// The converged reactions of the last evaluations at `POINTS` (three) distinct times,
/// newest first, and the start drawn through them.
#[derive(Default)]
pub struct Recent {
    points: Vec<(f64, Solved)>,
    /// The last start drawn, refilled in place.
    drawn: Solved,
}

impl Recent {
    /// The newest solution.
    pub fn last(&self) -> Option<&Solved> {
        self.points.first().map(|(_, s)| s)
    }

    /// Keeps `solved`, converged at `t`, as the newest, in place of any kept at the
    /// same time: a Newton iterate's, or the last step's again after a rejected one
    /// (which a start through both would divide by zero at). Times may come in any
    /// order (a rejected step's retries come before it). A system integrated again
    /// from its start wants its solutions cleared first ([`Recent::clear`]): the
    /// weights' bound turns away only starts far from every kept time, and the first
    /// ones of the new run would lead on from the last one's end.
    pub fn keep(&mut self, t: f64, solved: Solved) {
        self.points.retain(|&(tk, _)| tk != t);
        self.points.truncate(POINTS - 1);
        self.points.insert(0, (t, solved));
    }

    /// Forgets every solution.
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// The start of the friction's fixed point at `t`: the polynomial in time through
    /// the kept solutions, or the newest solution where none is drawn (at the newest
    /// time itself, with fewer than two solutions, solutions of different shapes, or
    /// weights beyond `MOST_WEIGHT`, 17). The reactions vary smoothly with the state
    /// along a step, so that the polynomial is nearer their fixed point than the newest
    /// solution; it is only a start, and the iterates converge from it as from any
    /// other. At the newest time (a step's later Newton iterates) the newest solution,
    /// at the iterate before, was the nearer: the braking event's first 0.3 s took
    /// 87,337 reaction solves from the parabola through the three times before, 84,972
    /// from it.
    pub fn start(&mut self, t: f64) -> Option<&Solved> {
        if self.draw(t) {
            Some(&self.drawn)
        } else {
            self.last()
        }
    }

    /// Draws the polynomial through the kept solutions at `t` into `drawn`, where
    /// [`Recent::start`] draws one.
    fn draw(&mut self, t: f64) -> bool {
        let Recent { points, drawn } = self;
        if points.len() < 2 || points[0].0 == t {
            return false;
        }
        let mut weights = [0.0; POINTS];
        for (k, (tk, _)) in points.iter().enumerate() {
            weights[k] = points
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, (tj, _))| (t - tj) / (tk - tj))
                .product();
        }
        // NaN, from times that coincide, is beyond the bound too (a weight not
        // drawn stays zero).
        let bounded = weights.iter().map(|w| w.abs()).sum::<f64>() <= MOST_WEIGHT;
        let newest = &points[0].1;
        if !bounded || !points.iter().all(|(_, s)| same_shape(s, newest)) {
            return false;
        }
        // With two solutions, the third term is the newest's at a weight of zero: one
        // pass over the components either way.
        let third = points.get(2).unwrap_or(&points[0]);
        let solutions = [&points[0].1, &points[1].1, &third.1];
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
        drawn
            .family
            .resize_with(newest.family.len(), Default::default);
        for (m, (o, (family, index, _))) in drawn.family.iter_mut().zip(&newest.family).enumerate()
        {
            (o.0, o.1) = (*family, *index);
            combine(&mut o.2, &|s: &Solved| &s.family[m].2);
        }
        combine(&mut drawn.global, &|s: &Solved| &s.global);
        // What a start's iterate reads is its slices' friction and moving constraints'
        // components (the generalized forces' slots); a solve sets the sums afresh and
        // counts its own solves, so these are the newest's, for a whole solution.
        drawn.sums.clone_from(&newest.sums);
        drawn.iterations = newest.iterations;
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

    /// A solution whose every component is `f` of `t`: two members' slices, whose
    /// components differ, and the global one.
    fn at(t: f64, f: impl Fn(f64, usize) -> f64) -> Solved {
        Solved {
            family: vec![
                (0, 1, (0..3).map(|k| f(t, k)).collect()),
                (0, 2, (3..5).map(|k| f(t, k)).collect()),
            ],
            global: (5..7).map(|k| f(t, k)).collect(),
            sums: vec![f(t, 7)],
            iterations: 2,
        }
    }

    /// The components a start is drawn for, in order: the members' slices, then the
    /// global one.
    fn components(s: &Solved) -> Vec<f64> {
        let mut all: Vec<f64> = s.family.iter().flat_map(|m| m.2.clone()).collect();
        all.extend(&s.global);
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
        let start = recent.start(1.1).expect("a start").clone();
        for (got, k) in components(&start).into_iter().zip(0..) {
            let want = f(1.1, k);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{got} against {want}"
            );
        }
        let members: Vec<(usize, usize)> = start.family.iter().map(|m| (m.0, m.1)).collect();
        assert_eq!(members, [(0, 1), (0, 2)]);
        // The sums and the count are the newest's, which a solve sets afresh.
        assert_eq!((start.sums.clone(), start.iterations), (vec![f(0.7, 7)], 2));
        // A rejected step's shorter retry lies between the kept times.
        let start = recent.start(0.5).expect("a start");
        assert!((components(start)[3] - f(0.5, 3)).abs() <= 1e-12);
    }

    #[test]
    fn two_solutions_give_the_line_through_them() {
        let mut recent = Recent::default();
        recent.keep(1.0, at(1.0, |t, k| t * k as f64));
        recent.keep(2.0, at(2.0, |t, k| t * k as f64));
        let start = recent.start(2.5).expect("a start");
        assert_eq!(components(start), [0.0, 2.5, 5.0, 7.5, 10.0, 12.5, 15.0]);
    }

    /// Where no start is drawn, the start is the newest solution.
    #[test]
    fn no_start_is_drawn_where_it_would_amplify_or_cannot_be() {
        let constant = |v: f64| move |_: f64, _: usize| v;
        let mut recent = Recent::default();
        assert!(recent.start(1.0).is_none(), "no solution");
        recent.keep(0.0, at(0.0, constant(1.0)));
        assert_eq!(
            recent.start(1.0),
            Some(&at(0.0, constant(1.0))),
            "one solution"
        );
        recent.keep(1.0, at(1.0, constant(2.0)));
        recent.keep(2.0, at(2.0, constant(4.0)));
        let newest = at(2.0, constant(4.0));
        assert_eq!(recent.start(2.0), Some(&newest), "the newest time itself");
        // The parabola through (0, 1), (1, 2) and (2, 4) is 1 + t/2 + t²/2.
        let start = recent
            .start(4.0)
            .expect("two spacings ahead: weights of 17");
        assert!(components(start).iter().all(|&v| v == 11.0));
        assert_eq!(
            recent.start(4.5),
            Some(&newest),
            "beyond the weights' bound"
        );
        // Another member in the newest: a start of that shape cannot be drawn.
        let mut other = at(3.0, constant(8.0));
        other.family[1].1 = 3;
        recent.keep(3.0, other.clone());
        assert_eq!(recent.start(4.0), Some(&other), "solutions of other shapes");
        recent.clear();
        assert!(recent.last().is_none());
    }

    #[test]
    fn a_time_kept_again_replaces_its_solution() {
        let constant = |v: f64| move |_: f64, _: usize| v;
        let mut recent = Recent::default();
        // A step to 1 rejected, the retry at 0.5, then a step that lands on 1 again:
        // 1 is kept once, with its newest solution.
        for (t, v) in [(0.0, 0.0), (1.0, 5.0), (0.5, 1.0), (1.0, 2.0)] {
            recent.keep(t, at(t, constant(v)));
        }
        let times: Vec<f64> = recent.points.iter().map(|p| p.0).collect();
        assert_eq!(times, [1.0, 0.5, 0.0]);
        // Through (0, 0), (0.5, 1) and (1, 2): the line 2t.
        let start = recent.start(1.5).expect("a start");
        assert!(components(start).iter().all(|&v| (v - 3.0).abs() <= 1e-12));
        // Retries that shrink below every kept time keep drawing through them.
        recent.keep(0.75, at(0.75, constant(1.5)));
        recent.keep(0.6, at(0.6, constant(1.2)));
        let start = recent.start(0.55).expect("a start");
        assert!(components(start).iter().all(|&v| (v - 1.1).abs() <= 1e-12));
    }
}
