//! The valve plate's port geometry, computed exactly from its dimensions.
//!
//! A kidney-shaped port (on the valve plate or on the barrel face) is the set of points
//! within `Rk = (R2 − R3)/2` of an arc of radius `Rm = (R2 + R3)/2`: an annular sector
//! with round ends. At radius ρ ∈ [R3, R2] such a shape is one angular interval,
//! the arc's span widened at each end by
//!
//! ```text
//! w(ρ) = acos((ρ² + Rm² − Rk²) / (2 ρ Rm))
//! ```
//!
//! so the overlap of two of them is `∫ max(0, L(ρ)) ρ dρ` with `L` the length of the
//! intersection of their intervals. `L` changes form only where `w(ρ)` takes known
//! values, which are found in closed form; between those breakpoints the integrand is
//! smooth in `ρ = Rm + Rk sin s`, and Gauss–Legendre quadrature is exact to round-off.
//! No fitted curve is involved (the seed's Appendix C fits belong to its own pump).
//!
//! Each plate kidney has a V-notch (relief groove) at the end where cylinders arrive.
//! Its cross-section grows as the square of the distance from its tip, up to `A45`
//! at its full length `L45`. The part of the notch the cylinder port covers conducts
//! with the difference of the cross-sections at the covered segment's ends, so the
//! notch adds nothing once the port has passed it: the area is continuous, and equals
//! the full port area when the port lies wholly over the kidney.
//!
//! Over the lands, the port still leaks through the running gap: `h_leak` times the
//! port's perimeter (the notebook's `Aor1`). The leak goes to the kidneys by the
//! notebook's clipped-sine blend across the lands (`Unit11`, `Unit22`): wholly to the
//! suction kidney a land's width past TDC, wholly to the discharge kidney past BDC,
//! half each on the lands. It fades as the port opens, so a fully open port's area is
//! exactly the port's own, and no cylinder is ever joined to both kidneys at once.
//!
//! `Ports` serves the areas as the model's runtime functions (`A_S`, `A_D`, `A_webS`,
//! `A_webD`), behind the generated `RuntimeFunctions` trait.

use generated::RuntimeFunctions;
use std::cell::Cell;
use std::f64::consts::{PI, TAU};
use std::sync::atomic::{AtomicU64, Ordering};

/// The dimensions that define the ports. Angles are in radians, lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Outer radius of every kidney (plate and barrel).
    pub r2: f64,
    /// Inner radius of every kidney.
    pub r3: f64,
    /// Angle between the centres of the round ends of a cylinder's port on the barrel.
    pub zeta_c: f64,
    /// Angle from TDC to the centre of the suction kidney's first round end (and from
    /// BDC to the discharge kidney's).
    pub zeta_1: f64,
    /// Angle from the centre of the suction kidney's last round end to BDC (and from
    /// the discharge kidney's to TDC): the suction kidney spans `[ζ1, π − ζ2]` and the
    /// discharge kidney `[π + ζ1, 2π − ζ2]` between the centres of their round ends.
    pub zeta_2: f64,
    /// Length of each relief notch along the mean radius.
    pub l45: f64,
    /// Cross-section of each relief notch at its full length, its largest.
    pub a45: f64,
    /// Running gap between barrel and plate, for leakage over the lands.
    pub h_leak: f64,
}

/// Which kidney of the plate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kidney {
    /// The suction kidney, between TDC and BDC.
    Suction,
    /// The discharge kidney, between BDC and TDC.
    Discharge,
}

/// `a.rem_euclid(TAU)` to the bit, without the software `fmod` that `%` calls: the
/// integrator asks for every cylinder's areas at each new time, and the remainder was a
/// tenth of their cost.
fn wrap(a: f64) -> f64 {
    if (0.0..TAU).contains(&a) {
        return a;
    }
    // `rem_euclid` is `fmod`, then `+ TAU` for a negative remainder.
    let r = fmod_tau(a);
    if r < 0.0 { r + TAU } else { r }
}

/// `a % TAU`, exactly as `fmod` computes it: `a − n·2π` for the whole turns `n` of
/// `a / 2π` truncated. That remainder is representable (both `a` and `n·2π` are
/// multiples of the ulp of 2π, and it is less than 2π), so a fused multiply-add with
/// the right `n` returns it exactly; the rounded quotient can make `n` one off, which
/// the remainder's sign or size shows, and the next `n` is taken.
fn fmod_tau(a: f64) -> f64 {
    if !a.is_finite() || a.abs() < TAU || a.abs() >= 1e15 {
        return a % TAU;
    }
    let mut n = (a / TAU).trunc();
    let mut r = (-n).mul_add(TAU, a);
    // `r` has `a`'s sign and is less than 2π in size for the right `n`.
    if r.abs() >= TAU {
        n += a.signum();
        r = (-n).mul_add(TAU, a);
    } else if r != 0.0 && r.signum() != a.signum() {
        n -= a.signum();
        r = (-n).mul_add(TAU, a);
    }
    if r == 0.0 { 0.0_f64.copysign(a) } else { r }
}

/// `TAU * (x / TAU).round()`, the whole turns nearest to `x`, to the bit, without
/// the software `round` the baseline target calls: the port areas take it four
/// times for every cylinder at every new time, for arcs less than a turn and a half
/// apart.
fn nearest_turns(x: f64) -> f64 {
    let y = x / TAU;
    let turns = if y.abs() < 0.5 {
        0.0_f64.copysign(y)
    } else if y.abs() < 1.5 {
        1.0_f64.copysign(y)
    } else {
        y.round()
    };
    TAU * turns
}

