//! Pictures of the results: the running-safety chart of a sweep (speed on x, intensity on y, one
//! boundary per criterion, the overall boundary with its controlling criterion, safe and unsafe regions,
//! every computed point) and time-history plots of a results file with the criterion limits. Each
//! picture is written as PNG and SVG, and the data series it draws as CSV beside it.

use super::boundary::{boundaries, Envelope, Limit, SpeedBoundary};
use super::scenario::CRITERIA;
use super::sweep::{read_table, Row, SweepRunError};
use plotters::coord::Shift;
use plotters::prelude::*;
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

/// Draw the running-safety chart of the sweep in `dir` as `dir/chart.png` and `dir/chart.svg`, with its
/// series in `dir/chart_boundary.csv` and `dir/chart_points.csv`. Returns the files written.
pub fn chart(dir: &Path) -> Result<Vec<PathBuf>, ChartError> {
    register_font();
    let data = ChartData::read(dir)?;
    let png = dir.join("chart.png");
    let svg = dir.join("chart.svg");
    {
        let root = BitMapBackend::new(&png, (1200, 800)).into_drawing_area();
        draw_chart(&root, &data).map_err(draw_err(&png))?;
        root.present().map_err(|e| draw_err(&png)(e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, (1200, 800)).into_drawing_area();
        draw_chart(&root, &data).map_err(draw_err(&svg))?;
        root.present().map_err(|e| draw_err(&svg)(e.to_string()))?;
    }
    let b = dir.join("chart_boundary.csv");
    let p = dir.join("chart_points.csv");
    write(&b, data.boundary_csv())?;
    write(&p, data.points_csv())?;
    Ok(vec![png, svg, b, p])
}

fn draw_chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, d: &ChartData) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let speeds: Vec<f64> = d.boundaries.iter().map(|b| b.speed_kmh).collect();
    let (v0, v1) = (speeds[0], speeds[speeds.len() - 1]);
    let pad = ((v1 - v0) * 0.05).max(5.0);
    let ymax = d.rows.iter().map(|r| r.point.intensity).fold(0.0, f64::max).max(1e-3) * 1.4;
    let title = format!("Running-safety chart ({})", d.envelope.describe(d.records));
    let mut ch = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .right_y_label_area_size(if d.return_periods.is_empty() { 20 } else { 80 })
        .build_cartesian_2d(v0 - pad..v1 + pad, 0.0..ymax)
        .map_err(e)?
        .set_secondary_coord(v0 - pad..v1 + pad, 0.0..ymax);
    ch.configure_mesh().x_desc("train speed (km/h)").y_desc(d.y_label()).x_label_formatter(&|v| format!("{v:.0}")).label_style(("sans-serif", 16)).draw().map_err(e)?;
    if !d.return_periods.is_empty() {
        ch.configure_secondary_axes()
            .y_desc("return period (years)")
            .label_style(("sans-serif", 16))
            .y_label_formatter(&|ag| d.return_period(*ag).map(|t| format!("{t:.0}")).unwrap_or_default())
            .draw()
            .map_err(e)?;
    }
    let overall: Vec<(f64, f64)> = d.boundaries.iter().map(|b| (b.speed_kmh, b.overall.value().min(ymax))).collect();
    let mut safe = vec![(v0, 0.0)];
    safe.extend(&overall);
    safe.push((v1, 0.0));
    // Above the highest intensity computed, a speed safe throughout is unknown territory: not shaded.
    let mut unsafe_region: Vec<(f64, f64)> = d.boundaries.iter().map(|b| (b.speed_kmh, if matches!(b.overall, Limit::Above(_)) { ymax } else { b.overall.value().min(ymax) })).collect();
    unsafe_region.push((v1, ymax));
    unsafe_region.push((v0, ymax));
    ch.draw_series(std::iter::once(Polygon::new(safe, RGBAColor(44, 160, 44, 0.15).filled()))).map_err(e)?.label("safe").legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], RGBAColor(44, 160, 44, 0.3).filled()));
    ch.draw_series(std::iter::once(Polygon::new(unsafe_region, RGBAColor(214, 39, 40, 0.12).filled()))).map_err(e)?.label("unsafe").legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], RGBAColor(214, 39, 40, 0.3).filled()));
    for (c, cr) in CRITERIA.iter().enumerate() {
        let line: Vec<(f64, f64)> = d.boundaries.iter().filter_map(|b| b.criteria[c].map(|l| (b.speed_kmh, l.value().min(ymax)))).collect();
        let col = COLOURS[c];
        ch.draw_series(LineSeries::new(line.clone(), col.stroke_width(2))).map_err(e)?.label(format!("{} (limit {})", cr.name, cr.limit)).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        ch.draw_series(line.iter().map(|p| TriangleMarker::new(*p, 6, col.filled()))).map_err(e)?;
    }
    ch.draw_series(LineSeries::new(overall.clone(), BLACK.stroke_width(4))).map_err(e)?.label("overall boundary (controlling criterion marked)").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(4)));
    for b in &d.boundaries {
        let y = b.overall.value().min(ymax);
        let mark = match b.overall {
            Limit::Above(_) => "safe up to here".to_string(),
            Limit::Below(_) => format!("{}, already here", b.controlling),
            Limit::At(_) => b.controlling.clone(),
        };
        let label = EmptyElement::at((b.speed_kmh, y)) + Text::new(mark, (6, -20), ("sans-serif", 15).into_font().color(&BLACK));
        ch.draw_series(std::iter::once(label)).map_err(e)?;
    }
    let is_unsafe = |r: &Row| !r.status.starts_with("safe");
    ch.draw_series(d.rows.iter().filter(|r| !is_unsafe(r)).map(|r| Circle::new((r.point.speed_kmh, r.point.intensity), 5, BLACK.stroke_width(1)))).map_err(e)?.label("computed point, safe").legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(1)));
    ch.draw_series(d.rows.iter().filter(|r| is_unsafe(r)).map(|r| Cross::new((r.point.speed_kmh, r.point.intensity), 5, RED.stroke_width(2)))).map_err(e)?.label("computed point, unsafe or failed").legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
    ch.configure_series_labels().position(SeriesLabelPosition::UpperRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(e)?;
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
        let mut cols = Vec::new();
        for n in names {
            let suffix = format!(".{n}");
            let found: Vec<usize> = match header.iter().position(|h| h == n) {
                Some(i) => vec![i],
                None => (0..header.len()).filter(|i| header[*i].ends_with(&suffix)).collect(),
            };
            match found.as_slice() {
                [i] => cols.push(*i),
                [] => return Err(data_err(format!("no signal `{n}` (columns: {})", header.iter().take(12).cloned().collect::<Vec<_>>().join(", ") + if header.len() > 12 { ", …" } else { "" }))),
                many => return Err(data_err(format!("signal `{n}` matches {} columns ({}, …): give the full name", many.len(), header[many[0]]))),
            }
        }
        let mut time = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
        for (l, line) in lines.enumerate() {
            let v: Vec<&str> = line.split(',').collect();
            let get = |i: usize| v.get(i).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| data_err(format!("line {}: column {} is not a number", l + 2, header[i])));
            time.push(get(t_col)?);
            for (k, c) in cols.iter().enumerate() {
                values[k].push(get(*c)?);
            }
        }
        if time.is_empty() {
            return Err(data_err("no recorded step".into()));
        }
        Ok(Histories { file, time, signals: cols.iter().map(|c| header[*c].to_string()).zip(values).collect() })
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

