//! SVG line charts for ride-dynamics results.
//!
//! Everything is drawn with plotters' SVG backend, which writes text as
//! `<text>` elements: no font files are needed here, the viewer picks a
//! `sans-serif` face. plotters can only estimate text widths for such
//! output, so the layout below sizes label areas from character counts with
//! some slack rather than trusting exact metrics.

use std::cell::RefCell;
use std::ops::Range;
use std::path::Path;

use anyhow::{bail, Context, Result};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
// `BackendStyle` is named by path, not imported: in scope, its `stroke_width` would
// shadow plotters' `Color`'s.
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};

/// One line on a chart.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend text; unused when the panel holds only this series.
    pub label: String,
    /// Abscissae, same length as `y`.
    pub x: &'a [f64],
    /// Ordinates, same length as `x`.
    pub y: &'a [f64],
    /// `false`: line only; `true`: line with a circle at every (drawn) point,
    /// for sparse data such as peak values or measured points.
    pub markers: bool,
}

impl<'a> Series<'a> {
    /// A plain line.
    pub fn line(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            markers: false,
        }
    }

    /// A line with circle markers at the data points.
    // Markers serve measured-against-fitted charts (damper rig records).
    #[allow(dead_code)]
    pub fn points(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            markers: true,
        }
    }
}

/// One panel (sub-plot) of a figure: shares the figure's x axis label.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Caption above the panel; may be empty.
    pub title: String,
    /// Y axis label, with its unit, e.g. `"bounce z [mm]"`.
    pub y_label: String,
    /// The lines drawn in this panel.
    pub series: Vec<Series<'a>>,
}

impl<'a> Panel<'a> {
    /// A panel from its parts.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>, series: Vec<Series<'a>>) -> Self {
        Panel {
            title: title.into(),
            y_label: y_label.into(),
            series,
        }
    }
}

/// Every drawing here goes to an in-memory SVG.
type Area<'b> = DrawingArea<Svg<'b>, Shift>;

/// plotters' SVG backend, with the vertices of every line and polygon written aside.
///
/// plotters formats each vertex with `write!` and then escapes the attribute character
/// by character: about 1000 instructions a vertex, most of the default run's plotting
/// (33 000 vertices). Here each path is drawn with no vertices, which writes the same
/// element with an empty `points=""`, and its vertices are formatted beside it in the
/// text plotters writes for them; [`splice_points`] then puts them in their places. The
/// SVG is the same to the byte (`the_vertices_written_aside_are_plotters_own_text`).
struct Svg<'b> {
    inner: SVGBackend<'b>,
    /// The vertices' text of each path in drawing order; `None`: drawn by plotters.
    aside: Option<&'b RefCell<Vec<String>>>,
}

/// The marker plotters writes for a path drawn with no vertices.
const NO_POINTS: &str = "points=\"\"";

impl Svg<'_> {
    /// Keeps `path`'s vertices as plotters would write them ("x,y " each), for the caller
    /// to draw the element with none; `false` if plotters draws it (no aside, or an
    /// invisible style, for which it writes nothing). An empty path is kept too: plotters
    /// writes its `points=""` as well, and each one must have its text.
    fn set_aside<S: plotters_backend::BackendStyle>(
        &self,
        path: impl IntoIterator<Item = BackendCoord>,
        style: &S,
    ) -> bool {
        let Some(aside) = self.aside else {
            return false;
        };
        if style.color().alpha == 0.0 {
            return false;
        }
        let mut text = String::new();
        let mut digits = itoa::Buffer::new();
        for (x, y) in path {
            text.push_str(digits.format(x));
            text.push(',');
            text.push_str(digits.format(y));
            text.push(' ');
        }
        aside.borrow_mut().push(text);
        true
    }
}

