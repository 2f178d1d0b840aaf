//! Pictures of the results: the running-safety chart of a sweep (speed on x, intensity on y, one
//! boundary per criterion, the overall boundary with its controlling criterion, safe and unsafe regions,
//! every computed point) and time-history plots of a results file with the criterion limits. Each
//! picture is written as PNG and SVG, and the data series it draws as CSV beside it.

use super::boundary::{boundaries, Envelope, Limit, SpeedBoundary};
use super::scenario::CRITERIA;
use super::sweep::{read_table, Row, SweepRunError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Errors of the pictures.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// Reading the results failed.
    #[error(transparent)]
    Table(#[from] SweepRunError),
    /// A file cannot be read or written.
    #[error("{path}: {problem}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        problem: String,
    },
    /// Nothing to draw, or a signal is not in the file.
    #[error("{path}: {problem}")]
    Data {
        /// The file.
        path: String,
        /// What is wrong.
        problem: String,
    },
    /// The drawing failed.
    #[error("drawing {path}: {problem}")]
    Draw {
        /// The picture.
        path: String,
        /// What failed.
        problem: String,
    },
}

/// The font of every picture (DejaVu Sans, shipped in `resources/fonts`, so no system font is needed).
static FONT: &[u8] = include_bytes!("../../resources/fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLOURS: [RGBColor; 3] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44)];

fn draw_err(path: &Path) -> impl Fn(String) -> ChartError + '_ {
    move |problem| ChartError::Draw { path: path.display().to_string(), problem }
}

fn write(path: &Path, text: String) -> Result<(), ChartError> {
    std::fs::write(path, text).map_err(|e| ChartError::Io { path: path.display().to_string(), problem: e.to_string() })
}

fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

/// What the chart of a sweep shows, read from its results table.
#[derive(Debug, Clone)]
pub struct ChartData {
    /// Intensity column (`ag` or `wind_mean`).
    pub intensity: String,
    /// Records per point.
    pub records: usize,
    /// How the records are combined.
    pub envelope: Envelope,
    /// (return period, a_g) pairs seen in the table, for the second axis.
    pub return_periods: Vec<(f64, f64)>,
    /// The boundary at each speed.
    pub boundaries: Vec<SpeedBoundary>,
    /// Every row (grid and refinement).
    pub rows: Vec<Row>,
}

impl ChartData {
    /// From `DIR/points.csv` and, when there, `DIR/refine.csv`.
    pub fn read(dir: &Path) -> Result<Self, ChartError> {
        let table = dir.join("points.csv");
        let (header, mut rows) = read_table(&table)?;
        let refine = dir.join("refine.csv");
        if refine.is_file() {
            rows.extend(read_table(&refine)?.1);
        }
        Self::from_rows(&table, &header, rows)
    }

    fn y_label(&self) -> &'static str {
        if self.intensity == "wind_mean" {
            "mean wind speed (m/s)"
        } else {
            "PGA a_g (m/s²)"
        }
    }

    /// Return period of a PGA, by linear interpolation between the table's pairs.
    fn return_period(&self, ag: f64) -> Option<f64> {
        self.return_periods.windows(2).find(|w| ag >= w[0].1 && ag <= w[1].1).map(|w| {
            let f = if w[1].1 > w[0].1 { (ag - w[0].1) / (w[1].1 - w[0].1) } else { 0.0 };
            w[0].0 + f * (w[1].0 - w[0].0)
        })
    }

    /// The boundary series as CSV (what the chart draws as lines).
    pub fn boundary_csv(&self) -> String {
        let mut s = String::from("speed_kmh");
        for c in CRITERIA {
            s.push_str(&format!(",{0},{0}_note", c.name));
        }
        s.push_str(",overall,overall_note,controlling,envelope\n");
        for b in &self.boundaries {
            s.push_str(&num(b.speed_kmh));
            for l in &b.criteria {
                match l {
                    Some(l) => s.push_str(&format!(",{},{}", l.value(), l.note())),
                    None => s.push_str(",,"),
                }
            }
            s.push_str(&format!(",{},{},{},{}\n", b.overall.value(), b.overall.note(), b.controlling, self.envelope));
        }
        s
    }

    /// The points as CSV (what the chart draws as markers): one line per computed point.
    pub fn points_csv(&self) -> String {
        let mut rows: Vec<&Row> = self.rows.iter().collect();
        rows.sort_by_key(|r| r.point.index);
        let mut s = format!("point,speed_kmh,{},record,status\n", self.intensity);
        for r in rows {
            let st = if r.status.contains([',', '"']) { format!("\"{}\"", r.status.replace('"', "\"\"")) } else { r.status.clone() };
            s.push_str(&format!("{},{},{},{},{st}\n", r.point.index, r.point.speed_kmh, r.point.intensity, r.point.record));
        }
        s
    }
}

