//! Plots as SVG and PNG, drawn with plotters and an embedded font (DejaVu Sans), so
//! no system library is needed: time histories, harmonic spectra, source
//! contributions, harmonics against yoke angle, and Campbell diagrams.
//!
//! Every plot is a [`Figure`] drawn once per backend; [`Figure::svg`] and
//! [`Figure::png`] give the bytes, [`Figure::write`] writes both beside the data.

use crate::error::Error;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Width and height of every figure, in pixels.
pub const SIZE: (u32, u32) = (1000, 600);

const FONT: &str = "sans-serif";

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
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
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
        }?;
        root.present().map_err(err)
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
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(err)?;
        let visible = |y: f64| {
            if self.log_y.is_some() {
                y.abs().max(base)
            } else {
                y
            }
        };
        for (k, s) in self.series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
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
            // A map's colours are its own legend (the title gives their scale).
            if !matches!(s.mark, Mark::Cell { .. }) {
                legend.label(&s.name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
            }
        }
        if self
            .series
            .iter()
            .any(|s| !matches!(s.mark, Mark::Cell { .. }))
        {
            chart
                .configure_series_labels()
                .label_font((FONT, 16))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<String, Error> {
        register_font();
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
            self.draw(&root).map_err(|message| self.failed(message))?;
        }
        Ok(text)
    }

    /// The figure as a PNG image.
    pub fn png(&self) -> Result<Vec<u8>, Error> {
        register_font();
        let (w, h) = SIZE;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            self.draw(&root).map_err(|message| self.failed(message))?;
        }
        let mut bytes = Vec::new();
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
                .write_image_data(&rgb)
                .map_err(|e| self.failed(e.to_string()))?;
        }
        Ok(bytes)
    }

    fn failed(&self, message: String) -> Error {
        Error::Plot {
            title: self.title.clone(),
            message,
        }
    }

    /// Writes `DIR/NAME.svg` and `DIR/NAME.png`, each atomically.
    ///
    /// # Errors
    /// A plot that cannot be drawn, or a file that cannot be written.
    pub fn write(&self, dir: &Path, name: &str) -> Result<(), Error> {
        let svg = self.svg()?;
        let png = self.png()?;
        crate::io::output::write_to(Some(&dir.join(format!("{name}.svg"))), |w| {
            w.write_all(svg.as_bytes())
        })?;
        crate::io::output::write_to(Some(&dir.join(format!("{name}.png"))), |w| {
            w.write_all(&png)
        })
    }
}
