//! The plots of [`Stats`], each written as SVG and PNG.
//!
//! Text is drawn with DejaVu Sans, embedded in the binary
//! (`viz/fonts/DejaVuSans.ttf`, Bitstream Vera licence beside it), so the
//! PNGs have their labels on a machine with no system fonts; the SVGs name
//! the font family `sans-serif`.

use std::path::{Path, PathBuf};
use std::sync::Once;

use momagraph_graph::FunctionalRelation;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::VizError;
use crate::scene::relation_color;
use crate::stats::Stats;

/// The embedded font.
pub const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";
const BAR: RGBColor = RGBColor(9, 132, 227);

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The font is a valid TrueType file committed with the crate; a
        // failure would show as missing text, which the tests catch.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// One plot of the statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plot {
    /// Graphs per room type.
    Rooms,
    /// Graphs per tier.
    Tiers,
    /// Graphs per action type and function type, as a heat map.
    ActionFunction,
    /// Edges per functional relation.
    Functional,
    /// Edges per spatial relation.
    Spatial,
    /// Nodes per object label (top N).
    Labels,
    /// Graphs by number of nodes and of edges.
    Sizes,
}

impl Plot {
    /// Every plot, in the order they are written.
    pub const ALL: [Plot; 7] = [
        Plot::Rooms,
        Plot::Tiers,
        Plot::ActionFunction,
        Plot::Functional,
        Plot::Spatial,
        Plot::Labels,
        Plot::Sizes,
    ];

    /// The file name without extension.
    pub fn name(self) -> &'static str {
        match self {
            Plot::Rooms => "rooms",
            Plot::Tiers => "tiers",
            Plot::ActionFunction => "action_function",
            Plot::Functional => "functional_relations",
            Plot::Spatial => "spatial_relations",
            Plot::Labels => "labels",
            Plot::Sizes => "graph_sizes",
        }
    }

    fn size(self, s: &Stats, top: usize) -> (u32, u32) {
        let rows = match self {
            Plot::Rooms => s.rooms.len(),
            Plot::Tiers => s.tiers.len(),
            Plot::Functional => s.functional.len(),
            Plot::Spatial => s.spatial.len(),
            Plot::Labels => s.labels.len().min(top),
            Plot::ActionFunction => s.function_types.len(),
            Plot::Sizes => return (900, 480),
        };
        (900, (140 + 34 * rows as u32).max(320))
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    unit: &str,
    rows: &[(String, usize, RGBColor)],
) -> DrawResult<DB> {
    area.fill(&WHITE)?;
    let n = rows.len().max(1);
    let max = rows.iter().map(|r| r.1).max().unwrap_or(0).max(1);
    let longest = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(4);
    // Rows top to bottom in the given order: row i sits at n - 1 - i. An
    // integer range's segments include its end, hence `0..n - 1`.
    let name_at = |v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(y) if *y < n => rows
            .get(n - 1 - *y)
            .map(|r| r.0.clone())
            .unwrap_or_default(),
        _ => String::new(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 26))
        .margin(18)
        .x_label_area_size(52)
        .y_label_area_size(20 + 9 * longest as u32)
        .build_cartesian_2d(0..(max + max / 8 + 1), (0..n - 1).into_segmented())?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .y_label_formatter(&name_at)
        .x_desc(unit)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    chart.draw_series(
        Histogram::horizontal(&chart)
            .style_func(|y, _| {
                let i = n
                    - 1
                    - match y {
                        SegmentValue::Exact(v) | SegmentValue::CenterOf(v) => (*v).min(n - 1),
                        SegmentValue::Last => n - 1,
                    };
                rows.get(i).map_or(BAR, |r| r.2).filled()
            })
            .margin(6)
            .data(rows.iter().enumerate().map(|(i, r)| (n - 1 - i, r.1))),
    )?;
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| {
        Text::new(
            format!(" {}", r.1),
            (r.1, SegmentValue::CenterOf(n - 1 - i)),
            (FAMILY, 15).into_font().color(&BLACK),
        )
    }))?;
    area.present()
}