/// The SVG with each `points=""` given the vertices set aside for it, in order.
fn splice_points(svg: &str, aside: &[String]) -> Result<String> {
    let mut out = String::with_capacity(svg.len() + aside.iter().map(String::len).sum::<usize>());
    let mut rest = svg;
    let mut paths = aside.iter();
    while let Some(at) = rest.find(NO_POINTS) {
        // Text and attribute values have their quotes escaped: only a path writes this.
        let points = paths
            .next()
            .context("the SVG has more vertex lists than its paths set aside")?;
        let open = at + NO_POINTS.len() - 1;
        out.push_str(&rest[..open]);
        out.push_str(points);
        rest = &rest[open..];
    }
    if paths.next().is_some() {
        bail!("the SVG has fewer vertex lists than its paths set aside");
    }
    out.push_str(rest);
    Ok(out)
}

impl DrawingBackend for Svg<'_> {
    type ErrorType = <SVGBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let mut path = path.into_iter();
        if self.set_aside(&mut path, style) {
            return self.inner.draw_path(std::iter::empty(), style);
        }
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let mut vert = vert.into_iter();
        if self.set_aside(&mut vert, style) {
            return self.inner.fill_polygon(std::iter::empty(), style);
        }
        self.inner.fill_polygon(vert, style)
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_text(text, style, pos)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.inner.estimate_text_size(text, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }
}

/// Drawing happens at this multiple of the displayed size: plotters rounds
/// every coordinate to a whole device pixel, and at 1:1 gently sloping
/// curves show visible stair steps. The SVG keeps its 900 px display width.
const S: u32 = 2;
const SF: f64 = S as f64;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 300;
const TITLE_HEIGHT: u32 = 40;
const X_DESC_HEIGHT: u32 = 34;
const FONT: &str = "sans-serif";
// Display sizes; plotters divides them by 1.24 when it writes font-size.
const TITLE_SIZE: f64 = 22.0;
const CAPTION_SIZE: f64 = 18.0;
const DESC_SIZE: f64 = 17.0;
const TICK_SIZE: f64 = 15.0;
const LEGEND_SIZE: f64 = 15.0;
const LINE_WIDTH: u32 = 2;
const MARKER_RADIUS: u32 = 4;
const MARGIN_LEFT: u32 = 10;
const MARGIN_RIGHT: u32 = 24;
const X_TICK_AREA: u32 = 30;
/// Room between the plot frame and a legend placed beside it.
const LEGEND_GAP: u32 = 12;
/// Above this many finite points a series is reduced before drawing: the SVG
/// would otherwise carry far more vertices than the ~800 px plot can show.
const MAX_DRAWN_POINTS: usize = 4000;
/// Index buckets for the reduction: more than the plot is wide in device
/// pixels, so that each pixel column still gets its own extremes.
const DOWNSAMPLE_BUCKETS: usize = 1000;

/// matplotlib's "tab10": distinct on white and familiar from engineering
/// plots; six wheels fit without repeating.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const GRID: RGBColor = RGBColor(222, 222, 222);
const TEXT: RGBColor = RGBColor(30, 30, 30);