impl Geometry {
    /// The mean radius of the kidneys' arcs, `Rm = (R2 + R3)/2`.
    pub fn rm(&self) -> f64 {
        (self.r2 + self.r3) / 2.0
    }

    /// The radius of the kidneys' round ends, `Rk = (R2 − R3)/2`.
    pub fn rk(&self) -> f64 {
        (self.r2 - self.r3) / 2.0
    }

    /// The widening of an arc's span at radius ρ by its round ends.
    fn w(&self, rho: f64) -> f64 {
        let (rm, rk) = (self.rm(), self.rk());
        ((rho * rho + rm * rm - rk * rk) / (2.0 * rho * rm))
            .clamp(-1.0, 1.0)
            .acos()
    }

    /// The two radii in `[R3, R2]` where `w(ρ) = c`, for `0 <= c`; none where `w`
    /// never reaches `c`. They are clamped to the kidney's radii, so that a `c` near 0
    /// gives its ends, not nothing.
    fn radii_where_w_is(&self, c: f64) -> Option<[f64; 2]> {
        if c >= PI / 2.0 {
            return None;
        }
        let (rm, rk) = (self.rm(), self.rk());
        let disc = rk * rk - rm * rm * c.sin().powi(2);
        if disc < 0.0 {
            return None;
        }
        let b = rm * c.cos();
        Some([b - disc.sqrt(), b + disc.sqrt()].map(|r| r.clamp(self.r3, self.r2)))
    }

    /// Area of a port: an annular sector of angle `span` with round ends.
    pub fn kidney_area(&self, span: f64) -> f64 {
        PI * self.rk().powi(2) + 0.5 * (self.r2 * self.r2 - self.r3 * self.r3) * span
    }

    /// Area of the cylinder's port on the barrel face.
    pub fn port_area(&self) -> f64 {
        self.kidney_area(self.zeta_c)
    }

    /// Leakage area over a land: the running gap times the port's perimeter.
    pub fn leak_area(&self) -> f64 {
        self.h_leak * (TAU * self.rk() + (self.r2 + self.r3) * self.zeta_c)
    }

    /// `∫ 2 w(ρ) ρ dρ` over `[R3, r]`: the part of a round end (a disc of radius `Rk`
    /// centred on the mean circle) that lies within radius `r` of the plate's centre,
    /// the lens of the two circles. The angles come from the half-angle forms of the
    /// triangle with sides `r`, `Rm`, `Rk`, which stay exact where the law of
    /// cosines' `acos` loses half its digits (at both ends, where the lens starts
    /// and where it is the whole disc).
    fn disc_within(&self, r: f64) -> f64 {
        let r = r.clamp(self.r3, self.r2);
        let (inner, outer) = (r - self.r3, self.r2 - r);
        let (p, q) = (r + self.r3, r + self.r2);
        // w(r) at the plate's centre, and the angle at the disc's centre.
        let w = 2.0 * (inner * outer).sqrt().atan2((p * q).sqrt());
        let beta = 2.0 * (inner * p).sqrt().atan2((q * outer).sqrt());
        let rk = self.rk();
        r * r * w + rk * rk * beta - 0.5 * (inner * p * outer * q).sqrt()
    }

    /// `∫ (a + b·w(ρ)) ρ dρ` over `[r0, r1]`, exactly: the annulus's share of `a`
    /// and the round end's of `b`.
    fn annulus_and_disc(&self, r0: f64, r1: f64, a: f64, b: f64) -> f64 {
        annulus_and_disc([r0, r1], [self.disc_within(r0), self.disc_within(r1)], a, b)
    }

    /// The span of a plate kidney between the centres of its round ends.
    pub fn kidney_span(&self, k: Kidney) -> (f64, f64) {
        match k {
            Kidney::Suction => (self.zeta_1, PI - self.zeta_2),
            Kidney::Discharge => (PI + self.zeta_1, TAU - self.zeta_2),
        }
    }

    /// The plate's constants computed once: what [`Plate`] evaluates the port areas
    /// with, many times over.
    pub fn plate(&self) -> Plate {
        Plate {
            g: *self,
            ends: self.ends(),
            reach: self.w(self.rm()),
            sin_zeta_1: self.zeta_1.sin(),
        }
    }

    /// What most pieces of a land start or end at: `disc_within` at R3 and R2, and
    /// past what half-width no two arcs' round ends meet.
    fn ends(&self) -> Ends {
        Ends {
            discs: [self.disc_within(self.r3), self.disc_within(self.r2)],
            apart: apart(self.rk(), self.rm()),
        }
    }

    /// The solid land of the barrel between the ports of cylinders at `phase` and
    /// `phase + spacing` that lies over kidney `k`: the area on which the kidney's
    /// pressure pushes the barrel away from the plate between those two ports.
    pub fn solid_area(&self, phase: f64, spacing: f64, k: Kidney) -> f64 {
        self.land_over(phase, spacing, k, self.ends())
    }

    /// [`Geometry::solid_area`], with its [`Ends`] given.
    fn land_over(&self, phase: f64, spacing: f64, k: Kidney, ends: Ends) -> f64 {
        let (a2, b2) = self.kidney_span(k);
        let gap_start = wrap(phase) + self.zeta_c / 2.0;
        let gap_end = gap_start + spacing - self.zeta_c;
        self.land_integral(gap_start, gap_end, a2, b2, ends)
    }