/// Limit drawn with a signal: that of the criterion its name ends with.
pub fn limit_of(signal: &str) -> Option<(&'static str, f64)> {
    CRITERIA.iter().find(|c| signal.ends_with(&format!(".{}", c.name)) || signal == c.name).map(|c| (c.name, c.limit))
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

fn draw_histories<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, h: &Histories) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (t0, t1) = (h.time[0], h.time[h.time.len() - 1].max(h.time[0] + 1e-9));
    let panels = root.split_evenly((h.signals.len(), 1));
    for (k, ((name, v), area)) in h.signals.iter().zip(panels.iter()).enumerate() {
        let limit = limit_of(name);
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min).min(limit.map_or(f64::INFINITY, |l| l.1));
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max).max(limit.map_or(f64::NEG_INFINITY, |l| l.1));
        let span = (hi - lo).abs().max(1e-12);
        let mut ch = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1, lo - 0.05 * span..hi + 0.05 * span)
            .map_err(e)?;
        ch.configure_mesh().x_desc("time (s)").y_desc(name.as_str()).label_style(("sans-serif", 14)).draw().map_err(e)?;
        let col = COLOURS[k % COLOURS.len()];
        ch.draw_series(LineSeries::new(h.time.iter().cloned().zip(v.iter().cloned()), col.stroke_width(1))).map_err(e)?.label(name.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        if let Some((cname, l)) = limit {
            ch.draw_series(LineSeries::new(vec![(t0, l), (t1, l)], BLACK.stroke_width(2))).map_err(e)?.label(format!("{cname} limit {l}")).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        }
        ch.configure_series_labels().position(SeriesLabelPosition::UpperRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(e)?;
    }
    Ok(())
}