/// What a chart shows: the overall boundary, or one criterion's alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Every criterion's boundary and the overall one (the smallest), with its controlling criterion.
    Overall,
    /// One criterion (its index in [`CRITERIA`]): its boundary, its safe and unsafe regions, each point
    /// judged by that criterion alone (a derailed or diverged point is unsafe whatever it says).
    Criterion(usize),
}

impl View {
    /// Every view: the overall one, then one per criterion.
    pub fn all() -> Vec<View> {
        std::iter::once(View::Overall).chain((0..CRITERIA.len()).map(View::Criterion)).collect()
    }

    /// File stem of the view's chart: `chart`, `chart_nadal`, …
    pub fn stem(self) -> String {
        match self {
            View::Overall => "chart".into(),
            View::Criterion(c) => format!("chart_{}", CRITERIA[c].name),
        }
    }

    fn title(self) -> String {
        match self {
            View::Overall => "Running-safety chart".into(),
            View::Criterion(c) => format!("Running-safety chart, {} (limit {})", CRITERIA[c].name, CRITERIA[c].limit),
        }
    }
}

/// The shaded regions of a chart, as polygons in (speed, intensity).
#[derive(Debug, Clone, PartialEq)]
pub struct Shading {
    /// Safe: from the lowest intensity computed at each speed up to the boundary.
    pub safe: Vec<(f64, f64)>,
    /// Unsafe: from the boundary up to the highest intensity computed at each speed (what lies above
    /// the grid was not computed and is not shaded).
    pub unsafe_region: Vec<(f64, f64)>,
}

impl ChartData {
    /// From a results table in the format of `DIR/points.csv` (any file name; no refinement table).
    pub fn read_table(table: &Path) -> Result<Self, ChartError> {
        let (header, rows) = read_table(table)?;
        Self::from_rows(table, &header, rows)
    }

    fn from_rows(table: &Path, header: &str, rows: Vec<Row>) -> Result<Self, ChartError> {
        if rows.is_empty() {
            return Err(ChartError::Data { path: table.display().to_string(), problem: "no finished point to draw".into() });
        }
        let intensity = header.split(',').nth(2).unwrap_or("ag").to_string();
        let records = rows.iter().map(|r| r.point.record + 1).max().unwrap_or(1);
        let envelope = Envelope::for_records(records);
        let mut return_periods: Vec<(f64, f64)> = rows.iter().filter_map(|r| r.point.return_period.map(|t| (t, r.point.intensity))).collect();
        return_periods.sort_by(|a, b| a.0.total_cmp(&b.0));
        return_periods.dedup();
        Ok(ChartData { boundaries: boundaries(&rows, envelope), intensity, records, envelope, return_periods, rows })
    }

    /// Lowest and highest intensity computed at a speed (rows that ended in `error: …` left out, as
    /// the boundary leaves them out).
    pub fn grid_range(&self, speed_kmh: f64) -> Option<(f64, f64)> {
        let xs = self.rows.iter().filter(|r| r.point.speed_kmh == speed_kmh && !r.is_error()).map(|r| r.point.intensity);
        xs.fold(None, |acc, x| Some(acc.map_or((x, x), |(lo, hi): (f64, f64)| (lo.min(x), hi.max(x)))))
    }

    /// The boundary the view draws at each speed where it is known: (speed, limit).
    pub fn view_boundary(&self, view: View) -> Vec<(f64, Limit)> {
        self.boundaries
            .iter()
            .filter_map(|b| match view {
                View::Overall => Some((b.speed_kmh, b.overall)),
                View::Criterion(c) => b.criteria[c].map(|l| (b.speed_kmh, l)),
            })
            .collect()
    }

    /// The safe and unsafe regions of the view. At each speed the safe region spans the lowest
    /// intensity computed up to the boundary (nothing when beyond the limit already at the lowest),
    /// the unsafe one the boundary up to the highest intensity computed (nothing when within the limit
    /// up to it); between speeds both are linear, as the boundary line is.
    pub fn shading(&self, view: View) -> Shading {
        let cols: Vec<(f64, f64, f64, f64)> = self
            .view_boundary(view)
            .into_iter()
            .filter_map(|(v, l)| {
                let (lo, hi) = self.grid_range(v)?;
                let b = match l {
                    Limit::Below(_) => lo,
                    Limit::Above(_) => hi,
                    Limit::At(x) => x.clamp(lo, hi),
                };
                Some((v, lo, b, hi))
            })
            .collect();
        let mut safe: Vec<(f64, f64)> = cols.iter().map(|c| (c.0, c.1)).collect();
        safe.extend(cols.iter().rev().map(|c| (c.0, c.2)));
        let mut unsafe_region: Vec<(f64, f64)> = cols.iter().map(|c| (c.0, c.2)).collect();
        unsafe_region.extend(cols.iter().rev().map(|c| (c.0, c.3)));
        Shading { safe, unsafe_region }
    }