/// Writes an SVG figure with the panels stacked vertically (one panel = an
/// ordinary chart) and a common x label. The figure is 900 px wide, each
/// panel about 300 px high; all panels share one x range so that their time
/// axes line up.
pub fn write_panels(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<()> {
    write_figure(path, title, x_label, panels, false)
}

/// As [`write_panels`] with a logarithmic x axis (Bode plots): x values must be > 0.
pub fn write_panels_log_x(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<()> {
    // Drawn on log10(x), labelled with x itself.
    let logs: Vec<Vec<Vec<f64>>> = panels
        .iter()
        .map(|p| {
            p.series
                .iter()
                .map(|s| s.x.iter().map(|v| v.log10()).collect())
                .collect()
        })
        .collect();
    let log_panels: Vec<Panel> = panels
        .iter()
        .zip(&logs)
        .map(|(p, xs)| Panel {
            title: p.title.clone(),
            y_label: p.y_label.clone(),
            series: p
                .series
                .iter()
                .zip(xs)
                .map(|(s, x)| Series {
                    label: s.label.clone(),
                    x,
                    y: s.y,
                    markers: s.markers,
                })
                .collect(),
        })
        .collect();
    write_figure(path, title, x_label, &log_panels, true)
}

fn write_figure(path: &Path, title: &str, x_label: &str, panels: &[Panel], log_x: bool) -> Result<()> {
    let svg = render_panels(title, x_label, panels, log_x)
        .with_context(|| format!("cannot draw chart '{}' for {}", title, path.display()))?;
    // Rendered to memory first so a drawing error never leaves a half-written
    // file behind.
    // plotters escapes markup but passes control characters (from a vehicle's name) through.
    let svg = crate::report::legal_markup(&svg);
    std::fs::write(path, svg.as_bytes())
        .with_context(|| format!("cannot write chart '{}' to {}", title, path.display()))
}

/// Convenience: a figure with one panel.
pub fn write_chart(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<()> {
    let panel = Panel {
        title: String::new(),
        y_label: y_label.to_owned(),
        series: series.to_vec(),
    };
    write_panels(path, title, x_label, std::slice::from_ref(&panel))
}

/// A series reduced to what gets drawn.
struct Prepared<'p> {
    label: &'p str,
    markers: bool,
    color: RGBColor,
    /// Runs of finite points: a NaN leaves a visible gap instead of a line
    /// bridging it.
    segments: Vec<Vec<(f64, f64)>>,
}

/// Tick positions and labels for one axis.
struct Ticks {
    count: usize,
    step: f64,
    longest: usize,
}

fn render_panels(title: &str, x_label: &str, panels: &[Panel], log_x: bool) -> Result<String> {
    let aside = RefCell::new(Vec::new());
    let svg = render_panels_to(title, x_label, panels, log_x, Some(&aside))?;
    splice_points(&svg, &aside.into_inner())
}

/// The figure as plotters draws it; with `aside`, its paths' vertices are kept there
/// and the SVG has an empty `points=""` in their places.
fn render_panels_to(
    title: &str,
    x_label: &str,
    panels: &[Panel],
    log_x: bool,
    aside: Option<&RefCell<Vec<String>>>,
) -> Result<String> {
    if panels.is_empty() {
        bail!("no panels to draw");
    }
    let prepared = panels
        .iter()
        .enumerate()
        .map(|(i, p)| prepare_panel(i, p))
        .collect::<Result<Vec<_>>>()?;

    let all = || {
        prepared
            .iter()
            .flatten()
            .flat_map(|s| s.segments.iter().flatten())
    };
    let x_range = padded_range(all().map(|p| p.0)).context("no finite x values")?;
    let y_ranges = prepared
        .iter()
        .map(|series| {
            let ys = series
                .iter()
                .flat_map(|s| s.segments.iter().flatten())
                .map(|p| p.1);
            padded_range(ys).context("no finite y values")
        })
        .collect::<Result<Vec<_>>>()?;

    // From here on all sizes are device pixels (display pixels times S).
    let y_ticks: Vec<Ticks> = y_ranges.iter().map(|r| ticks(r, 8)).collect();
    // One y label area for all panels keeps the plot frames aligned.
    let y_tick_px = y_ticks
        .iter()
        .map(|t| text_width(t.longest, TICK_SIZE))
        .max()
        .unwrap_or(0);
    let y_area = y_tick_px + 14 * S + (DESC_SIZE * SF / 1.24 * 1.6) as u32;
    let legend_w = prepared
        .iter()
        .filter(|p| p.len() > 1)
        .flat_map(|p| p.iter().map(|s| s.label.chars().count()))
        .max()
        .map(|chars| (text_width(chars, LEGEND_SIZE) + 52 * S).clamp(90 * S, 280 * S));
    let width = WIDTH * S;
    let right = legend_w.map_or(MARGIN_RIGHT * S, |w| w + LEGEND_GAP * S);
    let plot_w = width - MARGIN_LEFT * S - y_area - right;
    let x_ticks = fitting_x_ticks(&x_range, plot_w);

    let title_h = S * if title.is_empty() { 8 } else { TITLE_HEIGHT };
    let panels_h = PANEL_HEIGHT * S * panels.len() as u32;
    let height = title_h + panels_h + X_DESC_HEIGHT * S;
    let mut svg = String::new();
    {
        let root = Svg {
            inner: SVGBackend::with_string(&mut svg, (width, height)),
            aside,
        }
        .into_drawing_area();
        root.fill(&WHITE)?;
        if !title.is_empty() {
            let style = font(TITLE_SIZE)
                .style(FontStyle::Bold)
                .color(&TEXT)
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw(&Text::new(
                title,
                (width as i32 / 2, (title_h / 2 + 2 * S) as i32),
                style,
            ))?;
        }
        let (_, body) = root.split_vertically(title_h);
        let (body, footer) = body.split_vertically(panels_h);
        let areas = body.split_evenly((panels.len(), 1));

        let mut plot_px: Option<(Range<i32>, Range<i32>)> = None;
        for (i, area) in areas.iter().enumerate() {
            let (chart_area, legend_area) = match legend_w {
                Some(w) => {
                    let (a, b) = area.split_horizontally(width - w - LEGEND_GAP * S);
                    (a, Some(b))
                }
                None => (area.clone(), None),
            };
            let layout = Layout {
                x_range: &x_range,
                y_range: &y_ranges[i],
                x_ticks: &x_ticks,
                y_ticks: &y_ticks[i],
                y_area,
                margin_right: if legend_w.is_some() { 0 } else { MARGIN_RIGHT * S },
                log_x,
            };
            let px = draw_panel(&chart_area, &panels[i], &prepared[i], &layout)?;
            if let (Some(la), true) = (legend_area, prepared[i].len() > 1) {
                draw_legend(&root, &la, &prepared[i], px.1.start)?;
            }
            plot_px = Some(px);
        }

        if let (Some((xs, _)), false) = (plot_px, x_label.is_empty()) {
            let style = font(DESC_SIZE)
                .color(&TEXT)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let (_, fy) = footer.get_pixel_range();
            let centre = (xs.start + xs.end) / 2;
            let y = fy.start + ((X_DESC_HEIGHT / 2 - 4) * S) as i32;
            root.draw(&Text::new(x_label, (centre, y), style))?;
        }
        root.present()?;
    }
    Ok(display_size(&svg, width, height))
}

/// Shows the oversampled canvas at its display size; the viewBox plotters
/// wrote keeps the drawing coordinates.
fn display_size(svg: &str, width: u32, height: u32) -> String {
    let device = format!("<svg width=\"{width}\" height=\"{height}\"");
    let display = format!("<svg width=\"{}\" height=\"{}\"", width / S, height / S);
    svg.replacen(&device, &display, 1)
}

/// A font at a display size, scaled to the canvas.
fn font(size: f64) -> FontDesc<'static> {
    (FONT, size * SF).into_font()
}

/// What one panel needs to know about the figure around it.
struct Layout<'l> {
    x_range: &'l Range<f64>,
    y_range: &'l Range<f64>,
    x_ticks: &'l Ticks,
    y_ticks: &'l Ticks,
    y_area: u32,
    margin_right: u32,
    /// x values are log10 of what the labels show.
    log_x: bool,
}

