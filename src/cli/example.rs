//! `apo example NAME DIR [--noise MM,DEG] [--seed N]`: writes a shipped synthetic task (with
//! its shipped recording's noise unless told otherwise).

use std::path::Path;

use miette::{miette, IntoDiagnostic, WrapErr};

use crate::synth::{synthetic, Noise, EXAMPLES};

pub fn run(
    name: &str,
    dir: &Path,
    noise: Option<&str>,
    seed: u64,
    frames: Option<usize>,
) -> miette::Result<String> {
    let demo = synthetic(name).ok_or_else(|| {
        miette!(
            code = "apo::example",
            help = format!("the examples are: {}", EXAMPLES.join(", ")),
            "there is no example called `{name}`"
        )
    })?;
    let demo = match frames {
        Some(frames) => demo.resampled(frames),
        None => demo,
    };
    let noise = match noise {
        Some(text) => parse_noise(text)?,
        None => demo.noise,
    };
    demo.write_scene(dir, noise, seed)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write the example into {}", dir.display()))?;
    Ok(format!(
        "wrote {} ({} frames) to {}\n",
        demo.name,
        demo.truth.len(),
        dir.join("scene.toml").display()
    ))
}

fn parse_noise(text: &str) -> miette::Result<Noise> {
    let parts: Vec<Option<f64>> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
        })
        .collect();
    match parts.as_slice() {
        [Some(millimetres), Some(degrees)] => Ok(Noise::new(*millimetres, *degrees)),
        _ => Err(miette!(
            code = "apo::example::noise",
            help =
                "give two non-negative numbers: millimetres then degrees, e.g. `--noise 0.5,0.5`",
            "cannot read the noise `{text}`"
        )),
    }
}