    /// Whether a row is unsafe in the view: its status for the overall view; for a criterion, its
    /// value beyond the limit, or the run derailed, diverged or failed.
    pub fn row_is_unsafe(&self, r: &Row, view: View) -> bool {
        match view {
            View::Overall => !r.status.starts_with("safe"),
            View::Criterion(c) => r.is_error() || r.status == "derailed" || r.status.starts_with("diverged") || r.criteria[c].0 > CRITERIA[c].limit,
        }
    }
}

/// Draw the running-safety charts of the sweep in `dir` into `dir`: see [`chart_table`].
pub fn chart(dir: &Path) -> Result<Vec<PathBuf>, ChartError> {
    let data = ChartData::read(dir)?;
    write_charts(&data, dir)
}

/// Draw the running-safety charts of a results table (the format of `DIR/points.csv`) into `out`.
pub fn chart_table(table: &Path, out: &Path) -> Result<Vec<PathBuf>, ChartError> {
    let data = ChartData::read_table(table)?;
    write_charts(&data, out)
}

/// Write `out/chart.png` and `out/chart.svg` (overall), `out/chart_<criterion>.png` and `.svg` (one
/// per criterion), `out/chart_panels.png` (the four side by side), with the series drawn in
/// `out/chart_boundary.csv` and `out/chart_points.csv`. Returns the files written.
pub fn write_charts(data: &ChartData, out: &Path) -> Result<Vec<PathBuf>, ChartError> {
    register_font();
    std::fs::create_dir_all(out).map_err(|e| ChartError::Io { path: out.display().to_string(), problem: e.to_string() })?;
    let mut files = Vec::new();
    for view in View::all() {
        let png = out.join(format!("{}.png", view.stem()));
        let svg = out.join(format!("{}.svg", view.stem()));
        {
            let root = BitMapBackend::new(&png, (1200, 800)).into_drawing_area();
            draw_chart(&root, data, view, 1.0).map_err(draw_err(&png))?;
            root.present().map_err(|e| draw_err(&png)(e.to_string()))?;
        }
        {
            let root = SVGBackend::new(&svg, (1200, 800)).into_drawing_area();
            draw_chart(&root, data, view, 1.0).map_err(draw_err(&svg))?;
            root.present().map_err(|e| draw_err(&svg)(e.to_string()))?;
        }
        files.push(png);
        files.push(svg);
    }
    let panels = out.join("chart_panels.png");
    {
        let root = BitMapBackend::new(&panels, (1800, 1240)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&panels)(e.to_string()))?;
        for (view, area) in View::all().into_iter().zip(root.split_evenly((2, 2)).iter()) {
            draw_chart(area, data, view, 0.8).map_err(draw_err(&panels))?;
        }
        root.present().map_err(|e| draw_err(&panels)(e.to_string()))?;
    }
    files.push(panels);
    let b = out.join("chart_boundary.csv");
    let p = out.join("chart_points.csv");
    write(&b, data.boundary_csv())?;
    write(&p, data.points_csv())?;
    files.push(b);
    files.push(p);
    Ok(files)
}