    /// `∫ |[g0 + w, g1 − w] ∩ [k0 − w, k1 + w]| ρ dρ`: the land between two ports
    /// (whose facing arc ends are at `g0` and `g1`) that lies over a kidney `[k0, k1]`.
    fn land_integral(&self, g0: f64, g1: f64, k0: f64, k1: f64, ends: Ends) -> f64 {
        let shift = nearest_turns(0.5 * (g0 + g1) - 0.5 * (k0 + k1));
        let (g0, g1) = (g0 - shift, g1 - shift);
        // Most lands lie wholly beside the kidney or wholly over it, with the two
        // ports' round ends apart: nothing, or one piece over all radii. These are
        // what the general case below gives there, to the bit, without the cuts' and
        // pieces' trigonometry.
        if g1 <= k0 || g0 >= k1 {
            return 0.0;
        }
        if g0 >= k0 && g1 <= k1 && (g1 - g0) / 2.0 > ends.apart {
            return annulus_and_disc([self.r3, self.r2], ends.discs, g1 - g0, -2.0);
        }
        self.land_pieces(g0, g1, k0, k1, ends.discs)
    }

    /// [`Geometry::land_integral`] in general, its arcs on one winding, piece by
    /// piece.
    fn land_pieces(&self, g0: f64, g1: f64, k0: f64, k1: f64, ends: [f64; 2]) -> f64 {
        // The integrand changes form where an end of one interval meets an end of
        // the other: where w equals half the differences of those ends. Between
        // those radii each end is one of its two, so the integrand is `a + b·w` or
        // nothing, and integrates exactly.
        let mut cuts = [self.r3; 8];
        cuts[1] = self.r2;
        for (k, c) in [(g1 - g0) / 2.0, (k0 - g0) / 2.0, (g1 - k1) / 2.0]
            .into_iter()
            .enumerate()
        {
            if let Some(radii) = self.radii_where_w_is(c).filter(|_| c > 0.0) {
                cuts[2 + 2 * k..4 + 2 * k].copy_from_slice(&radii);
            }
        }
        cuts.sort_by(f64::total_cmp);
        // Each radius's round-end integral once, for the pieces on both sides of it.
        let mut discs = [0.0; 8];
        for k in 0..8 {
            discs[k] = if cuts[k] == self.r3 {
                ends[0]
            } else if cuts[k] == self.r2 {
                ends[1]
            } else if k > 0 && cuts[k] == cuts[k - 1] {
                discs[k - 1]
            } else {
                self.disc_within(cuts[k])
            };
        }
        let mut total = 0.0;
        for (k, pair) in cuts.windows(2).enumerate() {
            // A cut that no end makes is left at R3: a piece of no width adds
            // nothing.
            if pair[0] == pair[1] {
                continue;
            }
            let w = self.w(0.5 * (pair[0] + pair[1]));
            // Each end as (constant, coefficient of w).
            let lo = if g0 + w >= k0 - w {
                (g0, 1.0)
            } else {
                (k0, -1.0)
            };
            let hi = if g1 - w <= k1 + w {
                (g1, -1.0)
            } else {
                (k1, 1.0)
            };
            let (a, b) = (hi.0 - lo.0, hi.1 - lo.1);
            if a + b * w > 0.0 {
                total += annulus_and_disc([pair[0], pair[1]], [discs[k], discs[k + 1]], a, b);
            }
        }
        // A piece taken where an end of the land touches the kidney's exactly, at a
        // radius where `w` is within an ulp of a cut, adds round-off of either sign: an
        // area is not negative.
        total.max(0.0)
    }
}

/// The round ends' constants a land's pieces read: `disc_within` at R3 and R2, and
/// a half-width past which `w(ρ)` never reaches.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ends {
    discs: [f64; 2],
    apart: f64,
}

/// A half-width past the widest `w(ρ)`, `asin(Rk/Rm)` (at `ρ² = Rm² − Rk²`), by a
/// margin far above its round-off: an arc end that far from another's never meets
/// it, and [`Geometry::radii_where_w_is`] finds no radius there.
fn apart(rk: f64, rm: f64) -> f64 {
    (rk / rm).min(1.0).asin() * (1.0 + 1e-9)
}

/// `∫ (a + b·w(ρ)) ρ dρ` between `radii`, from the round end's integrals at them
/// ([`Geometry::disc_within`]).
fn annulus_and_disc(radii: [f64; 2], discs: [f64; 2], a: f64, b: f64) -> f64 {
    let [r0, r1] = radii;
    0.5 * a * (r1 * r1 - r0 * r0) + 0.5 * b * (discs[1] - discs[0])
}

/// A [`Geometry`] with the constants its port areas read computed once (the round
/// ends' integrals, the notch's reach, the leak blend's scale): the same areas to the
/// bit, without a transcendental function of the dimensions at every call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    g: Geometry,
    /// `disc_within(R3)` and `disc_within(R2)`, and where round ends stay apart.
    ends: Ends,
    /// `w(Rm)`.
    reach: f64,
    /// `sin ζ1`.
    sin_zeta_1: f64,
}

impl std::ops::Deref for Plate {
    type Target = Geometry;

    fn deref(&self) -> &Geometry {
        &self.g
    }
}