fn prepare_panel<'p>(index: usize, panel: &'p Panel) -> Result<Vec<Prepared<'p>>> {
    let name = if panel.title.is_empty() {
        format!("panel {}", index + 1)
    } else {
        format!("panel '{}'", panel.title)
    };
    if panel.series.is_empty() {
        bail!("{name} has no series");
    }
    panel
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            if s.x.len() != s.y.len() {
                bail!(
                    "series '{}' in {name} has {} x values but {} y values",
                    s.label,
                    s.x.len(),
                    s.y.len()
                );
            }
            let segments = finite_segments(s.x, s.y);
            let total: usize = segments.iter().map(Vec::len).sum();
            if total == 0 {
                bail!("series '{}' in {name} has no finite points", s.label);
            }
            let segments = if total > MAX_DRAWN_POINTS {
                segments
                    .iter()
                    .map(|seg| {
                        let share = (DOWNSAMPLE_BUCKETS * seg.len()).div_ceil(total);
                        downsample_m4(seg, share.max(1))
                    })
                    .collect()
            } else {
                segments
            };
            Ok(Prepared {
                label: &s.label,
                markers: s.markers,
                color: PALETTE[i % PALETTE.len()],
                segments,
            })
        })
        .collect()
}

fn draw_panel(
    area: &Area,
    panel: &Panel,
    series: &[Prepared],
    layout: &Layout,
) -> Result<(Range<i32>, Range<i32>)> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(MARGIN_LEFT * S)
        .margin_right(layout.margin_right)
        .margin_top(S * if panel.title.is_empty() { 14 } else { 6 })
        .margin_bottom(4 * S)
        .x_label_area_size(X_TICK_AREA * S)
        .y_label_area_size(layout.y_area);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, font(CAPTION_SIZE).color(&TEXT));
    }
    let mut chart = builder.build_cartesian_2d(layout.x_range.clone(), layout.y_range.clone())?;

    let (xstep, ystep) = (layout.x_ticks.step, layout.y_ticks.step);
    let log_x = layout.log_x;
    let x_fmt = move |v: &f64| {
        if log_x {
            let x = 10f64.powf(*v);
            // Two significant digits: 0.1, 0.32, 1, 3.2, 10.
            let digits = (1 - x.log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        } else {
            format_tick(*v, xstep)
        }
    };
    let y_fmt = move |v: &f64| format_tick(*v, ystep);
    chart
        .configure_mesh()
        .x_labels(layout.x_ticks.count)
        .y_labels(layout.y_ticks.count)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .y_desc(panel.y_label.as_str())
        .axis_desc_style(font(DESC_SIZE).color(&TEXT))
        .label_style(font(TICK_SIZE).color(&TEXT))
        .set_all_tick_mark_size(5 * S)
        .bold_line_style(GRID.stroke_width(S))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(S))
        .draw()?;

    for s in series {
        let style = s.color.stroke_width(LINE_WIDTH * S);
        for seg in &s.segments {
            chart.draw_series(LineSeries::new(seg.iter().copied(), style))?;
        }
    }
    // Markers go on top of every line, or a later series would hide them.
    for s in series.iter().filter(|s| s.markers) {
        let fill = s.color.filled();
        for seg in &s.segments {
            chart.draw_series(seg.iter().map(|&p| Circle::new(p, MARKER_RADIUS * S, fill)))?;
        }
    }

    // A closed frame reads as one chart even when the grid is faint.
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    // Left and bottom edges sit exactly on the axis lines plotters drew
    // (centred one device pixel outside the plotting area), so they do not
    // double up.
    let (ax, ay) = area.get_pixel_range();
    let (x0, y0) = (xs.start - 1 - ax.start, ys.start - ay.start);
    let (x1, y1) = (xs.end - 1 - ax.start, ys.end - ay.start);
    // A path, not a Rectangle: plotters' SVG rect ignores the stroke width.
    let frame = vec![(x0, y1), (x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    area.draw(&PathElement::new(frame, BLACK.stroke_width(S)))?;
    Ok((xs, ys))
}

/// The legend sits beside the plot, not on it, so it can never cover data.
fn draw_legend(root: &Area, area: &Area, series: &[Prepared], top: i32) -> Result<()> {
    let s = S as i32;
    let (xs, ys) = area.get_pixel_range();
    let avail = (ys.end - top - 8 * s).max(1);
    let row = (avail / series.len() as i32).clamp(8 * s, 20 * s);
    let x0 = xs.start + 6 * s;
    let style = font(LEGEND_SIZE)
        .color(&TEXT)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, item) in series.iter().enumerate() {
        let y = top + 10 * s + row * i as i32;
        root.draw(&PathElement::new(
            vec![(x0, y), (x0 + 26 * s, y)],
            item.color.stroke_width(LINE_WIDTH * S),
        ))?;
        if item.markers {
            root.draw(&Circle::new(
                (x0 + 13 * s, y),
                MARKER_RADIUS * S,
                item.color.filled(),
            ))?;
        }
        root.draw(&Text::new(item.label, (x0 + 34 * s, y), style.clone()))?;
    }
    Ok(())
}

