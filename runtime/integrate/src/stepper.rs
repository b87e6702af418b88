//! Each diffsol method as a [`Stepper`], instantiated once for a `&dyn Ode`.

use crate::sparse_lu::SparseLu;
use crate::{Error, Method, Ode, Settings, Statistics, Stepped, Stepper};
use diffsol::{
    NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverConfig, OdeSolverMethod,
    OdeSolverStopReason, VectorCommon,
};

/// The most Newton iterations a BDF step's solve may take (diffsol's default is 10).
/// diffsol gives a solve up at that many, or sooner where its rate of convergence
/// says it will not converge within them; it then solves the step again with a fresh
/// Newton matrix (with the Jacobian evaluated again, where the step is within a fifth
/// of the one the Jacobian was evaluated at), and cuts the step only at a second
/// failure. At the ports' transitions a solve with a Jacobian some steps old converges
/// slowly: at 1500 rpm and 30°, over 0.1 s, a seventh of the solves took 4 to 9
/// iterations, a third of all the iterations, where one with a fresh Jacobian takes
/// two. Measured, the lean 1 s case: 176,181 → 149,571 right-hand sides, 3,211 → 4,026
/// Jacobians, 59,480 → 60,135 steps (the step-size controller's safety factor falls
/// with the limit, 0.859 → 0.836 at two iterations); the braking event's first 0.1 s
/// 7 % fewer instructions. A limit of 5 did about as well, 4 worse (each failure costs
/// its iterations and a Jacobian). ESDIRK34 and TR-BDF2 keep the default: not measured.
const BDF_NEWTON_ITERATIONS: usize = 6;

/// A diffsol solver, whichever the method, of equations `Eqn` that live for `'a`.
struct Solver<'a, Eqn, S>(S, std::marker::PhantomData<&'a Eqn>);

impl<'a, Eqn, S> Stepper for Solver<'a, Eqn, S>
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    fn step(&mut self) -> Result<Stepped, Error> {
        let reason = self.0.step()?;
        Ok(Stepped {
            t: self.0.state().t,
            at_stop: matches!(reason, OdeSolverStopReason::TstopReached),
        })
    }

    fn state(&self) -> (f64, &[f64]) {
        let s = self.0.state();
        (s.t, s.y.inner().as_slice())
    }

    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), Error> {
        out.copy_from_slice(self.0.interpolate(t)?.inner().as_slice());
        Ok(())
    }

    fn set_stop_time(&mut self, t: f64) -> Result<(), Error> {
        Ok(self.0.set_stop_time(t)?)
    }

    fn statistics(&self) -> Statistics {
        let s = self.0.get_statistics();
        Statistics {
            steps: s.number_of_steps,
            error_test_failures: s.number_of_error_test_failures,
            nonlinear_iterations: s.number_of_nonlinear_solver_iterations,
        }
    }
}

/// Starts `settings.method` on `ode` from `x0` at t = 0 and hands it to `drive`,
/// which steps it as far as it likes; returns what `drive` returns.
///
/// # Errors
/// The problem cannot be set up (tolerances that do not fit, a failed first step
/// size estimate).
pub fn with_stepper<R>(
    ode: &dyn Ode,
    x0: &[f64],
    settings: &Settings,
    drive: impl FnOnce(&mut dyn Stepper) -> R,
) -> Result<R, Error> {
    let mut drive = Some(drive);
    let mut out = None;
    run(ode, x0, settings, &mut |s| {
        if let Some(d) = drive.take() {
            out = Some(d(s));
        }
    })?;
    Ok(out.expect("run calls its closure once, or fails"))
}

/// [`with_stepper`] without its type parameters, so that it is compiled here once.
fn run(
    ode: &dyn Ode,
    x0: &[f64],
    settings: &Settings,
    drive: &mut dyn FnMut(&mut dyn Stepper),
) -> Result<(), Error> {
    let n = ode.len();
    if settings.atol.len() != n || x0.len() != n {
        return Err(Error::Tolerances {
            len: settings.atol.len(),
            states: n,
        });
    }
    let init = x0.to_vec();
    let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(settings.rtol)
        .atol(settings.atol.clone())
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| ode.rhs(t, x, y),
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                ode.jacobian_times(t, x, v, y)
            },
        )
        .init(
            move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&init),
            n,
        )
        .build()?;
    macro_rules! start {
        ($solver:expr) => {{
            let mut solver = $solver?;
            *solver.config_mut().as_base_mut().maximum_number_timesteps = settings.max_steps;
            drive(&mut Solver(solver, std::marker::PhantomData));
        }};
    }
    match settings.method {
        Method::Bdf => {
            problem.ode_options.max_nonlinear_solver_iterations = BDF_NEWTON_ITERATIONS;
            start!(problem.bdf::<SparseLu>())
        }
        Method::Esdirk34 => start!(problem.esdirk34::<SparseLu>()),
        Method::TrBdf2 => start!(problem.tr_bdf2::<SparseLu>()),
        Method::Tsit45 => start!(problem.tsit45()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = −k x, the stiff test equation with its closed form.
    struct Decay(f64);

    impl Ode for Decay {
        fn len(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -self.0 * x[0];
        }
        fn jacobian_times(&self, _t: f64, _x: &[f64], v: &[f64], out: &mut [f64]) {
            out[0] = -self.0 * v[0];
        }
    }

    #[test]
    fn every_method_follows_the_closed_form() {
        for method in [
            Method::Bdf,
            Method::Esdirk34,
            Method::TrBdf2,
            Method::Tsit45,
        ] {
            let settings = Settings {
                method,
                rtol: 1e-8,
                atol: vec![1e-12],
                max_steps: 100_000,
            };
            let worst = with_stepper(&Decay(3.0), &[1.0], &settings, |s| {
                s.set_stop_time(1.0).unwrap();
                let (mut worst, mut before): (f64, f64) = (0.0, 0.0);
                let mut y = [0.0];
                loop {
                    let stepped = s.step().unwrap();
                    let (t, x) = s.state();
                    assert_eq!(t, stepped.t);
                    worst = worst.max((x[0] - (-3.0 * t).exp()).abs());
                    let mid = 0.5 * (before + t);
                    s.interpolate(mid, &mut y).unwrap();
                    worst = worst.max((y[0] - (-3.0 * mid).exp()).abs());
                    before = t;
                    if stepped.at_stop {
                        assert_eq!(t, 1.0);
                        break;
                    }
                }
                assert!(s.statistics().steps > 0);
                worst
            })
            .unwrap();
            assert!(worst < 1e-6, "{}: {worst:e}", method.name());
        }
    }

    #[test]
    fn tolerances_that_do_not_fit_are_refused() {
        let settings = Settings {
            method: Method::Bdf,
            rtol: 1e-6,
            atol: vec![1e-9, 1e-9],
            max_steps: 10,
        };
        let e = with_stepper(&Decay(1.0), &[1.0], &settings, |_| ()).unwrap_err();
        assert!(matches!(e, Error::Tolerances { len: 2, states: 1 }), "{e}");
    }
}
