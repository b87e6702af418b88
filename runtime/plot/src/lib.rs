//! Plots as SVG and PNG, drawn with plotters and an embedded font (DejaVu Sans), so
//! no system library is needed: time histories, harmonic spectra, source
//! contributions, harmonics against yoke angle, and Campbell diagrams.
//!
//! Every plot is a [`Figure`] drawn once per backend; [`Figure::svg`] and
//! [`Figure::png`] give the bytes.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::cell::RefCell;

/// Width and height of a figure of one chart, in pixels.
pub const SIZE: (u32, u32) = (1000, 600);

/// Height of each panel of a figure of several, in pixels.
const PANEL_HEIGHT: u32 = 330;

/// Width of the strip right of a chart that holds its legend or colour bar.
const LEGEND_WIDTH: u32 = 230;

/// The colours series take, in order: Okabe and Ito's colour-blind-safe set (Okabe
/// and Ito, "Color Universal Design", 2008) without its yellow, which is faint on
/// white, with Tol's wine and olive for a ninth source; ordered so that neighbours
/// differ in lightness as well as hue, and so stay apart printed in grey.
pub const PALETTE: [RGBColor; 9] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x00, 0x00),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0x88, 0x22, 0x55),
    RGBColor(0x99, 0x99, 0x33),
];

/// A figure that could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("the plot `{title}` could not be drawn: {message}")]
pub struct DrawError {
    /// The figure's title.
    pub title: String,
    /// The drawing backend's or the PNG encoder's error.
    pub message: String,
}

const FONT: &str = "sans-serif";

/// The mesh's fine and bold lines, opaque: within one level of the greys that
/// plotters' default (black at a tenth of opacity for every line, a fifth more for
/// the bold ones drawn over them) blends on the white background, whose runs of
/// eight pixels round to 230 and 184 and its single pixels to 231 and 185. A bitmap
/// fills an opaque line and blends a translucent one pixel by pixel, which was an
/// eighth of drawing and encoding a figure. Where two lines cross the grey is now
/// lighter, and a vertical line reaches its two end pixels, which the blend left out.
const LIGHT_MESH: RGBColor = RGBColor(231, 231, 231);
const BOLD_MESH: RGBColor = RGBColor(185, 185, 185);

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A line through the points in order.
    Line,
    /// A vertical stem from zero to each point (a spectrum's lines).
    Stem,
    /// A circle at each point whose radius is the third value, in pixels.
    Bubble,
    /// A bar of this width at each point, from its third value up to its second: a
    /// distribution's spread.
    Band {
        /// The bar's width, in the x axis's unit.
        width: f64,
    },
    /// A filled cell of this width and height centred on each point, coloured by
    /// the third value from 0 (dark) to 1 (bright): a spectrogram's.
    Cell {
        /// The cell's width, in the x axis's unit.
        width: f64,
        /// The cell's height, in the y axis's unit.
        height: f64,
    },
}

/// A dark-to-bright colour map for [`Mark::Cell`]: navy, blue, teal, yellow, red.
fn heat(v: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [8.0, 16.0, 64.0]),
        (0.3, [30.0, 80.0, 200.0]),
        (0.55, [40.0, 180.0, 160.0]),
        (0.8, [240.0, 220.0, 60.0]),
        (1.0, [200.0, 30.0, 20.0]),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .iter()
        .rposition(|s| s.0 <= v)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let u = (v - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + u * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// A named set of points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Its label in the legend; a [`Mark::Cell`] series has none.
    pub name: String,
    /// `(x, y, z)`: `z` is the radius for [`Mark::Bubble`], the bar's lower end for
    /// [`Mark::Band`], the colour from 0 to 1 for [`Mark::Cell`], unused otherwise.
    pub points: Vec<(f64, f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
}

impl Series {
    /// A series of `(x, y)` points, their third value 0.
    pub fn new(name: impl Into<String>, mark: Mark, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points: points.into_iter().map(|(x, y)| (x, y, 0.0)).collect(),
            mark,
        }
    }
}