/// Splits at non-finite values (in either coordinate) into runs of finite points.
fn finite_segments(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            cur.push((a, b));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// M4 reduction: per bucket of consecutive points keep the first, last,
/// lowest and highest. For a time series each bucket maps to about one pixel
/// column, so the drawn line is indistinguishable from the full one and no
/// peak is lost. Buckets follow index order, not x, so closed curves such as
/// force-displacement loops keep their shape and their extremes in x.
fn downsample_m4(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if buckets == 0 || points.len() <= 4 * buckets {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(4 * buckets);
    for b in 0..buckets {
        let lo = b * points.len() / buckets;
        let hi = (b + 1) * points.len() / buckets;
        if lo >= hi {
            continue;
        }
        let chunk = &points[lo..hi];
        let (mut imin, mut imax) = (0, 0);
        let (mut ixmin, mut ixmax) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[imin].1 {
                imin = i;
            }
            if p.1 > chunk[imax].1 {
                imax = i;
            }
            if p.0 < chunk[ixmin].0 {
                ixmin = i;
            }
            if p.0 > chunk[ixmax].0 {
                ixmax = i;
            }
        }
        let mut keep = [0, chunk.len() - 1, imin, imax, ixmin, ixmax];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(chunk[k]);
                last = k;
            }
        }
    }
    out
}