impl Plate {
    /// [`Geometry::solid_area`], to the bit, with the round ends' integrals at R3
    /// and R2 the plate's constants.
    pub fn solid_area(&self, phase: f64, spacing: f64, k: Kidney) -> f64 {
        self.g.land_over(phase, spacing, k, self.ends)
    }

    /// `∫ max(0, d + 2 w(ρ)) ρ dρ` over `[R3, R2]`: the overlap of two arc-shaped
    /// ports whose arcs' spans overlap by `d` (negative when they are apart). Where
    /// the spans overlap, it is the annular sector and a whole round end; apart, the
    /// integrand is positive between the two radii where `w = −d/2`.
    fn overlap_integral(&self, d: f64) -> f64 {
        if d >= 0.0 {
            // The whole radial extent: the round ends' integrals are the plate's
            // constants.
            return annulus_and_disc([self.r3, self.r2], self.ends.discs, d, 2.0);
        }
        // Round ends that never meet, without the radii's trigonometry.
        if -d / 2.0 > self.ends.apart {
            return 0.0;
        }
        match self.radii_where_w_is(-d / 2.0) {
            Some([r0, r1]) => self.annulus_and_disc(r0, r1, d, 2.0).max(0.0),
            None => 0.0,
        }
    }

    /// The overlap of a port whose arc spans `[a1, b1]` with one spanning `[a2, b2]`
    /// (angles in radians, any winding).
    pub fn overlap(&self, a1: f64, b1: f64, a2: f64, b2: f64) -> f64 {
        // Bring the second arc to the winding nearest the first.
        let shift = nearest_turns(0.5 * (a1 + b1) - 0.5 * (a2 + b2));
        let (a2, b2) = (a2 + shift, b2 + shift);
        let d = b1.min(b2) - a1.max(a2);
        self.overlap_integral(d)
    }

    /// The flow area between the port of a cylinder at phase `phase` (its centre's
    /// angle from TDC) and kidney `k`: the direct overlap, the relief notch, and the
    /// kidney's share of the land leakage.
    pub fn area(&self, phase: f64, k: Kidney) -> f64 {
        let [s, d] = self.areas(phase);
        match k {
            Kidney::Suction => s,
            Kidney::Discharge => d,
        }
    }

    /// The flow areas to the suction and to the discharge kidney, computed together.
    pub fn areas(&self, phase: f64) -> [f64; 2] {
        let phase = wrap(phase);
        let (a1, b1) = (phase - self.zeta_c / 2.0, phase + self.zeta_c / 2.0);
        let kidneys = [Kidney::Suction, Kidney::Discharge];
        let overlaps = kidneys.map(|k| {
            let (a2, b2) = self.kidney_span(k);
            self.overlap(a1, b1, a2, b2)
        });
        let open = (overlaps[0] + overlaps[1]) / self.port_area();
        let closed = (1.0 - open).max(0.0);
        // A port wholly open leaks nothing over the lands, whatever the shares: their
        // sine is taken only where a share of the leak is left. (With ζ1 = 0, which
        // the model rules out, the shares are 0/0 at a dead centre: such a port's
        // areas are finite now, and were NaN.)
        let shares = if closed > 0.0 {
            self.leak_shares(phase)
        } else {
            [0.0; 2]
        };
        let mut out = [0.0; 2];
        for (j, k) in kidneys.into_iter().enumerate() {
            let (a2, _) = self.kidney_span(k);
            let leak = self.leak_area() * shares[j] * closed;
            out[j] = overlaps[j] + self.notch(a1, b1, a2) + leak;
        }
        out
    }

    /// The share of the land leakage that goes to a kidney: the clipped sine of the
    /// notebook's boundary pressure, 1/2 on the lands.
    pub fn leak_share(&self, phase: f64, k: Kidney) -> f64 {
        let [suction, discharge] = self.leak_shares(phase);
        match k {
            Kidney::Suction => suction,
            Kidney::Discharge => discharge,
        }
    }

    /// [`Plate::leak_share`] of the suction and the discharge kidney, from one sine.
    fn leak_shares(&self, phase: f64) -> [f64; 2] {
        let s = (phase.sin() / self.sin_zeta_1).clamp(-1.0, 1.0);
        [0.5 * (1.0 + s), 0.5 * (1.0 - s)]
    }

    /// The relief notch ahead of the kidney whose arc starts at `kidney_start`, seen by
    /// a port whose arc spans `[a1, b1]`.
    fn notch(&self, a1: f64, b1: f64, kidney_start: f64) -> f64 {
        if self.l45 <= 0.0 || self.a45 <= 0.0 {
            return 0.0;
        }
        let rm = self.rm();
        // The notch runs along the mean radius from its tip to the kidney's round end.
        let reach = self.reach;
        let end = kidney_start - reach;
        let tip = end - self.l45 / rm;
        let shift = nearest_turns(0.5 * (a1 + b1) - end);
        let (lead, trail) = (b1 + reach - shift, a1 - reach - shift);
        let xi = |angle: f64| ((angle - tip) * rm).clamp(0.0, self.l45);
        let section = |x: f64| self.a45 * (x / self.l45).powi(2);
        (section(xi(lead)) - section(xi(trail))).max(0.0)
    }
}

/// The valve plate's areas as the model's runtime functions.
pub(crate) struct Ports {
    g: Plate,
    /// Which valve plate this is, for [`PAIR`]: unique over the process, unlike an
    /// address, which a later valve plate may reuse.
    id: u64,
}