/// One chart: a title, labelled axes with units, and its series with a legend.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The title above the chart; it also names the plot in an error.
    pub title: String,
    /// The x axis's label, with its unit.
    pub x_label: String,
    /// The y axis's label, with its unit.
    pub y_label: String,
    /// The series, drawn in order, each in its own colour.
    pub series: Vec<Series>,
    /// A logarithmic y axis over this many decades below the largest value, for
    /// lines whose sizes differ by orders (the sources' shares); linear if `None`.
    pub log_y: Option<u32>,
    /// Whether the x axis counts (shaft orders): its ticks are whole numbers.
    pub integer_x: bool,
    /// For a map ([`Mark::Cell`]): the values at colour 0 and at colour 1, and their
    /// unit, which a colour bar beside it shows.
    pub colour_scale: Option<(f64, f64, String)>,
    /// Small multiples: charts drawn one above the other under this figure's title,
    /// in place of its own series.
    pub panels: Vec<Figure>,
}

impl Figure {
    /// A chart of these series, with a linear y axis, no colour bar and no panels.
    pub fn new(title: String, x_label: String, y_label: String, series: Vec<Series>) -> Figure {
        Figure {
            title,
            x_label,
            y_label,
            series,
            log_y: None,
            integer_x: false,
            colour_scale: None,
            panels: Vec::new(),
        }
    }

    /// Its size in pixels: one chart's, or a panel's height for each panel.
    pub fn size(&self) -> (u32, u32) {
        if self.panels.is_empty() {
            SIZE
        } else {
            (SIZE.0, 60 + PANEL_HEIGHT * self.panels.len() as u32)
        }
    }
}

/// A count's tick label: a whole number, and nothing for a tick between two.
fn count_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{:.0}", x.round())
    } else {
        String::new()
    }
}