fn heat<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &Stats) -> DrawResult<DB> {
    area.fill(&WHITE)?;
    // Rows: function types (long names on the y axis); columns: action types.
    let (cols, rows) = (s.action_types.len(), s.function_types.len());
    let max = s
        .action_function
        .iter()
        .flatten()
        .copied()
        .max()
        .unwrap_or(0)
        .max(1);
    let longest = s.function_types.iter().map(|f| f.len()).max().unwrap_or(8);
    let col_name = |v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(x) => s.action_types.get(*x).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    let row_name = |v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(y) if *y < rows => s
            .function_types
            .get(rows - 1 - *y)
            .cloned()
            .unwrap_or_default(),
        _ => String::new(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption("graphs by action type and function type", (FAMILY, 26))
        .margin(18)
        .x_label_area_size(56)
        .y_label_area_size(20 + 9 * longest as u32)
        .build_cartesian_2d(
            (0..cols - 1).into_segmented(),
            (0..rows - 1).into_segmented(),
        )?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(cols)
        .y_labels(rows)
        .x_label_formatter(&col_name)
        .y_label_formatter(&row_name)
        .x_desc("action type")
        .y_desc("function type")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    let mut cells = Vec::new();
    for (a, row) in s.action_function.iter().enumerate() {
        for (f, v) in row.iter().enumerate() {
            cells.push((a, rows - 1 - f, *v));
        }
    }
    chart.draw_series(cells.iter().map(|&(x, y, v)| {
        let t = v as f64 / max as f64;
        let shade = |lo: f64, hi: f64| (lo + (hi - lo) * t).round() as u8;
        let c = RGBColor(shade(245.0, 9.0), shade(246.0, 90.0), shade(250.0, 180.0));
        Rectangle::new(
            [
                (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
            ],
            c.filled(),
        )
    }))?;
    chart.draw_series(cells.iter().filter(|c| c.2 > 0).map(|&(x, y, v)| {
        let color = if v as f64 / max as f64 > 0.5 {
            WHITE
        } else {
            BLACK
        };
        Text::new(
            v.to_string(),
            (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
            (FAMILY, 17)
                .into_font()
                .color(&color)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
        )
    }))?;
    area.present()
}

fn sizes<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &Stats) -> DrawResult<DB> {
    area.fill(&WHITE)?;
    let max = s
        .sizes
        .iter()
        .map(|g| g.nodes.max(g.edges))
        .max()
        .unwrap_or(0);
    let mut nodes = vec![0usize; max + 1];
    let mut edges = vec![0usize; max + 1];
    for g in &s.sizes {
        nodes[g.nodes] += 1;
        edges[g.edges] += 1;
    }
    let top = nodes
        .iter()
        .chain(&edges)
        .copied()
        .max()
        .unwrap_or(0)
        .max(1);
    let mut chart = ChartBuilder::on(area)
        .caption("nodes and edges per graph", (FAMILY, 26))
        .margin(18)
        .x_label_area_size(52)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(max as f64 + 0.5), 0f64..(top as f64 * 1.12 + 0.5))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels((max + 1).min(30))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round() as i64)
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| format!("{}", v.round() as i64))
        .x_desc("count in one graph")
        .y_desc("graphs")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 17))
        .draw()?;
    let series = [
        ("nodes", &nodes, BAR, -0.38),
        ("edges", &edges, RGBColor(225, 112, 85), 0.0),
    ];
    for (name, counts, color, off) in series {
        chart
            .draw_series(
                counts
                    .iter()
                    .enumerate()
                    .filter(|c| *c.1 > 0)
                    .map(|(k, v)| {
                        let x = k as f64 + off;
                        Rectangle::new([(x, 0.0), (x + 0.38, *v as f64)], color.filled())
                    }),
            )?
            .label(name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FAMILY, 16))
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .draw()?;
    area.present()
}

fn rgb(c: [u8; 4]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn draw<DB: DrawingBackend>(
    plot: Plot,
    s: &Stats,
    top: usize,
    area: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    let plain = |m: &indexmap::IndexMap<String, usize>| -> Vec<(String, usize, RGBColor)> {
        m.iter().map(|(k, v)| (k.clone(), *v, BAR)).collect()
    };
    match plot {
        Plot::Rooms => bars(area, "graphs per room type", "graphs", &plain(&s.rooms)),
        Plot::Tiers => bars(area, "graphs per tier", "graphs", &plain(&s.tiers)),
        Plot::Functional => {
            let rows: Vec<_> = s
                .functional
                .iter()
                .map(|(k, v)| {
                    let c = FunctionalRelation::ALL
                        .iter()
                        .find(|f| f.as_str() == k)
                        .map_or(RGBColor(150, 150, 150), |f| rgb(relation_color(*f)));
                    (k.clone(), *v, c)
                })
                .collect();
            bars(area, "edges per functional relation", "edges", &rows)
        }
        Plot::Spatial => bars(
            area,
            "edges per spatial relation",
            "edges",
            &plain(&s.spatial),
        ),
        Plot::Labels => {
            let rows: Vec<_> = s
                .top_labels(top)
                .into_iter()
                .map(|(k, v)| (k.to_string(), v, BAR))
                .collect();
            let title = format!(
                "nodes per object label (top {} of {})",
                rows.len(),
                s.labels.len()
            );
            bars(area, &title, "nodes", &rows)
        }
        Plot::ActionFunction => heat(area, s),
        Plot::Sizes => sizes(area, s),
    }
}

/// Draws one plot as a PNG into memory (RGB pixels, row by row).
pub fn render_rgb(plot: Plot, s: &Stats, top: usize) -> Result<(u32, u32, Vec<u8>), String> {
    register_font();
    let (w, h) = plot.size(s, top);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(plot, s, top, &area).map_err(|e| e.to_string())?;
    }
    Ok((w, h, buf))
}

/// Writes every plot to `dir` as `NAME.svg` and `NAME.png`; returns the
/// files written.
pub fn write_plots(dir: &Path, s: &Stats, top: usize) -> Result<Vec<PathBuf>, VizError> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|source| VizError::Io {
        what: "create",
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for plot in Plot::ALL {
        let size = plot.size(s, top);
        let svg = dir.join(format!("{}.svg", plot.name()));
        let err = |path: &Path, e: String| VizError::Plot {
            path: path.to_path_buf(),
            message: e,
        };
        {
            let area = SVGBackend::new(&svg, size).into_drawing_area();
            draw(plot, s, top, &area).map_err(|e| err(&svg, e.to_string()))?;
        }
        out.push(svg);
        let png = dir.join(format!("{}.png", plot.name()));
        {
            let area = BitMapBackend::new(&png, size).into_drawing_area();
            draw(plot, s, top, &area).map_err(|e| err(&png, e.to_string()))?;
        }
        out.push(png);
    }
    Ok(out)
}