fn draw_chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &ChartData, view: View, scale: f64) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let px = |n: f64| (n * scale).round() as u32;
    let font = |n: f64| ("sans-serif", n * scale);
    root.fill(&WHITE).map_err(e)?;
    let speeds: Vec<f64> = d.boundaries.iter().map(|b| b.speed_kmh).collect();
    let (v0, v1) = (speeds[0], speeds[speeds.len() - 1]);
    let pad = ((v1 - v0) * 0.05).max(5.0);
    let ymax = d.rows.iter().map(|r| r.point.intensity).fold(0.0, f64::max).max(1e-3) * 1.4;
    let title = format!("{} ({})", view.title(), d.envelope.describe(d.records, d.intensity != "wind_mean"));
    let mut ch = ChartBuilder::on(root)
        .caption(title, font(24.0))
        .margin(px(15.0))
        .x_label_area_size(px(50.0))
        .y_label_area_size(px(70.0))
        .right_y_label_area_size(if d.return_periods.is_empty() { px(20.0) } else { px(80.0) })
        .build_cartesian_2d(v0 - pad..v1 + pad, 0.0..ymax)
        .map_err(e)?
        .set_secondary_coord(v0 - pad..v1 + pad, 0.0..ymax);
    ch.configure_mesh().x_desc("train speed (km/h)").y_desc(d.y_label()).x_label_formatter(&|v| format!("{v:.0}")).label_style(font(16.0)).draw().map_err(e)?;
    if !d.return_periods.is_empty() {
        ch.configure_secondary_axes()
            .y_desc("return period (years)")
            .label_style(font(16.0))
            .y_label_formatter(&|ag| d.return_period(*ag).map(|t| format!("{t:.0}")).unwrap_or_default())
            .draw()
            .map_err(e)?;
    }
    let shade = d.shading(view);
    ch.draw_series(std::iter::once(Polygon::new(shade.safe, RGBAColor(44, 160, 44, 0.15).filled()))).map_err(e)?.label("safe").legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], RGBAColor(44, 160, 44, 0.3).filled()));
    ch.draw_series(std::iter::once(Polygon::new(shade.unsafe_region, RGBAColor(214, 39, 40, 0.12).filled())))
        .map_err(e)?
        .label("unsafe (up to the highest intensity computed)")
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], RGBAColor(214, 39, 40, 0.3).filled()));
    let line_of = |c: usize| -> Vec<(f64, f64)> { d.boundaries.iter().filter_map(|b| b.criteria[c].map(|l| (b.speed_kmh, l.value().min(ymax)))).collect() };
    let labels: Vec<(f64, f64, String)> = match view {
        View::Overall => {
            for (c, cr) in CRITERIA.iter().enumerate() {
                let line = line_of(c);
                let col = COLOURS[c];
                ch.draw_series(LineSeries::new(line.clone(), col.stroke_width(2))).map_err(e)?.label(format!("{} (limit {})", cr.name, cr.limit)).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
                ch.draw_series(line.iter().map(|p| TriangleMarker::new(*p, 6, col.filled()))).map_err(e)?;
            }
            let overall: Vec<(f64, f64)> = d.boundaries.iter().map(|b| (b.speed_kmh, b.overall.value().min(ymax))).collect();
            ch.draw_series(LineSeries::new(overall, BLACK.stroke_width(4))).map_err(e)?.label("overall boundary (controlling criterion marked)").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(4)));
            d.boundaries
                .iter()
                .map(|b| {
                    let mark = match b.overall {
                        Limit::Above(_) => "safe up to here".to_string(),
                        Limit::Below(_) => format!("{}, already here", b.controlling),
                        Limit::At(_) => b.controlling.clone(),
                    };
                    (b.speed_kmh, b.overall.value().min(ymax), mark)
                })
                .collect()
        }
        View::Criterion(c) => {
            let line = line_of(c);
            let col = COLOURS[c];
            ch.draw_series(LineSeries::new(line.clone(), col.stroke_width(4))).map_err(e)?.label(format!("{} boundary (limit {})", CRITERIA[c].name, CRITERIA[c].limit)).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(4)));
            ch.draw_series(line.iter().map(|p| TriangleMarker::new(*p, 7, col.filled()))).map_err(e)?;
            d.view_boundary(view)
                .into_iter()
                .map(|(v, l)| {
                    let mark = match l {
                        Limit::Above(_) => "within up to here".to_string(),
                        Limit::Below(_) => "beyond already here".to_string(),
                        Limit::At(x) => format!("{x:.2}"),
                    };
                    (v, l.value().min(ymax), mark)
                })
                .collect()
        }
    };
    // Labels sit to the right of their point, except in the right third of the chart, where they end
    // at it (so the last speed's label is not cut off by the plot's edge).
    let right_from = v0 + (v1 - v0) * 0.67;
    // A run of speeds with the same note at the edge of the grid ("within up to here") is labelled
    // once, at its first speed, so that the repeated notes do not run into each other.
    let mut shown: Vec<(f64, f64, String)> = Vec::new();
    for (v, y, mark) in labels {
        let repeat = shown.last().is_some_and(|(_, py, pm)| *pm == mark && *py == y) && !mark.starts_with(|c: char| c.is_ascii_digit());
        if !repeat {
            shown.push((v, y, mark));
        }
    }
    for (v, y, mark) in shown {
        let (style, dx) = if v > right_from && v1 > v0 {
            (TextStyle::from(font(15.0).into_font()).color(&BLACK).pos(Pos::new(HPos::Right, VPos::Top)), -(px(6.0) as i32))
        } else {
            (TextStyle::from(font(15.0).into_font()).color(&BLACK).pos(Pos::new(HPos::Left, VPos::Top)), px(6.0) as i32)
        };
        let label = EmptyElement::at((v, y)) + Text::new(mark, (dx, -(px(20.0) as i32)), style);
        ch.draw_series(std::iter::once(label)).map_err(e)?;
    }
    let size = px(5.0);
    ch.draw_series(d.rows.iter().filter(|r| !d.row_is_unsafe(r, view)).map(|r| Circle::new((r.point.speed_kmh, r.point.intensity), size, BLACK.stroke_width(1))))
        .map_err(e)?
        .label("computed point, safe")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(1)));
    ch.draw_series(d.rows.iter().filter(|r| d.row_is_unsafe(r, view)).map(|r| Cross::new((r.point.speed_kmh, r.point.intensity), size, RED.stroke_width(2))))
        .map_err(e)?
        .label("computed point, unsafe or failed")
        .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
    ch.configure_series_labels().position(SeriesLabelPosition::UpperRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(font(14.0)).draw().map_err(e)?;
    Ok(())
}