/// Data range plus 5% each side. Constant data gets a symmetric range around
/// its value, since a zero-width axis cannot be drawn or ticked.
fn padded_range(values: impl Iterator<Item = f64>) -> Option<Range<f64>> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let span = hi - lo;
    // Spans at rounding-noise level are treated as constant: plotters puts a
    // single tick on them and the labels would be meaningless digits.
    if span <= 16.0 * f64::EPSILON * lo.abs().max(hi.abs()).max(1.0) {
        let mid = 0.5 * (lo + hi);
        let half = if mid.abs() > 1e-12 { 0.1 * mid.abs() } else { 1.0 };
        return Some(mid - half..mid + half);
    }
    Some(lo - 0.05 * span..hi + 0.05 * span)
}

/// The ticks plotters will draw for at most `max` labels, with the label
/// lengths needed for layout.
fn ticks(range: &Range<f64>, max: usize) -> Ticks {
    let points = RangedCoordf64::from(range.clone()).key_points(max);
    let step = match points.as_slice() {
        [a, b, ..] => b - a,
        _ => (range.end - range.start).abs(),
    };
    let longest = points
        .iter()
        .map(|&v| format_tick(v, step).chars().count())
        .max()
        .unwrap_or(1);
    Ticks {
        count: max,
        step,
        longest,
    }
}

/// As many x ticks as fit without their labels touching.
fn fitting_x_ticks(range: &Range<f64>, plot_w: u32) -> Ticks {
    let mut max = 12;
    loop {
        let t = ticks(range, max);
        let n = RangedCoordf64::from(range.clone()).key_points(max).len() as u32;
        if max <= 2 || n * (text_width(t.longest, TICK_SIZE) + 24 * S) <= plot_w {
            return t;
        }
        max -= 1;
    }
}

/// Rough rendered width in device pixels of `chars` characters at a display
/// size: digits in common sans-serif faces are ~0.55-0.64 em; the upper end
/// keeps labels from colliding.
fn text_width(chars: usize, size: f64) -> u32 {
    (chars as f64 * 0.64 * size * SF / 1.24).ceil() as u32
}

/// Enough decimals to tell neighbouring ticks apart, and no float noise.
/// Negative values get a true minus sign (U+2212), as typeset plots do: the
/// hyphen is shorter and sits too low beside digits.
fn format_tick(v: f64, step: f64) -> String {
    format_tick_ascii(v, step).replace('-', "\u{2212}")
}

