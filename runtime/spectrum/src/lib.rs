//! Amplitude spectra and shaft-order harmonics of sampled channels.
//!
//! Amplitudes are calibrated: a sine of amplitude A shows as A at its bin, for every
//! window (the window's coherent gain is divided out), and bin 0 is the mean, the
//! seed's "harmonic at 0 Hz". Harmonics are taken over whole revolutions, so that
//! shaft order k falls on bin k·revolutions exactly: in the time domain when the
//! samples are uniform in shaft angle (constant speed, a whole number of samples per
//! revolution), and otherwise after resampling at uniform shaft angle (order
//! tracking) with 8-point Lagrange interpolation. [`refine`] fits a line that falls
//! between bins.

use realfft::{RealFftPlanner, RealToComplex};
use std::cell::RefCell;
use std::sync::Arc;

thread_local! {
    /// Each thread's planner, which keeps its plans by length: a plan computes its
    /// twiddle factors (a sine and a cosine per point) and chooses its butterflies,
    /// which cost more than a transform of the run's length. Every column's
    /// spectrum, harmonics and spectrogram segment of one length takes the same
    /// plan, so the same bits.
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
}

/// The forward real transform of length `n`, planned once per thread.
fn plan(n: usize) -> Arc<dyn RealToComplex<f64>> {
    PLANNER.with(|planner| planner.borrow_mut().plan_fft_forward(n))
}

/// A spectral window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Window {
    /// No window: exact for lines on bins, which whole revolutions give.
    Rectangular,
    /// Hann (raised cosine): less leakage than none, over a wider main lobe.
    Hann,
    /// Flat top (HFT-like five-term): amplitude within 0.01 dB between bins.
    #[cfg_attr(feature = "clap", value(name = "flattop"))]
    FlatTop,
}

impl Window {
    /// The window's name, as `--window`, a scenario's `analysis.window` and
    /// `summary.json` write it.
    pub fn name(self) -> &'static str {
        match self {
            Window::Rectangular => "rectangular",
            Window::Hann => "hann",
            Window::FlatTop => "flattop",
        }
    }

    /// The periodic window of length `n` (the length of the transform).
    pub fn weights(self, n: usize) -> Vec<f64> {
        let x = |k: usize| std::f64::consts::TAU * k as f64 / n as f64;
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n).map(|k| 0.5 - 0.5 * x(k).cos()).collect(),
            Window::FlatTop => {
                let a = [
                    0.215_578_95,
                    0.416_631_58,
                    0.277_263_158,
                    0.083_578_947,
                    0.006_947_368,
                ];
                (0..n)
                    .map(|k| {
                        let t = x(k);
                        a[0] - a[1] * t.cos() + a[2] * (2.0 * t).cos() - a[3] * (3.0 * t).cos()
                            + a[4] * (4.0 * t).cos()
                    })
                    .collect()
            }
        }
    }
}

/// A one-sided amplitude spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Bin frequencies, in Hz (for an angle-domain spectrum: in shaft orders).
    pub frequency: Vec<f64>,
    /// Calibrated amplitude of each bin; bin 0 is the mean, with its sign.
    pub amplitude: Vec<f64>,
    /// Phase of each bin's cosine, in rad.
    pub phase: Vec<f64>,
}

/// A short-time spectrum: calibrated amplitude spectra of overlapping segments,
/// each segment's mean in bin 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrogram {
    /// The centre of each segment, s.
    pub time: Vec<f64>,
    /// Bin frequencies, Hz.
    pub frequency: Vec<f64>,
    /// `amplitude[segment][bin]`, calibrated as [`spectrum`]'s (bin 0 the mean).
    pub amplitude: Vec<Vec<f64>>,
}