/// Columns of a results file.
#[derive(Debug, Clone)]
pub struct Histories {
    /// The file.
    pub file: String,
    /// Times, s.
    pub time: Vec<f64>,
    /// The signals asked for: (column name, values).
    pub signals: Vec<(String, Vec<f64>)>,
}

impl Histories {
    /// Read `time` and the signals `names` (a name matches the column of that name or the one column
    /// ending in `.name`).
    pub fn read(path: &Path, names: &[String]) -> Result<Self, ChartError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ChartError::Io { path: file.clone(), problem: e.to_string() })?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let data_err = |problem: String| ChartError::Data { path: file.clone(), problem };
        let t_col = header.iter().position(|h| *h == "time").ok_or_else(|| data_err("no `time` column".into()))?;
        let find = |n: &str| -> Result<Option<usize>, ChartError> {
            let suffix = format!(".{n}");
            let found: Vec<usize> = match header.iter().position(|h| *h == n) {
                Some(i) => vec![i],
                None => (0..header.len()).filter(|i| header[*i].ends_with(&suffix)).collect(),
            };
            match found.as_slice() {
                [i] => Ok(Some(*i)),
                [] => Ok(None),
                many => Err(data_err(format!("signal `{n}` matches {} columns ({}, …): give the full name", many.len(), header[many[0]]))),
            }
        };
        let mut cols = Vec::new();
        for n in names {
            let col = match find(n)? {
                Some(i) => Column::Plain(i),
                None => match wheel_of_unloading(n) {
                    // A wheel's own unloading 1 − Q/Q0, from its vertical force and the static wheel load.
                    Some(wheel) => match (find(&format!("{wheel}.Q"))?, find("train.Q0")?) {
                        (Some(q), Some(q0)) => Column::WheelUnloading { q, q0, name: format!("{}.unloading", header[q].trim_end_matches(".Q")) },
                        _ => return Err(data_err(format!("no signal `{n}`, and no `{wheel}.Q` and `train.Q0` columns to derive it from"))),
                    },
                    None => return Err(data_err(format!("no signal `{n}` (columns: {})", header.iter().take(12).cloned().collect::<Vec<_>>().join(", ") + if header.len() > 12 { ", …" } else { "" }))),
                },
            };
            cols.push(col);
        }
        let mut time = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
        for (l, line) in lines.enumerate() {
            let v: Vec<&str> = line.split(',').collect();
            let get = |i: usize| v.get(i).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| data_err(format!("line {}: column {} is not a number", l + 2, header[i])));
            time.push(get(t_col)?);
            for (k, c) in cols.iter().enumerate() {
                values[k].push(match c {
                    Column::Plain(i) => get(*i)?,
                    Column::WheelUnloading { q, q0, .. } => {
                        let q0v = get(*q0)?;
                        if !(q0v > 0.0) {
                            return Err(data_err(format!("line {}: train.Q0 = {q0v} N: a wheel's unloading needs a positive static load", l + 2)));
                        }
                        1.0 - get(*q)?.max(0.0) / q0v
                    }
                });
            }
        }
        if time.is_empty() {
            return Err(data_err("no recorded step".into()));
        }
        let names = cols.iter().map(|c| match c {
            Column::Plain(i) => header[*i].to_string(),
            Column::WheelUnloading { name, .. } => name.clone(),
        });
        Ok(Histories { file, time, signals: names.zip(values).collect() })
    }

    /// The series as CSV (time and each signal, the values as in the results file).
    pub fn csv(&self) -> String {
        let mut s = String::from("time");
        for (n, _) in &self.signals {
            s.push_str(&format!(",{n}"));
        }
        s.push('\n');
        for (i, t) in self.time.iter().enumerate() {
            s.push_str(&format!("{t}"));
            for (_, v) in &self.signals {
                s.push_str(&format!(",{}", v[i]));
            }
            s.push('\n');
        }
        s
    }
}

/// A column of the plot: one of the file, or a wheel's unloading derived from two.
enum Column {
    Plain(usize),
    WheelUnloading { q: usize, q0: usize, name: String },
}

