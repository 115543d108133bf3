//! `apo analyze DEMO --frame N [--json] [--tolerance T]`: one frame's contacts, corrected pose
//! and DOF indices.

use std::fmt::Write;
use std::path::Path;

use serde_json::json;

use super::Output;
use crate::analysis::{FrameAnalysis, Scene, ToleranceChoice};
use crate::contact::{Contact, SingularKind};
use crate::geom::Pose;

pub fn run(
    demo: &Path,
    frame: usize,
    json: bool,
    tolerance: Option<f64>,
) -> miette::Result<Output> {
    let (mut scene, choice) = Scene::load_estimating(demo, tolerance)?;
    let observed = scene.frame(frame)?.held_in_environment;
    let analysis = scene.analyzer.analyze(&observed)?;
    let stdout = if json {
        json_report(frame, &analysis, &choice)
    } else {
        readable_report(&scene, frame, &analysis, &choice)
    };
    Ok(Output {
        stdout,
        stderr: super::compile::tolerance_warning(&choice, scene.demonstration.units.symbol()),
        status: 0,
    })
}

fn json_report(frame: usize, analysis: &FrameAnalysis, choice: &ToleranceChoice) -> String {
    let report = json!({
        "frame": frame,
        "tolerance": choice.json(),
        "contacts": crate::json::contacts(&analysis.contacts, None),
        "indices": crate::json::indices(&analysis.indices),
        "corrected_pose": crate::json::pose(&analysis.corrected),
        "observed_pose": crate::json::pose(&analysis.observed),
    });
    format!("{report:#}\n")
}

fn readable_report(
    scene: &Scene,
    frame: usize,
    analysis: &FrameAnalysis,
    choice: &ToleranceChoice,
) -> String {
    let demo = &scene.demonstration;
    let unit = demo.units.symbol();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "frame {frame} of {}: {} in {}",
        demo.frames.len(),
        demo.held.name,
        demo.environment.name,
    );
    let _ = writeln!(out, "{}", choice.describe(unit));
    let _ = writeln!(
        out,
        "observed pose   {}",
        describe_pose(&analysis.observed, unit)
    );
    let _ = writeln!(
        out,
        "corrected pose  {}",
        describe_pose(&analysis.corrected, unit)
    );
    let contacts = &analysis.contacts;
    let _ = writeln!(out, "contacts: {}", contacts.contacts.len());
    if !contacts.contacts.is_empty() {
        let _ = writeln!(
            out,
            "  kind  held  env   point ({unit})                 normal                    gap ({unit})"
        );
    }
    for c in contacts.regular() {
        let _ = writeln!(out, "  {}", describe_contact(c));
    }
    for (g, group) in contacts.groups.iter().enumerate() {
        let kind = match group.kind {
            SingularKind::VertexVertex => "vertex-vertex",
            SingularKind::VertexEdge => "vertex-edge",
            SingularKind::EdgeVertex => "edge-vertex",
        };
        let _ = writeln!(
            out,
            "  singular group {g}: {kind}, held {} on {}, any one of:",
            group.held_feature, group.env_feature
        );
        for c in contacts.alternatives(g) {
            let _ = writeln!(out, "    {}", describe_contact(c));
        }
    }
    if !analysis.dropped.is_empty() {
        let pairs: Vec<String> = analysis
            .dropped
            .iter()
            .map(|(kind, held, env)| format!("{kind:?} {held}-{env}"))
            .collect();
        let _ = writeln!(
            out,
            "dropped (within tolerance, not satisfiable with the rest): {}",
            pairs.join(", ")
        );
    }
    let _ = writeln!(out, "indices: {}", analysis.indices);
    out
}

fn describe_pose(pose: &Pose, unit: &str) -> String {
    let t = pose.translation.vector;
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    format!(
        "position [{:.3}, {:.3}, {:.3}] {unit}, roll-pitch-yaw [{:.2}, {:.2}, {:.2}] deg",
        clean_zero(t.x),
        clean_zero(t.y),
        clean_zero(t.z),
        clean_zero(roll.to_degrees()),
        clean_zero(pitch.to_degrees()),
        clean_zero(yaw.to_degrees())
    )
}

fn describe_contact(c: &Contact) -> String {
    let kind = format!("{:?}", c.kind);
    format!(
        "{kind:<5} {:<5} {:<5} [{:>8.3}, {:>8.3}, {:>8.3}]  [{:>6.3}, {:>6.3}, {:>6.3}]  {:>8.4}",
        c.held_feature.to_string(),
        c.env_feature.to_string(),
        clean_zero(c.point.x),
        clean_zero(c.point.y),
        clean_zero(c.point.z),
        clean_zero(c.normal.x),
        clean_zero(c.normal.y),
        clean_zero(c.normal.z),
        clean_zero(c.gap)
    )
}

/// Avoids printing `-0.000` for values that are zero to the printed precision.
fn clean_zero(x: f64) -> f64 {
    if x.abs() < 5e-5 {
        0.0
    } else {
        x
    }
}