fn format_tick_ascii(v: f64, step: f64) -> String {
    let step = step.abs();
    if v.abs() <= step * 1e-9 || v == 0.0 {
        return "0".to_owned();
    }
    let mag = v.abs();
    if !(1e-3..1e6).contains(&mag) || step < 1e-4 {
        let exp = mag.log10().floor() as i32;
        let scale = 10f64.powi(exp);
        let decimals = decimals_for(step / scale);
        return format!("{:.*}e{}", decimals, v / scale, exp);
    }
    format!("{:.*}", decimals_for(step), v)
}

fn decimals_for(step: f64) -> usize {
    if step <= 0.0 || !step.is_finite() {
        return 0;
    }
    (-(step.log10() + 1e-9).floor()).clamp(0.0, 12.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_path(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("trackride-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn chart_is_svg_with_title_and_labels() {
        let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|t| t.sin()).collect();
        let y2: Vec<f64> = x.iter().map(|t| t.cos()).collect();
        let path = temp_path("chart.svg");
        write_chart(
            &path,
            "Bounce & pitch <test>",
            "time t [s]",
            "bounce z [mm]",
            &[Series::line("front", &x, &y), Series::points("rear", &x, &y2)],
        )
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(
            svg.trim_start().starts_with("<svg width=\"900\""),
            "display width is 900 px"
        );
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("Bounce &amp; pitch &lt;test&gt;"));
        assert!(svg.contains("time t [s]"));
        assert!(svg.contains("bounce z [mm]"));
        assert!(svg.contains("front") && svg.contains("rear"));
        assert!(svg.contains("sans-serif"));
    }

    #[test]
    fn single_series_has_no_legend() {
        let x = [0.0, 1.0, 2.0];
        let y = [1.0, 3.0, 2.0];
        let path = temp_path("single.svg");
        write_chart(
            &path,
            "t",
            "x [m]",
            "y [m]",
            &[Series::line("only-label", &x, &y)],
        )
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(!svg.contains("only-label"));
    }

    #[test]
    fn degenerate_data_does_not_panic() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let constant = [5.0; 4];
        let zeros = [0.0; 4];
        let nan = [1.0, f64::NAN, f64::INFINITY, 2.0];
        let path = temp_path("degenerate.svg");
        write_chart(&path, "constant", "x", "y", &[Series::line("c", &x, &constant)]).unwrap();
        write_chart(&path, "zeros", "x", "y", &[Series::line("z", &x, &zeros)]).unwrap();
        write_chart(&path, "nan", "x", "y", &[Series::line("n", &x, &nan)]).unwrap();
        write_chart(
            &path,
            "one point",
            "x",
            "y",
            &[Series::points("p", &x[..1], &nan[..1])],
        )
        .unwrap();

        let all_nan = [f64::NAN; 4];
        let err = write_chart(
            &path,
            "All NaN chart",
            "x",
            "y",
            &[Series::line("n", &x, &all_nan)],
        )
        .unwrap_err();
        assert!(format!("{err:#}").contains("All NaN chart"), "{err:#}");
        let err = write_chart(&path, "Empty chart", "x", "y", &[Series::line("e", &[], &[])]).unwrap_err();
        assert!(format!("{err:#}").contains("Empty chart"), "{err:#}");
        let err = write_chart(&path, "No series", "x", "y", &[]).unwrap_err();
        assert!(format!("{err:#}").contains("No series"), "{err:#}");
        let err = write_panels(&path, "No panels", "x", &[]).unwrap_err();
        assert!(format!("{err:#}").contains("No panels"), "{err:#}");
        let err = write_chart(&path, "Mismatch", "x", "y", &[Series::line("m", &x, &x[..2])]).unwrap_err();
        assert!(format!("{err:#}").contains("Mismatch"), "{err:#}");
    }

    #[test]
    fn write_error_names_file() {
        let x = [0.0, 1.0];
        let path = temp_path("no-such-dir").join("deeper").join("c.svg");
        let err = write_chart(&path, "t", "x", "y", &[Series::line("a", &x, &x)]).unwrap_err();
        assert!(format!("{err:#}").contains("c.svg"), "{err:#}");
    }

    #[test]
    fn constant_range_is_symmetric() {
        let r = padded_range([3.0, 3.0].into_iter()).unwrap();
        assert!((r.start + r.end - 6.0).abs() < 1e-12 && r.end > r.start);
        let r = padded_range([0.0].into_iter()).unwrap();
        assert_eq!((r.start, r.end), (-1.0, 1.0));
        let r = padded_range([0.0, 10.0].into_iter()).unwrap();
        assert_eq!((r.start, r.end), (-0.5, 10.5));
    }

    #[test]
    fn downsampling_keeps_extremes() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 3.0).sin()).collect();
        y[12_345] = 42.0;
        y[77_777] = -17.0;
        let pts: Vec<(f64, f64)> = x.iter().copied().zip(y.iter().copied()).collect();
        let d = downsample_m4(&pts, DOWNSAMPLE_BUCKETS);
        assert!(d.len() <= 4 * DOWNSAMPLE_BUCKETS && d.len() < n / 10);
        assert!(d.contains(&(x[12_345], 42.0)));
        assert!(d.contains(&(x[77_777], -17.0)));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "order is kept");

        // The same through the public path: the spikes survive into the SVG.
        let path = temp_path("spikes.svg");
        write_chart(&path, "spikes", "t [s]", "y", &[Series::line("y", &x, &y)]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.len() < 400_000, "svg has {} bytes", svg.len());
    }

    #[test]
    fn the_vertices_written_aside_are_plotters_own_text() {
        // Lines, markers, a legend, a gap at a NaN, negative coordinates off the canvas,
        // two panels, and a long series reduced before drawing.
        let x: Vec<f64> = (0..6000).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = x.iter().map(|t| (3.0 * t).sin() * 1e3).collect();
        let mut gap = y.clone();
        gap[2500] = f64::NAN;
        let few: Vec<f64> = x[..9].to_vec();
        let panels = [
            Panel::new(
                "(a) with a legend",
                "y [mm]",
                vec![Series::line("sine", &x, &y), Series::points("few", &few, &few)],
            ),
            Panel::new("", "gap [mm]", vec![Series::line("gap", &x, &gap)]),
        ];
        for log_x in [false, true] {
            let plotters = render_panels_to("t", "x [s]", &panels, log_x, None).unwrap();
            let aside = RefCell::new(Vec::new());
            let marked = render_panels_to("t", "x [s]", &panels, log_x, Some(&aside)).unwrap();
            let aside = aside.into_inner();
            // Every line went aside: the frames, the legend's swatches and the series.
            assert!(aside.len() >= 6, "{} paths set aside", aside.len());
            assert_eq!(marked.matches(NO_POINTS).count(), aside.len());
            assert!(!plotters.contains(NO_POINTS));
            assert_eq!(splice_points(&marked, &aside).unwrap(), plotters);
        }
        // An empty path has its (empty) text too, so the ones after it keep theirs.
        let mut plain = String::new();
        let aside = RefCell::new(Vec::new());
        let mut spliced = String::new();
        for (out, aside) in [(&mut plain, None), (&mut spliced, Some(&aside))] {
            let mut svg = Svg {
                inner: SVGBackend::with_string(out, (10, 10)),
                aside,
            };
            let style = BLACK.stroke_width(2);
            svg.draw_path(std::iter::empty(), &style).unwrap();
            svg.draw_path([(1, 2), (3, 4)], &style).unwrap();
            svg.present().unwrap();
        }
        assert_eq!(splice_points(&spliced, &aside.into_inner()).unwrap(), plain);
        // A count that does not match is an error, not a wrong figure.
        assert!(splice_points("<a points=\"\"/>", &[]).is_err());
        assert!(splice_points("<a/>", &["1,2 ".to_owned()]).is_err());
    }

    #[test]
    fn tick_labels_are_clean() {
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-1e-17, 0.5), "0");
        assert_eq!(format_tick(25.0, 5.0), "25");
        assert_eq!(format_tick(2.5e-5, 5e-6), "2.5e\u{2212}5");
        assert_eq!(format_tick(-20.0, 10.0), "\u{2212}20");
        assert_eq!(format_tick(2_000_000.0, 500_000.0), "2.0e6");
    }
}