/// `wheelset[k].left` of `…wheelset[k].left.unloading` (a wheel's unloading, derived when the file has
/// no such column), or None.
fn wheel_of_unloading(name: &str) -> Option<String> {
    let wheel = name.strip_suffix(".unloading")?;
    let wheel = wheel.strip_prefix("train.").unwrap_or(wheel);
    (wheel.starts_with("wheelset[") && (wheel.ends_with("].left") || wheel.ends_with("].right"))).then(|| wheel.to_string())
}

/// Limit drawn with a signal: that of the criterion its name ends with.
pub fn limit_of(signal: &str) -> Option<(&'static str, f64)> {
    CRITERIA.iter().find(|c| signal.ends_with(&format!(".{}", c.name)) || signal == c.name).map(|c| (c.name, c.limit))
}

/// How a signal is shown on a plot's axis: its unit and the factor from the results file's SI value
/// (forces in kN, wheel–rail and structural displacements in mm; everything else as recorded).
pub fn display_unit(signal: &str) -> (&'static str, f64) {
    let last = signal.rsplit('.').next().unwrap_or(signal);
    match last {
        "Q" | "Y" | "Qpeak" | "Fx" | "Fy" | "Fz" | "Q0" => ("kN", 1e-3),
        "dy" | "dz" | "uy" | "uz" | "ux" => ("mm", 1e3),
        "Mx" | "My" | "Mz" => ("kN·m", 1e-3),
        _ if limit_of(signal).is_some() => ("1", 1.0),
        _ => ("", 1.0),
    }
}

/// The axis label of a signal: its name with the unit shown.
fn axis_label(signal: &str) -> String {
    match display_unit(signal).0 {
        "" => signal.to_string(),
        u => format!("{signal} ({u})"),
    }
}