static PORTS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// The model asks for both areas at each phase in turn; they share their overlaps,
    /// so the pair is computed once and remembered: per thread, so that a run's
    /// integrator and its sampler, on two threads, do not undo each other's memo.
    /// `(valve plate, phase, areas)`.
    static PAIR: Cell<(u64, f64, [f64; 2])> = const { Cell::new((u64::MAX, f64::NAN, [0.0; 2])) };
}

impl Ports {
    pub(crate) fn new(g: Plate) -> Ports {
        Ports {
            g,
            id: PORTS.fetch_add(1, Ordering::Relaxed),
        }
    }

    fn area(&self, phase: f64, k: usize) -> f64 {
        PAIR.with(|memo| {
            let (id, at, areas) = memo.get();
            if id == self.id && at == phase {
                return areas[k];
            }
            let areas = self.g.areas(phase);
            memo.set((self.id, phase, areas));
            areas[k]
        })
    }
}

impl RuntimeFunctions for Ports {
    fn a_s(&self, ph: f64) -> f64 {
        self.area(ph, 0)
    }

    fn a_d(&self, ph: f64) -> f64 {
        self.area(ph, 1)
    }

    fn a_web_s(&self, ph: f64, sp: f64) -> f64 {
        self.g.solid_area(ph, sp, Kidney::Suction)
    }

