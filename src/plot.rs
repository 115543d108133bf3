//! Figures as SVG text: the DOF timeline of a recognised demonstration, in the style of the
//! paper's Fig. 19 (per state the maintaining / detaching / constraining DOFs in translation and
//! rotation, the restricted DOFs, and each transition's statement).

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::dof::Triple;
use crate::recognize::Recognition;

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot draw the figure: {0}")]
#[diagnostic(
    code(apo::plot),
    help("this is a bug in apo's plotting; please report it with the demonstration")
)]
pub struct PlotError(String);

fn fail(error: impl std::fmt::Display) -> PlotError {
    PlotError(error.to_string())
}

/// The series' legend at `position`, framed on a light background.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(fail)
}

const MAINTAINING: RGBColor = RGBColor(76, 153, 0);
const DETACHING: RGBColor = RGBColor(240, 160, 40);
const CONSTRAINING: RGBColor = RGBColor(200, 40, 40);
const SINGULAR: RGBColor = RGBColor(120, 120, 220);

/// The DOF timeline of `recognition` as an SVG document.
pub fn dof_timeline(recognition: &Recognition, title: &str) -> Result<String, PlotError> {
    let states = &recognition.states;
    let columns = states.len().max(1);
    let width = (140 + 110 * columns) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, 580)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(fail)?;
        let (top, rest) = root.split_vertically(400);
        let (bottom, _key) = rest.split_vertically(120);
        let panels = top.split_evenly((2, 1));
        for (panel, (name, component)) in panels.iter().zip([("translation", 0), ("rotation", 1)]) {
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(if component == 1 { 36 } else { 4 })
                .y_label_area_size(90)
                .build_cartesian_2d(0f64..columns as f64, 0f64..3f64)
                .map_err(fail)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .disable_x_axis()
                .y_labels(4)
                .y_desc(name)
                .draw()
                .map_err(fail)?;
            for (i, state) in states.iter().enumerate() {
                let triple: &Triple = if component == 0 {
                    &state.indices.translation
                } else {
                    &state.indices.rotation
                };
                let x0 = i as f64 + 0.12;
                let x1 = i as f64 + 0.88;
                let mut base = 0.0;
                for (count, colour) in [
                    (triple.maintaining, MAINTAINING),
                    (triple.detaching, DETACHING),
                    (triple.constraining, CONSTRAINING),
                ] {
                    let top = base + count as f64;
                    if count > 0 {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(x0, base), (x1, top)],
                                colour.filled(),
                            )))
                            .map_err(fail)?;
                    }
                    base = top;
                }
                // Singular DOFs: the part of the maintaining ones that the alternatives restrict.
                let singular = state.indices.singular[component];
                if singular > 0 {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0, 0.0), (x0 + 0.12, singular.min(3) as f64)],
                            SINGULAR.filled(),
                        )))
                        .map_err(fail)?;
                }
            }
            if component == 1 {
                for (i, state) in states.iter().enumerate() {
                    let label = match state.frames {
                        Some([a, b]) if a == b => format!("{a}"),
                        Some([a, b]) => format!("{a}–{b}"),
                        None => "inserted".to_string(),
                    };
                    chart
                        .draw_series(std::iter::once(Text::new(
                            label,
                            (i as f64 + 0.5, -0.35),
                            ("sans-serif", 13).into_font().color(&BLACK).pos(
                                plotters::style::text_anchor::Pos::new(
                                    plotters::style::text_anchor::HPos::Center,
                                    plotters::style::text_anchor::VPos::Top,
                                ),
                            ),
                        )))
                        .map_err(fail)?;
                }
            }
        }

        // Restricted DOFs and the statements between the states.
        let mut chart = ChartBuilder::on(&bottom)
            .margin(8)
            .x_label_area_size(44)
            .y_label_area_size(90)
            .build_cartesian_2d(0f64..columns as f64, 0f64..3.5f64)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .y_labels(4)
            .y_desc("restricted")
            .draw()
            .map_err(fail)?;
        for (component, colour, name) in [(0, BLUE, "t_r"), (1, MAGENTA, "r_r")] {
            let points: Vec<(f64, f64)> = states
                .iter()
                .enumerate()
                .flat_map(|(i, s)| {
                    let r = s.indices.restricted[component] as f64 + 0.05 * component as f64;
                    [(i as f64 + 0.1, r), (i as f64 + 0.9, r)]
                })
                .collect();
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(3)))
                .map_err(fail)?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(3))
                });
        }
        for transition in &recognition.transitions {
            let x = transition.to as f64;
            chart
                .draw_series(std::iter::once(Text::new(
                    transition.statement.as_str().to_string(),
                    (x, -0.3),
                    ("sans-serif", 12).into_font().color(&BLACK).pos(
                        plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Top,
                        ),
                    ),
                )))
                .map_err(fail)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        // Colour key along the bottom edge.
        let mut x = 100;
        for (label, colour) in [
            ("maintaining", MAINTAINING),
            ("detaching", DETACHING),
            ("constraining", CONSTRAINING),
            ("singular (of the maintaining)", SINGULAR),
        ] {
            root.draw(&Rectangle::new([(x, 514), (x + 14, 528)], colour.filled()))
                .map_err(fail)?;
            root.draw(&Text::new(label, (x + 20, 515), ("sans-serif", 13)))
                .map_err(fail)?;
            x += 40 + 8 * label.len() as i32;
        }
        root.present().map_err(fail)?;
    }
    Ok(svg)
}

/// One statement of a run, for the force plot: when it began (s) and its label.
#[derive(Debug, Clone, PartialEq)]
pub struct StatementMark {
    pub start: f64,
    pub label: String,
}

/// The contact force against time of a run (`|f|` and its components, N) as an SVG document,
/// with a vertical line and the statement's label where each statement begins.
pub fn force_timeline(
    times: &[f64],
    forces: &[[f64; 3]],
    marks: &[StatementMark],
    title: &str,
) -> Result<String, PlotError> {
    let end = times.last().copied().unwrap_or(1.0).max(1e-3);
    let magnitude: Vec<f64> = forces
        .iter()
        .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
        .collect();
    let top = magnitude.iter().copied().fold(1.0, f64::max) * 1.15;
    let bottom = forces
        .iter()
        .flat_map(|f| f.iter().copied())
        .fold(0.0, f64::min)
        * 1.15;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(fail)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..end, bottom..top)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("contact force (N)")
            .draw()
            .map_err(fail)?;
        let series = |values: Vec<f64>| times.iter().copied().zip(values).collect::<Vec<_>>();
        for (values, colour, name) in [
            (magnitude.clone(), BLACK, "|f|"),
            (forces.iter().map(|f| f[0]).collect(), RED, "fx"),
            (forces.iter().map(|f| f[1]).collect(), GREEN, "fy"),
            (forces.iter().map(|f| f[2]).collect(), BLUE, "fz"),
        ] {
            let width = if name == "|f|" { 2 } else { 1 };
            chart
                .draw_series(LineSeries::new(series(values), colour.stroke_width(width)))
                .map_err(fail)?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(width))
                });
        }
        for (i, mark) in marks.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    [(mark.start, bottom), (mark.start, top)],
                    BLACK.mix(0.3).stroke_width(1),
                ))
                .map_err(fail)?;
            // Labels alternate in height so that short statements stay readable.
            let y = top - (top - bottom) * (0.04 + 0.05 * (i % 2) as f64);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{} {}", i + 1, mark.label),
                    (mark.start, y),
                    ("sans-serif", 12),
                )))
                .map_err(fail)?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(fail)?;
    }
    Ok(svg)
}