/// Plot `signals` of the results file `results` as `stem.png` and `stem.svg`, one panel per signal
/// with the criterion's limit, and the series as `stem.csv`. Returns the files written.
pub fn plot(results: &Path, signals: &[String], stem: &Path) -> Result<Vec<PathBuf>, ChartError> {
    register_font();
    if signals.is_empty() {
        return Err(ChartError::Data { path: results.display().to_string(), problem: "no signal to plot: give --signal NAME".into() });
    }
    let h = Histories::read(results, signals)?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let csv = stem.with_extension("csv");
    let height = 260 * h.signals.len() as u32 + 40;
    {
        let root = BitMapBackend::new(&png, (1200, height)).into_drawing_area();
        draw_histories(&root, &h).map_err(draw_err(&png))?;
        root.present().map_err(|e| draw_err(&png)(e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, (1200, height)).into_drawing_area();
        draw_histories(&root, &h).map_err(draw_err(&svg))?;
        root.present().map_err(|e| draw_err(&svg)(e.to_string()))?;
    }
    write(&csv, h.csv())?;
    Ok(vec![png, svg, csv])
}

/// Plot the same `signals` of several results files (`runs`: file and label) in one panel per signal,
/// one line per run, as `stem.png` and `stem.svg`, with `title` above; the series go to `stem.csv`, one
/// row per run and time (`run,time,<signals>`). Returns the files written.
pub fn plot_runs(runs: &[(PathBuf, String)], signals: &[String], title: Option<&str>, stem: &Path) -> Result<Vec<PathBuf>, ChartError> {
    register_font();
    if signals.is_empty() || runs.is_empty() {
        return Err(ChartError::Data { path: runs.first().map(|r| r.0.display().to_string()).unwrap_or_default(), problem: "nothing to plot: give a results file and --signal NAME".into() });
    }
    let hs: Vec<(Histories, String)> = runs.iter().map(|(p, l)| Histories::read(p, signals).map(|h| (h, l.clone()))).collect::<Result<_, _>>()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let csv = stem.with_extension("csv");
    let height = 300 * signals.len() as u32 + if title.is_some() { 80 } else { 40 };
    let panels: Vec<Panel> = (0..signals.len()).map(|k| Panel { name: hs[0].0.signals[k].0.clone(), lines: hs.iter().map(|(h, l)| (l.clone(), &h.time[..], &h.signals[k].1[..])).collect() }).collect();
    {
        let root = BitMapBackend::new(&png, (1200, height)).into_drawing_area();
        draw_panels(&root, &panels, title).map_err(draw_err(&png))?;
        root.present().map_err(|e| draw_err(&png)(e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, (1200, height)).into_drawing_area();
        draw_panels(&root, &panels, title).map_err(draw_err(&svg))?;
        root.present().map_err(|e| draw_err(&svg)(e.to_string()))?;
    }
    let mut s = String::from("run,time");
    for (n, _) in &hs[0].0.signals {
        s.push_str(&format!(",{n}"));
    }
    s.push('\n');
    for (h, label) in &hs {
        let label = if label.contains([',', '"']) { format!("\"{}\"", label.replace('"', "\"\"")) } else { label.clone() };
        for (i, t) in h.time.iter().enumerate() {
            s.push_str(&format!("{label},{t}"));
            for (_, v) in &h.signals {
                s.push_str(&format!(",{}", v[i]));
            }
            s.push('\n');
        }
    }
    write(&csv, s)?;
    Ok(vec![png, svg, csv])
}

/// One panel: a signal's name and its lines (label, times, values).
struct Panel<'a> {
    name: String,
    lines: Vec<(String, &'a [f64], &'a [f64])>,
}

fn draw_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Panel], title: Option<&str>) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = match title {
        Some(t) => root.titled(t, ("sans-serif", 20)).map_err(e)?,
        None => root.clone(),
    };
    let t0 = panels.iter().flat_map(|p| p.lines.iter().map(|l| l.1[0])).fold(f64::INFINITY, f64::min);
    let t1 = panels.iter().flat_map(|p| p.lines.iter().map(|l| l.1[l.1.len() - 1])).fold(f64::NEG_INFINITY, f64::max).max(t0 + 1e-9);
    let areas = root.split_evenly((panels.len(), 1));
    for (p, area) in panels.iter().zip(areas.iter()) {
        let limit = limit_of(&p.name);
        let f = display_unit(&p.name).1;
        let all = || p.lines.iter().flat_map(|l| l.2.iter().map(|v| v * f));
        let lo = all().fold(f64::INFINITY, f64::min).min(limit.map_or(f64::INFINITY, |l| l.1));
        let hi = all().fold(f64::NEG_INFINITY, f64::max).max(limit.map_or(f64::NEG_INFINITY, |l| l.1));
        let span = (hi - lo).abs().max(1e-12);
        let mut ch = ChartBuilder::on(area).margin(10).x_label_area_size(40).y_label_area_size(80).build_cartesian_2d(t0..t1, lo - 0.05 * span..hi + 0.05 * span).map_err(e)?;
        ch.configure_mesh().x_desc("time (s)").y_desc(axis_label(&p.name)).label_style(("sans-serif", 14)).draw().map_err(e)?;
        for (k, (label, t, v)) in p.lines.iter().enumerate() {
            let col = COLOURS[k % COLOURS.len()];
            ch.draw_series(LineSeries::new(t.iter().cloned().zip(v.iter().map(|v| v * f)), col.stroke_width(1))).map_err(e)?.label(label.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        if let Some((cname, l)) = limit {
            ch.draw_series(LineSeries::new(vec![(t0, l), (t1, l)], BLACK.stroke_width(2))).map_err(e)?.label(format!("{cname} limit {l}")).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        }
        ch.configure_series_labels().position(SeriesLabelPosition::UpperLeft).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(e)?;
    }
    Ok(())
}

fn draw_histories<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Histories) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (t0, t1) = (h.time[0], h.time[h.time.len() - 1].max(h.time[0] + 1e-9));
    let panels = root.split_evenly((h.signals.len(), 1));
    for (k, ((name, v), area)) in h.signals.iter().zip(panels.iter()).enumerate() {
        let limit = limit_of(name);
        let f = display_unit(name).1;
        let lo = v.iter().map(|v| v * f).fold(f64::INFINITY, f64::min).min(limit.map_or(f64::INFINITY, |l| l.1));
        let hi = v.iter().map(|v| v * f).fold(f64::NEG_INFINITY, f64::max).max(limit.map_or(f64::NEG_INFINITY, |l| l.1));
        let span = (hi - lo).abs().max(1e-12);
        let mut ch = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1, lo - 0.05 * span..hi + 0.05 * span)
            .map_err(e)?;
        ch.configure_mesh().x_desc("time (s)").y_desc(axis_label(name)).label_style(("sans-serif", 14)).draw().map_err(e)?;
        let col = COLOURS[k % COLOURS.len()];
        ch.draw_series(LineSeries::new(h.time.iter().cloned().zip(v.iter().map(|v| v * f)), col.stroke_width(1))).map_err(e)?.label(name.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        if let Some((cname, l)) = limit {
            ch.draw_series(LineSeries::new(vec![(t0, l), (t1, l)], BLACK.stroke_width(2))).map_err(e)?.label(format!("{cname} limit {l}")).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        }
        ch.configure_series_labels().position(SeriesLabelPosition::UpperRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::sweep::parse_row;

    /// A row of a results table: point `k` at `speed` km/h and a_g `ag`, the three criteria's maxima.
    fn row(k: usize, speed: f64, ag: f64, c: [f64; 3]) -> Row {
        let status = if c.iter().zip(CRITERIA).any(|(v, cr)| *v > cr.limit) { "unsafe (x)" } else { "safe" };
        parse_row(&format!("{k},{speed},{ag},,0,1,{},a,1,{},b,1,{},c,1,0,d,10,10,2,1,1,{status}", c[0], c[1], c[2])).unwrap()
    }

    /// Two speeds × three intensities whose boundaries follow by hand: at 200 km/h Nadal 0.2/0.6/1.0
    /// crosses 0.8 at a_g = 1.5, the others stay within; at 300 km/h Prud'homme 0.4/1.2/1.6 crosses 1.0
    /// at 0 + 0.6/0.8 = 0.75, unloading 0.2/0.5/0.95 crosses 0.9 at 1 + 0.4/0.45, Nadal stays within.
    fn data() -> ChartData {
        let rows = vec![
            row(0, 200.0, 0.0, [0.2, 0.3, 0.1]),
            row(1, 200.0, 1.0, [0.6, 0.5, 0.2]),
            row(2, 200.0, 2.0, [1.0, 0.7, 0.3]),
            row(3, 300.0, 0.0, [0.3, 0.4, 0.2]),
            row(4, 300.0, 1.0, [0.5, 1.2, 0.5]),
            row(5, 300.0, 2.0, [0.7, 1.6, 0.95]),
        ];
        ChartData::from_rows(Path::new("t.csv"), "point,speed_kmh,ag", rows).unwrap()
    }

    fn close(a: &[(f64, f64)], b: &[(f64, f64)]) {
        assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
        for (p, q) in a.iter().zip(b) {
            assert!((p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn plots_show_forces_in_kn_and_displacements_in_mm() {
        assert_eq!(display_unit("train.wheelset[1].right.Q"), ("kN", 1e-3));
        assert_eq!(display_unit("train.wheelset[1].left.dy"), ("mm", 1e3));
        assert_eq!(display_unit("bridge.span[3].mid.uy"), ("mm", 1e3));
        assert_eq!(display_unit("train.bogie[1].unloading"), ("1", 1.0));
        assert_eq!(display_unit("wind.u"), ("", 1.0));
        assert_eq!(axis_label("train.wheelset[2].left.Y"), "train.wheelset[2].left.Y (kN)");
    }

    #[test]
    fn chart_shading_follows_the_hand_computed_boundaries() {
        let d = data();
        // Overall: 1.5 at 200 km/h (Nadal), 0.75 at 300 km/h (Prud'homme).
        let s = d.shading(View::Overall);
        close(&s.safe, &[(200.0, 0.0), (300.0, 0.0), (300.0, 0.75), (200.0, 1.5)]);
        close(&s.unsafe_region, &[(200.0, 1.5), (300.0, 0.75), (300.0, 2.0), (200.0, 2.0)]);
        // Nadal alone: 1.5, then within up to the highest intensity (2): nothing unsafe at 300 km/h.
        let s = d.shading(View::Criterion(0));
        close(&s.safe, &[(200.0, 0.0), (300.0, 0.0), (300.0, 2.0), (200.0, 1.5)]);
        close(&s.unsafe_region, &[(200.0, 1.5), (300.0, 2.0), (300.0, 2.0), (200.0, 2.0)]);
        // Unloading alone: within at 200 km/h, 1 + 0.4/0.45 at 300 km/h.
        let u = 1.0 + 0.4 / 0.45;
        let s = d.shading(View::Criterion(2));
        close(&s.safe, &[(200.0, 0.0), (300.0, 0.0), (300.0, u), (200.0, 2.0)]);
        close(&s.unsafe_region, &[(200.0, 2.0), (300.0, u), (300.0, 2.0), (200.0, 2.0)]);
    }

    #[test]
    fn chart_points_are_judged_by_the_view_criterion() {
        let d = data();
        let unsafe_in = |v: View| d.rows.iter().filter(|r| d.row_is_unsafe(r, v)).map(|r| r.point.index).collect::<Vec<_>>();
        assert_eq!(unsafe_in(View::Overall), vec![2, 4, 5]);
        assert_eq!(unsafe_in(View::Criterion(0)), vec![2]);
        assert_eq!(unsafe_in(View::Criterion(1)), vec![4, 5]);
        assert_eq!(unsafe_in(View::Criterion(2)), vec![5]);
    }

    #[test]
    fn chart_wheel_unloading_names() {
        assert_eq!(wheel_of_unloading("train.wheelset[2].left.unloading").as_deref(), Some("wheelset[2].left"));
        assert_eq!(wheel_of_unloading("wheelset[10].right.unloading").as_deref(), Some("wheelset[10].right"));
        assert_eq!(wheel_of_unloading("train.bogie[1].unloading"), None);
        assert_eq!(wheel_of_unloading("wheelset[2].left.nadal"), None);
    }
}