    fn a_web_d(&self, ph: f64, sp: f64) -> f64 {
        self.g.solid_area(ph, sp, Kidney::Discharge)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss–Legendre nodes and weights on [-1, 1], 16 points: the reference quadrature
    /// the closed forms are checked against.
    const GL: [(f64, f64); 8] = [
        (0.095_012_509_837_637_44, 0.189_450_610_455_068_5),
        (0.281_603_550_779_258_9, 0.182_603_415_044_923_6),
        (0.458_016_777_657_227_4, 0.169_156_519_395_002_5),
        (0.617_876_244_402_643_8, 0.149_595_988_816_576_7),
        (0.755_404_408_355_003, 0.124_628_971_255_533_9),
        (0.865_631_202_387_831_8, 0.095_158_511_682_492_78),
        (0.944_575_023_073_232_6, 0.062_253_523_938_647_89),
        (0.989_400_934_991_649_9, 0.027_152_459_411_754_09),
    ];

    /// `∫ f(ρ) ρ dρ` over `[r0, r1]` by 16-point Gauss–Legendre on 64 pieces, in
    /// `ρ = Rm + Rk sin s`, which smooths the square-root ends of `w`: a reference
    /// that shares nothing with the closed forms but the integrand.
    fn quadrature(g: &Geometry, r0: f64, r1: f64, f: impl Fn(f64) -> f64) -> f64 {
        let (rm, rk) = (g.rm(), g.rk());
        let s = |r: f64| ((r - rm) / rk).clamp(-1.0, 1.0).asin();
        let (s0, s1) = (s(r0), s(r1));
        let pieces = 64;
        let mut total = 0.0;
        for k in 0..pieces {
            let a = s0 + (s1 - s0) * k as f64 / pieces as f64;
            let b = s0 + (s1 - s0) * (k + 1) as f64 / pieces as f64;
            let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
            for &(x, wt) in &GL {
                for t in [mid - half * x, mid + half * x] {
                    let rho = rm + rk * t.sin();
                    total += wt * half * f(rho) * rho * rk * t.cos();
                }
            }
        }
        total
    }

    /// The closed forms against the quadrature of their integrands, cut where the
    /// integrands change form, over every overlap from apart to fully open: within
    /// 1e-12 of the port's area.
    /// Angles that reach `wrap` and `nearest_turns`: uniform over many turns either
    /// way, and the floats nearest to whole and half turns, where a rounded quotient
    /// lands on the other side of an integer.
    fn angles() -> Vec<f64> {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = vec![0.0, -0.0, TAU, -TAU, PI, -PI, 1e15, -1e15, 3e15, f64::NAN];
        for _ in 0..200_000 {
            out.push((next() - 0.5) * 2e3);
        }
        for n in -2000..2000 {
            for half in [0.0, 0.5] {
                let mut a = TAU * (n as f64 + half);
                for _ in 0..4 {
                    a = a.next_down();
                }
                for _ in 0..9 {
                    out.push(a);
                    a = a.next_up();
                }
            }
        }
        out
    }

    #[test]
    fn wrap_and_nearest_turns_are_the_library_forms_to_the_bit() {
        for a in angles() {
            let (got, want) = (wrap(a), a.rem_euclid(TAU));
            assert!(
                got.to_bits() == want.to_bits(),
                "wrap({a:e}) = {got:e}, not {want:e}"
            );
            let (got, want) = (nearest_turns(a), TAU * (a / TAU).round());
            assert!(
                got.to_bits() == want.to_bits(),
                "nearest_turns({a:e}) = {got:e}, not {want:e}"
            );
        }
    }

    #[test]
    fn closed_forms_match_quadrature() {
        let g = wide_lands().plate();
        let full = g.port_area();
        let reach = 2.0 * (g.rk() / g.rm()).asin();
        let mut worst: f64 = 0.0;
        for k in 0..=2000 {
            let d = -reach * 1.02 + (reach * 1.02 + 0.3) * k as f64 / 2000.0;
            let mut cuts = vec![g.r3, g.r2];
            if d < 0.0 {
                cuts.extend(g.radii_where_w_is(-d / 2.0).into_iter().flatten());
            }
            cuts.sort_by(f64::total_cmp);
            let reference: f64 = cuts
                .windows(2)
                .map(|c| quadrature(&g, c[0], c[1], |r| (d + 2.0 * g.w(r)).max(0.0)))
                .sum();
            worst = worst.max((g.overlap_integral(d) - reference).abs());
        }
        assert!(
            worst <= 1e-12 * full,
            "overlap: {:.3e} of the port",
            worst / full
        );
        // The lens at every radius, against its own integral.
        for k in 0..=200 {
            let r = g.r3 + (g.r2 - g.r3) * k as f64 / 200.0;
            let reference = quadrature(&g, g.r3, r, |rho| 2.0 * g.w(rho));
            let got = g.disc_within(r);
            assert!(
                (got - reference).abs() <= 1e-12 * full,
                "lens at {r}: {got} vs {reference}"
            );
        }
        // The lands, at shaft angles over a whole revolution.
        let (k0, k1) = g.kidney_span(Kidney::Suction);
        let spacing = TAU / 9.0;
        for k in 0..720 {
            let phase = TAU * k as f64 / 720.0;
            let g0 = wrap(phase) + g.zeta_c / 2.0;
            let g1 = g0 + spacing - g.zeta_c;
            let shift = TAU * ((0.5 * (g0 + g1) - 0.5 * (k0 + k1)) / TAU).round();
            let (g0, g1) = (g0 - shift, g1 - shift);
            let mut cuts = vec![g.r3, g.r2];
            for c in [(g1 - g0) / 2.0, (k0 - g0) / 2.0, (g1 - k1) / 2.0] {
                if c > 0.0 {
                    cuts.extend(g.radii_where_w_is(c).into_iter().flatten());
                }
            }
            cuts.sort_by(f64::total_cmp);
            let reference: f64 = cuts
                .windows(2)
                .map(|c| {
                    quadrature(&g, c[0], c[1], |r| {
                        let w = g.w(r);
                        ((g1 - w).min(k1 + w) - (g0 + w).max(k0 - w)).max(0.0)
                    })
                })
                .sum();
            let got = g.solid_area(phase, spacing, Kidney::Suction);
            assert!(
                (got - reference).abs() <= 1e-12 * full,
                "land at {phase}: {got} vs {reference}"
            );
        }
    }

    /// Lands wide enough that a port at TDC or BDC touches neither kidney nor notch:
    /// port half-extent 6° + 6.2° (round end) < notch tip at 30° − 6.2° − 6.2°.
    fn wide_lands() -> Geometry {
        Geometry {
            r2: 0.041,
            r3: 0.033,
            zeta_c: 12f64.to_radians(),
            zeta_1: 30f64.to_radians(),
            zeta_2: 30f64.to_radians(),
            l45: 0.004,
            a45: 1.5e-6,
            h_leak: 20e-6,
        }
    }

    #[test]
    fn a_port_overlaps_itself_by_its_area() {
        let g = wide_lands().plate();
        for span in [0.0, 0.1, 0.25, 1.0, 2.4] {
            let exact = g.kidney_area(span);
            let got = g.overlap(0.3, 0.3 + span, 0.3, 0.3 + span);
            assert!(
                (got - exact).abs() < 1e-12 * exact,
                "span {span}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn two_round_ends_overlap_as_a_lens() {
        // Two zero-span ports are two disks of radius Rk; their centres on the mean
        // circle are a chord apart, and their overlap is the lens area.
        let g = wide_lands().plate();
        let (rm, rk) = (g.rm(), g.rk());
        for gap in [0.0, 0.02, 0.08, 0.15, 0.2] {
            let d = 2.0 * rm * (gap / 2.0f64).sin();
            let lens = if d >= 2.0 * rk {
                0.0
            } else {
                2.0 * rk * rk * (d / (2.0 * rk)).acos() - 0.5 * d * (4.0 * rk * rk - d * d).sqrt()
            };
            let got = g.overlap(0.0, 0.0, gap, gap);
            assert!(
                (got - lens).abs() < 1e-12 * (rk * rk),
                "gap {gap}: {got} vs {lens}"
            );
        }
    }

    #[test]
    fn area_is_continuous_periodic_and_full_when_open() {
        let g = wide_lands().plate();
        let full = g.port_area();
        let n = 20_000;
        let mut prev = g.area(0.0, Kidney::Suction);
        let mut max_jump: f64 = 0.0;
        for k in 1..=n {
            let phi = TAU * k as f64 / n as f64;
            let a = g.area(phi, Kidney::Suction);
            max_jump = max_jump.max((a - prev).abs());
            prev = a;
        }
        // A smooth profile changes by at most its slope times the step.
        assert!(max_jump < 2e-3 * g.port_area(), "largest step {max_jump}");
        assert!((g.area(TAU, Kidney::Suction) - g.area(0.0, Kidney::Suction)).abs() < 1e-18);
        assert!(
            (g.area(PI / 2.0, Kidney::Suction) - full).abs() < 1e-12 * full,
            "fully open at 90 deg"
        );
        assert!((g.area(3.0 * PI / 2.0, Kidney::Discharge) - full).abs() < 1e-12 * full);
        // Over the land at TDC and BDC the port only leaks, half to each kidney; fully
        // open to one kidney, it sees nothing of the other.
        assert_eq!(g.area(PI / 2.0, Kidney::Discharge), 0.0);
        assert_eq!(g.area(3.0 * PI / 2.0, Kidney::Suction), 0.0);
        for phase in [0.0, PI] {
            for k in [Kidney::Suction, Kidney::Discharge] {
                assert!(
                    (g.area(phase, k) - 0.5 * g.leak_area()).abs() < 1e-18,
                    "{phase} {k:?}"
                );
            }
        }
    }

    #[test]
    fn the_notch_opens_before_the_kidney() {
        let g = wide_lands().plate();
        let (start, _) = g.kidney_span(Kidney::Suction);
        // The round ends first touch when their centres are 2 Rk apart.
        let touch = start - g.zeta_c / 2.0 - 2.0 * (g.rk() / g.rm()).asin();
        let leak = |phase: f64| g.leak_area() * g.leak_share(phase, Kidney::Suction);
        let before = g.area(touch - 1e-4, Kidney::Suction) - leak(touch - 1e-4);
        assert!(
            before > 0.0 && before < g.a45,
            "the notch alone conducts: {before}"
        );
        let without = Geometry { a45: 0.0, ..*g }.plate();
        assert_eq!(
            without.area(touch - 1e-4, Kidney::Suction),
            leak(touch - 1e-4)
        );
    }

    /// The areas by brute force: the fraction of a fine polar grid inside both shapes.
    fn brute(g: &Geometry, inside: impl Fn(f64, f64) -> bool) -> f64 {
        let (nr, nt) = (300, 12_000);
        let mut area = 0.0;
        for i in 0..nr {
            let rho = g.r3 + (g.r2 - g.r3) * (i as f64 + 0.5) / nr as f64;
            let dr = (g.r2 - g.r3) / nr as f64;
            for j in 0..nt {
                let th = TAU * (j as f64 + 0.5) / nt as f64;
                if inside(rho, th) {
                    area += rho * dr * TAU / nt as f64;
                }
            }
        }
        area
    }

    /// Whether the point (ρ, θ) is within Rk of the arc of radius Rm over [a, b].
    fn in_kidney(g: &Geometry, rho: f64, th: f64, a: f64, b: f64) -> bool {
        let (x, y) = (rho * th.cos(), rho * th.sin());
        let mid = 0.5 * (a + b);
        let rel = (th - mid + PI).rem_euclid(TAU) - PI;
        if rel.abs() <= 0.5 * (b - a) {
            return (rho - g.rm()).abs() <= g.rk();
        }
        [a, b].iter().any(|e| {
            let (ex, ey) = (g.rm() * e.cos(), g.rm() * e.sin());
            (x - ex).powi(2) + (y - ey).powi(2) <= g.rk() * g.rk()
        })
    }

    /// At any shaft angle the nine ports and the lands between them cover each
    /// kidney exactly: what the port forces and the land forces press on adds up to
    /// the kidney.
    #[test]
    fn ports_and_lands_tile_each_kidney() {
        let g = wide_lands().plate();
        let n = 9;
        let spacing = TAU / n as f64;
        for k in [Kidney::Suction, Kidney::Discharge] {
            let (a2, b2) = g.kidney_span(k);
            let kidney = g.kidney_area(b2 - a2);
            for step in 0..40 {
                let phi = step as f64 * 0.0377;
                let covered: f64 = (0..n)
                    .map(|i| {
                        let phase = wrap(phi + spacing * i as f64);
                        let (a1, b1) = (phase - g.zeta_c / 2.0, phase + g.zeta_c / 2.0);
                        g.overlap(a1, b1, a2, b2) + g.solid_area(phase, spacing, k)
                    })
                    .sum();
                assert!(
                    (covered - kidney).abs() <= 1e-9 * kidney,
                    "{k:?} at {phi}: {covered:e} against {kidney:e}"
                );
            }
        }
    }

    #[test]
    fn areas_match_brute_force() {
        let g = Geometry {
            a45: 0.0,
            h_leak: 0.0,
            ..wide_lands()
        }
        .plate();
        let (k0, k1) = g.kidney_span(Kidney::Suction);
        for phase in [0.45, 0.52, 0.6, 1.5, 2.55, 2.7] {
            let (a, b) = (phase - g.zeta_c / 2.0, phase + g.zeta_c / 2.0);
            let exact = g.area(phase, Kidney::Suction);
            let approx = brute(&g, |r, t| {
                in_kidney(&g, r, t, a, b) && in_kidney(&g, r, t, k0, k1)
            });
            assert!(
                (exact - approx).abs() < 2e-3 * g.port_area(),
                "phase {phase}: {exact} vs {approx}"
            );
        }
        let spacing = TAU / 9.0;
        for phase in [0.2, 0.4, 2.4, 2.6] {
            let (g0, g1) = (phase + g.zeta_c / 2.0, phase + spacing - g.zeta_c / 2.0);
            let exact = g.solid_area(phase, spacing, Kidney::Suction);
            let approx = brute(&g, |r, t| {
                let rel = (t - g0).rem_euclid(TAU);
                rel <= g1 - g0
                    && !in_kidney(&g, r, t, g0 - g.zeta_c, g0)
                    && !in_kidney(&g, r, t, g1, g1 + g.zeta_c)
                    && in_kidney(&g, r, t, k0, k1)
            });
            assert!(
                (exact - approx).abs() < 2e-3 * g.port_area(),
                "solid at {phase}: {exact} vs {approx}"
            );
        }
    }

    #[test]
    fn solid_area_between_ports_inside_a_kidney() {
        let g = wide_lands().plate();
        let spacing = TAU / 9.0;
        // Two ports well inside the suction kidney: the land between them over the
        // kidney is the annular sector between their arcs minus their round ends.
        let phase = PI / 2.0 - spacing / 2.0;
        let land = g.solid_area(phase, spacing, Kidney::Suction);
        let gap = spacing - g.zeta_c;
        let exact = 0.5 * (g.r2 * g.r2 - g.r3 * g.r3) * gap - PI * g.rk().powi(2);
        assert!((land - exact).abs() < 1e-12 * exact, "{land} vs {exact}");
        // Far from the kidney, nothing.
        assert!(g.solid_area(3.0 * PI / 2.0, spacing, Kidney::Suction) < 1e-18);
    }

    /// The lands' shortcuts (wholly beside a kidney, wholly over it with the ports'
    /// round ends apart) give what the pieces give there, to the bit: over the
    /// reference ports and wide lands at three spacings, ports whose round ends
    /// meet, gaps within 1e-12 of where the round ends start to meet and of the
    /// shortcut's margin, and lands whose ends touch a kidney's within a few ulps.
    #[test]
    fn the_lands_shortcuts_are_their_pieces_to_the_bit() {
        let reference = Geometry {
            zeta_c: 19.3f64.to_radians(),
            zeta_2: 22f64.to_radians(),
            l45: 0.003,
            a45: 1e-6,
            ..wide_lands()
        };
        let wide = wide_lands();
        let widest = 2.0 * (wide.rk() / wide.rm()).asin();
        // Which shortcut the land at `phase` takes, having checked its value against
        // the pieces'.
        let check = |g: &Geometry, spacing: f64, k: Kidney, phase: f64| {
            let ends = g.ends();
            let (k0, k1) = g.kidney_span(k);
            let got = g.solid_area(phase, spacing, k);
            let g0 = wrap(phase) + g.zeta_c / 2.0;
            let g1 = g0 + spacing - g.zeta_c;
            let shift = nearest_turns(0.5 * (g0 + g1) - 0.5 * (k0 + k1));
            let (g0, g1) = (g0 - shift, g1 - shift);
            let want = g.land_pieces(g0, g1, k0, k1, ends.discs);
            assert!(
                got.to_bits() == want.to_bits(),
                "{k:?} at {phase:e}, spacing {spacing:e}: {got:e}, not {want:e}"
            );
            let beside = g1 <= k0 || g0 >= k1;
            let over = g0 >= k0 && g1 <= k1 && (g1 - g0) / 2.0 > ends.apart;
            (usize::from(beside), usize::from(over))
        };
        let (mut beside, mut over) = (0, 0);
        let mut cases = vec![
            (reference, TAU / 9.0),
            (wide, TAU / 9.0),
            (wide, TAU / 7.0),
            (wide, wide.zeta_c + 0.1),
            (wide, wide.zeta_c + 0.95 * widest),
        ];
        for width in [widest, 2.0 * wide.ends().apart] {
            for f in [1.0 - 1e-12, 1.0, 1.0 + 1e-12] {
                cases.push((wide, wide.zeta_c + width * f));
            }
        }
        for (g, spacing) in cases {
            for k in [Kidney::Suction, Kidney::Discharge] {
                for n in -30_000..30_000 {
                    let (b, o) = check(&g, spacing, k, n as f64 * 7.3e-4);
                    (beside, over) = (beside + b, over + o);
                }
                // The land's ends on the kidney's ends, to within a few ulps.
                let (k0, k1) = g.kidney_span(k);
                let width = spacing - g.zeta_c;
                for touch in [k1 - g.zeta_c / 2.0, k0 - width - g.zeta_c / 2.0] {
                    let mut phase = touch;
                    for _ in 0..8 {
                        phase = phase.next_down();
                    }
                    for _ in 0..16 {
                        check(&g, spacing, k, phase);
                        phase = phase.next_up();
                    }
                }
            }
        }
        // Where the land's width is its round ends' widest widening, to within 300
        // ulps, and an end of it touches the kidney's: the pieces' midpoints sit within
        // an ulp of a cut, and the general case's round-off once left a land of
        // −4.5e-21 there (now clamped at zero).
        let k1 = wide.kidney_span(Kidney::Suction).1;
        let mut spacing = wide.zeta_c + widest;
        for _ in 0..300 {
            spacing = spacing.next_down();
        }
        for _ in 0..600 {
            let mut phase = k1 - wide.zeta_c / 2.0;
            for _ in 0..4 {
                phase = phase.next_down();
            }
            for _ in 0..9 {
                let (b, _) = check(&wide, spacing, Kidney::Suction, phase);
                beside += b;
                phase = phase.next_up();
            }
            spacing = spacing.next_up();
        }
        assert!(
            beside > 100_000 && over > 100_000,
            "{beside} beside, {over} over"
        );
    }

    #[test]
    fn the_plate_s_solid_areas_are_the_geometry_s_to_the_bit() {
        let g = wide_lands();
        let plate = g.plate();
        let spacing = TAU / 9.0;
        for k in [Kidney::Suction, Kidney::Discharge] {
            for n in -20_000..20_000 {
                let phase = n as f64 * 1e-3;
                let (got, want) = (
                    plate.solid_area(phase, spacing, k),
                    g.solid_area(phase, spacing, k),
                );
                assert!(
                    got.to_bits() == want.to_bits(),
                    "{k:?} at {phase}: {got:e}, not {want:e}"
                );
            }
        }
    }
}