/// The spectra of `x` (sampled every `dt`) over segments of `length` samples that
/// start every `hop` samples, each with `window`. No segment when `x` is shorter
/// than one.
pub fn spectrogram(x: &[f64], dt: f64, length: usize, hop: usize, window: Window) -> Spectrogram {
    let mut out = Spectrogram {
        time: Vec::new(),
        frequency: Vec::new(),
        amplitude: Vec::new(),
    };
    if length == 0 || hop == 0 || x.len() < length {
        return out;
    }
    let mut start = 0;
    while start + length <= x.len() {
        // The mean is taken out before the window, whose main lobe would spread it
        // over the lowest bins, and given back as bin 0.
        let segment = &x[start..start + length];
        let mean = segment.iter().sum::<f64>() / length as f64;
        let centred: Vec<f64> = segment.iter().map(|v| v - mean).collect();
        let mut s = spectrum(&centred, dt, window);
        s.amplitude[0] = mean;
        if out.frequency.is_empty() {
            out.frequency = s.frequency;
        }
        out.time
            .push((start as f64 + 0.5 * (length - 1) as f64) * dt);
        out.amplitude.push(s.amplitude);
        start += hop;
    }
    out
}

/// The amplitude spectrum of `x`, sampled every `dt`.
pub fn spectrum(x: &[f64], dt: f64, window: Window) -> Spectrum {
    let n = x.len();
    if n == 0 {
        return Spectrum {
            frequency: Vec::new(),
            amplitude: Vec::new(),
            phase: Vec::new(),
        };
    }
    let w = window.weights(n);
    let gain: f64 = w.iter().sum();
    let mut input: Vec<f64> = x.iter().zip(&w).map(|(a, b)| a * b).collect();
    let fft = plan(n);
    let mut out = fft.make_output_vec();
    fft.process(&mut input, &mut out)
        .expect("the buffers are the planner's own");
    let nyquist = n.is_multiple_of(2);
    let last = out.len() - 1;
    let amplitude = out
        .iter()
        .enumerate()
        .map(|(k, c)| match k {
            // The mean keeps its sign.
            0 => c.re / gain,
            k if nyquist && k == last => c.norm() / gain,
            _ => 2.0 * c.norm() / gain,
        })
        .collect();
    Spectrum {
        frequency: (0..out.len()).map(|k| k as f64 / (n as f64 * dt)).collect(),
        amplitude,
        // The mean's sign is in its amplitude.
        phase: out
            .iter()
            .enumerate()
            .map(|(k, c)| if k == 0 { 0.0 } else { c.arg() })
            .collect(),
    }
}

/// A line fitted to the samples: `mean + amplitude·cos(2π·frequency·t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Frequency, Hz.
    pub frequency: f64,
    /// Amplitude, in the samples' unit.
    pub amplitude: f64,
    /// Phase at the first sample, rad.
    pub phase: f64,
    /// The mean, in the samples' unit.
    pub mean: f64,
}

/// The line nearest `f0` (Hz), by Gauss-Newton on the samples from the spectrum's
/// estimate: exact for a pure sine between bins, where a window's peak is not.
pub fn refine(x: &[f64], dt: f64, f0: f64) -> Line {
    let n = x.len();
    let t = |k: usize| k as f64 * dt;
    // Linear least squares for mean, cos and sin at frequency f.
    let fit = |f: f64| -> ([f64; 3], f64) {
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        for (k, &v) in x.iter().enumerate() {
            let w = std::f64::consts::TAU * f * t(k);
            let row = [1.0, w.cos(), w.sin()];
            for i in 0..3 {
                b[i] += row[i] * v;
                for j in 0..3 {
                    a[i][j] += row[i] * row[j];
                }
            }
        }
        let c = solve3(a, b);
        let r: f64 = x
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let w = std::f64::consts::TAU * f * t(k);
                (v - c[0] - c[1] * w.cos() - c[2] * w.sin()).powi(2)
            })
            .sum();
        (c, r)
    };
    // Golden-section search of the residual over a bin either side, then the
    // coefficients at the best frequency.
    let width = 1.0 / (n as f64 * dt);
    let (mut lo, mut hi) = (f0 - width, f0 + width);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fa, mut fb) = (fit(a).1, fit(b).1);
    for _ in 0..200 {
        if hi - lo <= 1e-13 * f0.abs().max(width) {
            break;
        }
        if fa < fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = fit(a).1;
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = fit(b).1;
        }
    }
    let f = 0.5 * (lo + hi);
    let (c, _) = fit(f);
    Line {
        frequency: f,
        amplitude: c[1].hypot(c[2]),
        phase: (-c[2]).atan2(c[1]),
        mean: c[0],
    }
}

fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for c in 0..3 {
        let p = (c..3)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap_or(c);
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..3 {
            let l = a[r][c] / a[c][c];
            let pivot = a[c];
            for (v, p) in a[r].iter_mut().zip(pivot).skip(c) {
                *v -= l * p;
            }
            b[r] -= l * b[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        let s: f64 = (r + 1..3).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// One shaft-order line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonic {
    /// The shaft order: cycles per revolution.
    pub order: usize,
    /// Its frequency at the window's mean shaft speed.
    pub hz: f64,
    /// Calibrated amplitude, in the channel's unit; order 0 is the mean, with its sign.
    pub amplitude: f64,
    /// Phase of the order's cosine in shaft angle from the window's first sample, rad.
    pub phase: f64,
}

/// Where the harmonics are taken: the samples of whole revolutions.
#[derive(Clone, Debug, PartialEq)]
pub struct Revolutions {
    /// The first sample.
    pub start: usize,
    /// The number of samples (the last revolution's end, at `start + len`, is not
    /// included: it repeats the first angle).
    pub len: usize,
    /// The number of whole revolutions.
    pub turns: usize,
    /// Whether the samples are uniform in shaft angle, so that no resampling is
    /// needed.
    pub uniform: bool,
}

/// The most whole revolutions after the first `skip`, from the shaft angles `phi`
/// of the samples. `None` if fewer than one revolution remains.
pub fn revolutions(phi: &[f64], skip: usize) -> Option<Revolutions> {
    let (&first, &last) = (phi.first()?, phi.last()?);
    let tau = std::f64::consts::TAU;
    let from = first + skip as f64 * tau;
    let turns = ((last - from) / tau).floor();
    if turns < 1.0 {
        return None;
    }
    let start = phi.iter().position(|&p| p >= from - 1e-9)?;
    let end_angle = phi[start] + turns * tau;
    let end = phi.iter().position(|&p| p >= end_angle - 1e-9)?;
    // Uniform in angle: equal angle steps, and the window ends on a sample.
    let step = phi[start + 1] - phi[start];
    let uniform = phi[start..=end]
        .windows(2)
        .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-9 * step)
        && (phi[end] - end_angle).abs() <= 1e-9 * step;
    Some(Revolutions {
        start,
        len: end - start,
        turns: turns as usize,
        uniform,
    })
}

/// The harmonics of orders `0..=max_order` of `x` over `rev`, with `phi` the shaft
/// angle and `time` the sample times. Channels sampled at the same angles share an
/// [`AngleGrid`]: `AngleGrid::new(phi, rev.clone()).harmonics(time, x, …)` is this.
pub fn harmonics(
    time: &[f64],
    phi: &[f64],
    x: &[f64],
    rev: &Revolutions,
    max_order: usize,
    window: Window,
) -> Vec<Harmonic> {
    AngleGrid::new(phi, rev.clone()).harmonics(time, x, max_order, window)
}

/// Uniform shaft angle over some revolutions, for every channel sampled at the
/// angles `phi`: where the samples are not uniform in angle, each point's 8-point
/// Lagrange interpolation, its first sample and weights. The weights depend on the
/// angles alone, and a run's columns (some ninety, each resampled at some 27,000
/// points for the 5 s braking event) computed them again for every column, seven
/// divisions a weight. A grid holds 72 bytes a point, at most two points a sample: as
/// much as some eighteen channels' samples, for as long as the harmonics are taken.
#[derive(Clone, Debug)]
pub struct AngleGrid {
    rev: Revolutions,
    /// The samples each point interpolates: 8, fewer only for a run of fewer.
    width: usize,
    /// `None` when the samples are uniform in angle; else per point the first
    /// sample and the weights of `width` samples from it.
    points: Option<Vec<(usize, [f64; 8])>>,
}

impl AngleGrid {
    /// The grid over `rev` of samples at the shaft angles `phi`: the number of points
    /// a revolution is the power of two at or above the samples it has, so no
    /// content is lost.
    pub fn new(phi: &[f64], rev: Revolutions) -> Self {
        let width = phi.len().min(8);
        if rev.uniform {
            return Self {
                rev,
                width,
                points: None,
            };
        }
        let per_turn = (rev.len as f64 / rev.turns as f64).ceil() as usize;
        let per_turn = per_turn.next_power_of_two();
        let n = per_turn * rev.turns;
        let a0 = phi[rev.start];
        let step = std::f64::consts::TAU / per_turn as f64;
        let mut k = rev.start;
        let points = (0..n)
            .map(|j| {
                let a = a0 + j as f64 * step;
                while k + 1 < phi.len() && phi[k + 1] <= a {
                    k += 1;
                }
                lagrange(phi, k, a)
            })
            .collect();
        Self {
            rev,
            width,
            points: Some(points),
        }
    }

    /// The harmonics of orders `0..=max_order` of `x` (sampled at this grid's angles,
    /// at the times `time`).
    pub fn harmonics(
        &self,
        time: &[f64],
        x: &[f64],
        max_order: usize,
        window: Window,
    ) -> Vec<Harmonic> {
        let rev = &self.rev;
        let seconds = time[rev.start + rev.len] - time[rev.start];
        let shaft_hz = rev.turns as f64 / seconds;
        let samples = self.samples(x);
        let per_turn = samples.len() / rev.turns;
        // Angle-domain bins: bin k is k/turns shaft orders.
        let s = spectrum(&samples, 1.0 / per_turn as f64, window);
        (0..=max_order)
            .filter_map(|order| {
                let k = order * rev.turns;
                (k < s.amplitude.len()).then(|| Harmonic {
                    order,
                    hz: order as f64 * shaft_hz,
                    amplitude: s.amplitude[k],
                    phase: s.phase[k],
                })
            })
            .collect()
    }

    /// `x` at this grid's points.
    fn samples(&self, x: &[f64]) -> Vec<f64> {
        let rev = &self.rev;
        match &self.points {
            None => x[rev.start..rev.start + rev.len].to_vec(),
            Some(points) => points
                .iter()
                .map(|(lo, w)| {
                    let mut total = 0.0;
                    for (w, x) in w[..self.width].iter().zip(&x[*lo..lo + self.width]) {
                        total += w * x;
                    }
                    total
                })
                .collect(),
        }
    }
}

/// The 8-point Lagrange interpolation at `a` around sample `k` of samples at the
/// angles `phi` (of fewer points for fewer samples): its first sample and the
/// weights, those past the samples zero.
fn lagrange(phi: &[f64], k: usize, a: f64) -> (usize, [f64; 8]) {
    let lo = k.saturating_sub(3).min(phi.len().saturating_sub(8));
    let hi = (lo + 8).min(phi.len());
    let mut weights = [0.0; 8];
    for (i, out) in (lo..hi).zip(&mut weights) {
        let mut w = 1.0;
        for j in lo..hi {
            if j != i {
                w *= (a - phi[j]) / (phi[i] - phi[j]);
            }
        }
        *out = w;
    }
    (lo, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize, dt: f64, f: f64, a: f64, ph: f64, mean: f64) -> Vec<f64> {
        (0..n)
            .map(|k| mean + a * (std::f64::consts::TAU * f * k as f64 * dt + ph).cos())
            .collect()
    }

    /// On a bin, every window gives the amplitude, the phase and the mean.
    #[test]
    fn a_sine_on_a_bin_shows_its_amplitude_in_every_window() {
        let (n, dt) = (2000, 1e-4);
        let x = sine(n, dt, 225.0, 3.7, 0.4, 12.5);
        for w in [Window::Rectangular, Window::Hann, Window::FlatTop] {
            let s = spectrum(&x, dt, w);
            let k = 45;
            assert!((s.frequency[k] - 225.0).abs() < 1e-9);
            assert!(
                (s.amplitude[k] - 3.7).abs() <= 1e-6 * 3.7,
                "{}: {}",
                w.name(),
                s.amplitude[k]
            );
            assert!((s.amplitude[0] - 12.5).abs() <= 1e-6 * 12.5, "{}", w.name());
            if w == Window::Rectangular {
                assert!((s.phase[k] - 0.4).abs() < 1e-9);
                let leak = s
                    .amplitude
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k && *j != 0)
                    .fold(0.0f64, |m, (_, v)| m.max(*v));
                assert!(leak < 1e-9, "{leak}");
            }
        }
    }

    /// Between bins, the fit finds the line to 1e-6.
    #[test]
    fn a_sine_between_bins_is_refined_to_its_frequency_and_amplitude() {
        let (n, dt) = (2000, 1e-4);
        let f = 231.37;
        let x = sine(n, dt, f, 2.5, -1.1, 0.3);
        let s = spectrum(&x, dt, Window::Hann);
        let peak = (1..s.amplitude.len())
            .max_by(|&a, &b| s.amplitude[a].total_cmp(&s.amplitude[b]))
            .unwrap();
        let line = refine(&x, dt, s.frequency[peak]);
        assert!((line.frequency - f).abs() <= 1e-6 * f, "{}", line.frequency);
        assert!(
            (line.amplitude - 2.5).abs() <= 1e-6 * 2.5,
            "{}",
            line.amplitude
        );
        assert!((line.mean - 0.3).abs() <= 1e-6);
    }

    /// A grid point's weights, which every channel shares, interpolate a polynomial
    /// of degree 7 (of one less than the samples, for a run of fewer than 8) at
    /// samples uneven in angle, at the run's start, inside and at its end.
    #[test]
    fn a_grid_points_weights_interpolate_polynomials_of_their_degree() {
        for n in [40, 5] {
            let phi: Vec<f64> = (0..n)
                .map(|k| 0.1 * k as f64 + 0.004 * (k * k) as f64)
                .collect();
            let width = n.min(8);
            let degree = width as i32 - 1;
            let poly = |a: f64| {
                (0..=degree)
                    .map(|d| (0.3 + 0.1 * d as f64) * a.powi(d))
                    .sum::<f64>()
            };
            let last = phi[n - 1];
            for a in [0.0, 0.05, 0.5 * last, 0.93 * last, last] {
                let k = phi.iter().rposition(|&p| p <= a).unwrap();
                let (lo, w) = lagrange(&phi, k, a);
                assert!(
                    lo <= k && k < lo + width,
                    "{n} {a}: sample {k} outside {lo}..{}",
                    lo + width
                );
                let terms: Vec<f64> = (lo..lo + width)
                    .zip(&w)
                    .map(|(i, w)| w * poly(phi[i]))
                    .collect();
                let largest = (lo..lo + width)
                    .map(|i| poly(phi[i]).abs())
                    .fold(0.0, f64::max);
                let got: f64 = terms.iter().sum();
                assert!(
                    (got - poly(a)).abs() <= 1e-13 * largest,
                    "{n} {a}: {got} against {}",
                    poly(a)
                );
                assert!(w[width..].iter().all(|&w| w == 0.0));
            }
        }
    }

    /// The grid's samples are, to the bit, each channel's own 8-point Lagrange
    /// interpolation at each point (the formula as it stood before the grid, written
    /// out here), for channels that hold NaN, infinities and zeros of either sign,
    /// for runs of fewer samples than 8 too, and from a later revolution.
    #[test]
    fn a_grid_resamples_each_channel_as_its_own_interpolation_does() {
        let own = |phi: &[f64], x: &[f64], k: usize, a: f64| {
            let lo = k.saturating_sub(3).min(phi.len().saturating_sub(8));
            let hi = (lo + 8).min(phi.len());
            let mut total = 0.0;
            for i in lo..hi {
                let mut w = 1.0;
                for j in lo..hi {
                    if j != i {
                        w *= (a - phi[j]) / (phi[i] - phi[j]);
                    }
                }
                total += w * x[i];
            }
            total
        };
        for (n, skip) in [(5, 0), (9, 0), (300, 0), (300, 1)] {
            let phi: Vec<f64> = (0..n)
                .map(|k| 1.9 * k as f64 + 0.3 * (k as f64).sin() + 0.002 * (k * k) as f64)
                .collect();
            let rev = revolutions(&phi, skip).unwrap();
            assert!(!rev.uniform && rev.turns >= 1, "{n}: {rev:?}");
            assert_eq!(rev.start > 0, skip > 0);
            let grid = AngleGrid::new(&phi, rev.clone());
            let channels = [
                (0..n)
                    .map(|k| (0.37 * k as f64).cos() * 1e3 + 1e-9 * k as f64)
                    .collect(),
                (0..n)
                    .map(|k| if k % 7 == 0 { -0.0 } else { 0.0 })
                    .collect(),
                vec![-0.0; n],
                (0..n)
                    .map(|k| match k % 11 {
                        3 => f64::NAN,
                        5 => f64::INFINITY,
                        _ => k as f64,
                    })
                    .collect::<Vec<f64>>(),
            ];
            let per_turn =
                ((rev.len as f64 / rev.turns as f64).ceil() as usize).next_power_of_two();
            let step = std::f64::consts::TAU / per_turn as f64;
            for x in &channels {
                let mut k = rev.start;
                let expected: Vec<u64> = (0..per_turn * rev.turns)
                    .map(|j| {
                        let a = phi[rev.start] + j as f64 * step;
                        while k + 1 < phi.len() && phi[k + 1] <= a {
                            k += 1;
                        }
                        own(&phi, x, k, a).to_bits()
                    })
                    .collect();
                let got: Vec<u64> = grid.samples(x).iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, expected, "{n} samples, {skip} skipped");
            }
        }
    }

    /// A shaft-order line is found at its order, at constant speed directly and
    /// along a speed ramp through the angle-domain resampling.
    #[test]
    fn orders_are_tracked_at_constant_and_varying_speed() {
        let dt = 1e-4;
        for ramp in [0.0, 400.0] {
            // phi = w t + ramp t^2 / 2
            let w0 = std::f64::consts::TAU * 25.0;
            let n = 3000;
            let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
            let phi: Vec<f64> = time.iter().map(|t| w0 * t + 0.5 * ramp * t * t).collect();
            let x: Vec<f64> = phi
                .iter()
                .map(|a| 4.0 + 2.0 * (9.0 * a).cos() + 0.5 * (18.0 * a + 0.3).cos())
                .collect();
            let rev = revolutions(&phi, 0).unwrap();
            assert_eq!(rev.uniform, ramp == 0.0, "400 samples a turn at 1500 rpm");
            let h = harmonics(&time, &phi, &x, &rev, 20, Window::Rectangular);
            let tol = if rev.uniform { 1e-9 } else { 1e-6 };
            assert!(
                (h[0].amplitude - 4.0).abs() <= tol * 4.0,
                "{ramp}: {:?}",
                h[0]
            );
            assert!(
                (h[9].amplitude - 2.0).abs() <= tol * 2.0,
                "{ramp}: {:?}",
                h[9]
            );
            assert!(
                (h[18].amplitude - 0.5).abs() <= tol * 2.0,
                "{ramp}: {:?}",
                h[18]
            );
            assert!(h[5].amplitude <= tol * 2.0, "{ramp}: {:?}", h[5]);
        }
    }

    /// A tone that jumps from 100 Hz to 300 Hz shows in the segments before and
    /// after the jump at its own frequency and amplitude.
    #[test]
    fn a_spectrogram_follows_a_tone_that_changes() {
        let dt = 1e-4;
        let x: Vec<f64> = (0..20_000)
            .map(|k| {
                let t = k as f64 * dt;
                if t < 1.0 {
                    3.0 + 2.0 * (std::f64::consts::TAU * 100.0 * t).sin()
                } else {
                    3.0 + 0.5 * (std::f64::consts::TAU * 300.0 * t).sin()
                }
            })
            .collect();
        let sg = spectrogram(&x, dt, 1000, 500, Window::Hann);
        assert_eq!(sg.time.len(), 39);
        let peak = |seg: usize| {
            let a = &sg.amplitude[seg];
            let k = (1..a.len()).max_by(|&i, &j| a[i].total_cmp(&a[j])).unwrap();
            (sg.frequency[k], a[k])
        };
        let (f, a) = peak(5);
        assert!(
            (f - 100.0).abs() < 1e-9 && (a - 2.0).abs() < 1e-6,
            "{f} Hz, {a}"
        );
        let (f, a) = peak(35);
        assert!(
            (f - 300.0).abs() < 1e-9 && (a - 0.5).abs() < 1e-6,
            "{f} Hz, {a}"
        );
    }
}