/// The range a set of values spans, padded, and never empty.
fn span(values: impl Iterator<Item = f64>, from_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if from_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

impl Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.paint(root)?;
        root.present().map_err(|e| e.to_string())
    }

    /// Draws the figure into `root`, which the caller presents.
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        if !self.panels.is_empty() {
            let inner = root.titled(&self.title, (FONT, 26)).map_err(err)?;
            for (panel, area) in self
                .panels
                .iter()
                .zip(inner.split_evenly((self.panels.len(), 1)))
            {
                panel.paint(&area)?;
            }
            return Ok(());
        }
        // The legend (or a map's colour bar) stands beside the chart, off its data.
        let (w, _) = root.dim_in_pixel();
        let (root, strip) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        self.draw_strip(&strip).map_err(err)?;
        let root = &root;
        let stems = self.series.iter().any(|s| s.mark == Mark::Stem);
        let xs = span(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
            false,
        );
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, (FONT, 26))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(90);
        if let Some(decades) = self.log_y {
            // The largest value and `decades` below it; stems rise from the floor.
            let top = self
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
                .filter(|v| v.is_finite() && *v > 0.0)
                .fold(0.0_f64, f64::max);
            let top = if top > 0.0 { top * 1.5 } else { 1.0 };
            let floor = top * 10f64.powi(-(decades as i32));
            let chart = builder
                .build_cartesian_2d(xs.0..xs.1, (floor..top).log_scale())
                .map_err(err)?;
            self.draw_in(chart, floor)
        } else {
            let ys = span(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
                stems,
            );
            let chart = builder
                .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
                .map_err(err)?;
            self.draw_in(chart, 0.0)
        }
    }

    /// Draws the series on a chart whose y axis is linear or logarithmic; stems
    /// rise from `base`.
    fn draw_in<'a, DB: DrawingBackend + 'a, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
        base: f64,
    ) -> Result<(), String>
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .light_line_style(LIGHT_MESH)
            .bold_line_style(BOLD_MESH)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18));
        if self.integer_x {
            mesh.x_label_formatter(&count_label);
        }
        mesh.draw().map_err(err)?;
        let visible = |y: f64| {
            if self.log_y.is_some() {
                y.abs().max(base)
            } else {
                y
            }
        };
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()].to_rgba();
            let style = ShapeStyle::from(color).stroke_width(2);
            let legend = match s.mark {
                Mark::Line => chart
                    .draw_series(LineSeries::new(
                        s.points.iter().map(|p| (p.0, visible(p.1))),
                        style,
                    ))
                    .map_err(err)?,
                Mark::Stem => chart
                    .draw_series(s.points.iter().map(|p| {
                        PathElement::new(
                            vec![(p.0, base), (p.0, visible(p.1))],
                            style.stroke_width(4),
                        )
                    }))
                    .map_err(err)?,
                Mark::Bubble => chart
                    .draw_series(s.points.iter().map(|p| {
                        Circle::new((p.0, visible(p.1)), p.2.max(1.0) as i32, style.filled())
                    }))
                    .map_err(err)?,
                Mark::Band { width } => chart
                    .draw_series(s.points.iter().map(|p| {
                        let w = 0.5 * width;
                        Rectangle::new(
                            [(p.0 - w, visible(p.2)), (p.0 + w, visible(p.1))],
                            color.mix(0.6).filled(),
                        )
                    }))
                    .map_err(err)?,
                Mark::Cell { width, height } => chart
                    .draw_series(s.points.iter().map(|p| {
                        let (w, h) = (0.5 * width, 0.5 * height);
                        Rectangle::new([(p.0 - w, p.1 - h), (p.0 + w, p.1 + h)], heat(p.2).filled())
                    }))
                    .map_err(err)?,
            };
            let _ = legend;
        }
        Ok(())
    }

    /// The strip beside the chart: each series' colour and name, or a map's colour
    /// bar from its scale's low end (bottom) to its high end (top).
    fn draw_strip<DB: DrawingBackend>(
        &self,
        strip: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let font = (FONT, 15).into_font();
        let mut y = 40;
        for (k, s) in self.series.iter().enumerate() {
            if matches!(s.mark, Mark::Cell { .. }) {
                continue;
            }
            let color = PALETTE[k % PALETTE.len()];
            strip.draw(&PathElement::new(
                vec![(8, y + 8), (34, y + 8)],
                color.stroke_width(4),
            ))?;
            strip.draw(&Text::new(s.name.clone(), (42, y), font.clone()))?;
            y += 24;
        }
        if let Some((lo, hi, unit)) = &self.colour_scale {
            let (top, bottom) = (60, 500);
            let steps = 100;
            for i in 0..steps {
                let v = 1.0 - (i as f64 + 0.5) / steps as f64;
                let y0 = top + (bottom - top) * i / steps;
                let y1 = top + (bottom - top) * (i + 1) / steps;
                strip.draw(&Rectangle::new([(20, y0), (50, y1 + 1)], heat(v).filled()))?;
            }
            strip.draw(&Rectangle::new(
                [(20, top), (50, bottom)],
                BLACK.stroke_width(1),
            ))?;
            strip.draw(&Text::new(
                format!("{hi} {unit}"),
                (58, top - 8),
                font.clone(),
            ))?;
            strip.draw(&Text::new(format!("{lo} {unit}"), (58, bottom - 8), font))?;
        }
        Ok(())
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<String, DrawError> {
        let mut text = String::new();
        self.svg_into(&mut text)?;
        Ok(text)
    }

    /// The figure as an SVG document, handed to `read` from a buffer this thread
    /// keeps from one figure to the next, as it keeps the pixels of [`Figure::png`]:
    /// a fresh string grows through memory the kernel clears first (a whole braking
    /// event's spectrograms are 3.4 MB each).
    pub fn with_svg<R>(&self, read: impl FnOnce(&str) -> R) -> Result<R, DrawError> {
        thread_local! {
            static TEXT: RefCell<String> = const { RefCell::new(String::new()) };
        }
        // Taken out while in use, as the pixels are.
        let mut text = TEXT.take();
        let out = self.svg_into(&mut text).map(|()| read(&text));
        TEXT.set(text);
        out
    }

    /// The figure as an SVG document in `text`, which is cleared first.
    fn svg_into(&self, text: &mut String) -> Result<(), DrawError> {
        register_font();
        text.clear();
        let root = SVGBackend::with_string(text, self.size()).into_drawing_area();
        self.draw(&root).map_err(|message| self.failed(message))
    }

    /// The figure as a PNG image.
    pub fn png(&self) -> Result<Vec<u8>, DrawError> {
        register_font();
        let (w, h) = self.size();
        with_pixels((w * h * 3) as usize, |rgb| self.encode(rgb, w, h))
    }

    /// Draws the figure into `rgb` (every pixel: the background first) and encodes it.
    fn encode(&self, rgb: &mut [u8], w: u32, h: u32) -> Result<Vec<u8>, DrawError> {
        {
            let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
            self.draw(&root).map_err(|message| self.failed(message))?;
        }
        // A plot's PNG is an eighth of its pixels' bytes or less.
        let mut bytes = Vec::with_capacity(rgb.len() / 8);
        {
            let mut enc = png::Encoder::new(&mut bytes, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            // Plots are large flat areas and thin lines: the Paeth filter makes
            // them a twentieth of the default's size (27 kB instead of 540 kB).
            enc.set_filter(png::FilterType::Paeth);
            // The fast deflate level: the 42 PNGs of a run take about a tenth more
            // room (6.9 MB against 6.2 MB) and much less time to encode.
            enc.set_compression(png::Compression::Fast);
            let mut writer = enc.write_header().map_err(|e| self.failed(e.to_string()))?;
            writer
                .write_image_data(rgb)
                .map_err(|e| self.failed(e.to_string()))?;
        }
        Ok(bytes)
    }

    fn failed(&self, message: String) -> DrawError {
        DrawError {
            title: self.title.clone(),
            message,
        }
    }
}

/// Hands `draw` a buffer of `len` bytes, this thread's own, kept from one figure to
/// the next: a run draws some forty figures of 1.8 MB each, and memory a process
/// touches for the first time the kernel has to clear (a fresh buffer per figure
/// cost the 1 s case with defaults 0.12 s of system time, of its 2 s of CPU). What
/// it held before is drawn over.
fn with_pixels<R>(len: usize, draw: impl FnOnce(&mut [u8]) -> R) -> R {
    thread_local! {
        static PIXELS: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    }
    // Taken out while in use: a figure drawn in the meantime on this thread (were
    // drawing ever to wait on other cores' work) would start from an empty buffer.
    let mut pixels = PIXELS.take();
    pixels.resize(len, 0);
    let out = draw(&mut pixels);
    PIXELS.set(pixels);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sRGB to linear light.
    fn linear(c: u8) -> f64 {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    /// CIE L*a*b* (D65) and relative luminance Y.
    fn lab(c: RGBColor) -> ([f64; 3], f64) {
        let (r, g, b) = (linear(c.0), linear(c.1), linear(c.2));
        let x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
        let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        let z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
        let f = |t: f64| {
            if t > 216.0 / 24389.0 {
                t.cbrt()
            } else {
                (24389.0 / 27.0 * t + 16.0) / 116.0
            }
        };
        let (fx, fy, fz) = (f(x / 0.95047), f(y), f(z / 1.08883));
        ([116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)], y)
    }

    /// Every two colours differ by at least 25 in CIE76 ΔE (well past "clearly
    /// different", about 10); series drawn next to each other differ by at least 12
    /// in lightness, so that they stay apart in grey; and every colour stands out
    /// from the white background by a contrast of 2:1 or more.
    #[test]
    fn the_palette_stays_distinct_in_colour_and_in_grey() {
        let labs: Vec<([f64; 3], f64)> = PALETTE.iter().map(|&c| lab(c)).collect();
        for (i, a) in labs.iter().enumerate() {
            for (j, b) in labs.iter().enumerate().skip(i + 1) {
                let de = (0..3)
                    .map(|k| (a.0[k] - b.0[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(de >= 25.0, "colours {i} and {j}: ΔE {de:.1}");
            }
            let next = &labs[(i + 1) % labs.len()];
            let dl = (a.0[0] - next.0[0]).abs();
            assert!(dl >= 12.0, "colours {i} and the next: ΔL* {dl:.1}");
            let contrast = 1.05 / (a.1 + 0.05);
            assert!(contrast >= 2.0, "colour {i} on white: {contrast:.2}:1");
        }
    }

    /// A count's axis labels whole numbers only, and a figure of panels is as tall
    /// as its panels.
    #[test]
    fn panels_stack_and_counts_have_whole_ticks() {
        let chart = |title: &str| {
            let mut f = Figure::new(
                title.into(),
                "shaft order".into(),
                "amplitude".into(),
                vec![Series::new(
                    "a",
                    Mark::Stem,
                    vec![(1.0, 2.0), (2.0, 1.0), (3.0, 4.0)],
                )],
            );
            f.integer_x = true;
            f
        };
        assert_eq!(count_label(&2.0), "2");
        assert_eq!(count_label(&(3.0 - 1e-12)), "3");
        assert_eq!(count_label(&2.5), "");
        let svg = chart("one").svg().unwrap();
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| t.split('>').nth(1))
            .map(|t| t.split("</text").next().unwrap_or_default().trim())
            .collect();
        assert!(texts.contains(&"2") && texts.contains(&"3"), "{texts:?}");
        let stacked = Figure {
            panels: vec![chart("a"), chart("b"), chart("c")],
            ..Figure::new("three".into(), String::new(), String::new(), Vec::new())
        };
        assert_eq!(stacked.size(), (SIZE.0, 60 + 3 * PANEL_HEIGHT));
        assert!(stacked.png().is_ok());
    }

    /// A figure's PNG does not depend on what the thread drew before it into the
    /// pixels it keeps: a taller figure of other marks first, then a short one, is
    /// the short one's image as a thread that drew nothing else draws it. A figure's
    /// SVG written into a buffer that held another is its own too.
    #[test]
    fn a_figure_is_drawn_over_whatever_came_before() {
        let line = Figure::new(
            "line".into(),
            "t".into(),
            "y".into(),
            vec![Series::new("a", Mark::Line, vec![(0.0, 0.0), (1.0, 1.0)])],
        );
        let bubbles = Figure {
            panels: vec![
                Figure::new(
                    "dots".into(),
                    "x".into(),
                    "y".into(),
                    vec![Series {
                        name: "b".into(),
                        points: (0..50).map(|k| (k as f64, (k * k) as f64, 9.0)).collect(),
                        mark: Mark::Bubble,
                    }],
                );
                3
            ],
            ..Figure::new("dots".into(), String::new(), String::new(), Vec::new())
        };
        let alone = std::thread::spawn({
            let line = line.clone();
            move || line.png().unwrap()
        })
        .join()
        .unwrap();
        assert!(bubbles.png().unwrap() != alone);
        assert_eq!(line.png().unwrap(), alone);
        // Likewise a figure's SVG in a buffer that held a larger one, or other text.
        let mut text = String::from("stale");
        for f in [&line, &bubbles, &line] {
            f.svg_into(&mut text).unwrap();
            assert_eq!(text, f.svg().unwrap());
            assert_eq!(f.with_svg(str::to_string).unwrap(), f.svg().unwrap());
        }
    }
}
