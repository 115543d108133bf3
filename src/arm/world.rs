//! The physical world a simulated arm acts in: the held and the environment part in millimetres,
//! the Coulomb friction between them, and how they differ from the models a program was written
//! for — a clearance (the held part made smaller across every face) or the parts of another
//! scene. apo's simulator is built on it (`apo run`, `apo replay`, `apo serve-sim`), and
//! `apo world` writes it as convex pieces for an external engine (docs/world.md).

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::geom::convex::{self, ConvexPiece, DecompositionError};
use crate::geom::offset::{self, OffsetError};
use crate::geom::{GeometryError, Polyhedron, Pose, TriangleMesh};
use crate::observe::{self, Demonstration, ObserveError};

/// The two parts of a scene as its models give them, in millimetres.
#[derive(Debug, Clone, PartialEq)]
pub struct Parts {
    pub held: Part,
    pub environment: Part,
    /// The scene's Coulomb coefficient, if it sets one.
    pub friction: Option<f64>,
    /// The scene file or pose list the parts come from.
    pub source: PathBuf,
}

/// One part: its name in the scene, its model file and its mesh (mm, the part's own frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub name: String,
    pub model: PathBuf,
    pub mesh: TriangleMesh,
}

impl Parts {
    /// The parts of a loaded demonstration, rescaled to millimetres.
    pub fn of_demonstration(demonstration: &Demonstration) -> Parts {
        let scale = demonstration.units.in_metres() * 1e3;
        let part = |object: &observe::SceneObject| {
            let mut mesh = object.mesh.clone();
            if scale != 1.0 {
                for v in &mut mesh.vertices {
                    v.coords *= scale;
                }
            }
            Part {
                name: object.name.clone(),
                model: object.model.clone(),
                mesh,
            }
        };
        Parts {
            held: part(&demonstration.held),
            environment: part(&demonstration.environment),
            friction: demonstration.friction,
            source: demonstration.source.clone(),
        }
    }
}

/// How the world differs from the program's scene.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldOptions {
    /// The Coulomb coefficient (default: the scene's `friction`, else 0).
    pub friction: Option<f64>,
    /// mm: the held part is made this much smaller across every pair of opposite faces (each
    /// face moves in by half of it), so that a fit its model makes exact has this clearance.
    pub clearance: f64,
    /// The parts come from this scene or pose list instead of the program's (same part names).
    pub parts: Option<PathBuf>,
}

/// Why the world could not be built.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum WorldError {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Parts(Box<ObserveError>),
    #[error("the friction coefficient must be a non-negative number, not {0}")]
    #[diagnostic(
        code(apo::world::friction),
        help("give the Coulomb coefficient between the parts, e.g. `--friction 0.3` (0 for none)")
    )]
    Friction(f64),
    #[error("the clearance must be a non-negative length, not {0} mm")]
    #[diagnostic(
        code(apo::world::clearance),
        help("give the clearance in millimetres, e.g. `--clearance 0.2`: the held part becomes 0.2 mm smaller across each pair of faces")
    )]
    Clearance(f64),
    #[error("the model {} is not a usable solid: {source}", model.display())]
    #[diagnostic(
        code(apo::world::geometry),
        help("models must be closed, consistently oriented solids")
    )]
    Geometry {
        model: PathBuf,
        source: GeometryError,
    },
    #[error("cannot give {} a clearance of {clearance} mm: {source}", model.display())]
    #[diagnostic(
        code(apo::world::offset),
        help("a smaller clearance may fit the part's smallest feature; otherwise give the parts a scene of their own (`--parts SCENE`)")
    )]
    Offset {
        model: PathBuf,
        clearance: f64,
        source: OffsetError,
    },
    #[error("the parts of {} are {found}, not {expected} as in the program's scene", source_file.display())]
    #[diagnostic(
        code(apo::world::names),
        help("the scene given to `--parts` must name its held and environment objects as the program's scene does")
    )]
    Names {
        source_file: PathBuf,
        found: String,
        expected: String,
    },
    #[error("cannot split {} into convex pieces: {source}", model.display())]
    #[diagnostic(
        code(apo::world::decomposition),
        help(
            "a model with many small faces (a tessellated curve) has too many pieces; simplify it"
        )
    )]
    Decomposition {
        model: PathBuf,
        source: DecompositionError,
    },
}

/// The parts a simulated arm moves and collides, and the friction between them.
#[derive(Debug, Clone)]
pub struct World {
    pub held: Polyhedron,
    pub environment: Polyhedron,
    /// The Coulomb coefficient between the held part and the environment.
    pub friction: f64,
    /// mm: how much smaller than its model the held part is.
    pub clearance: f64,
    /// The parts as modelled (the clearance applied to `held`'s mesh).
    parts: Parts,
}

impl World {
    /// The world of a program's (or a demonstration's) `scene` parts, as `options` change it.
    pub fn new(scene: &Parts, options: &WorldOptions) -> Result<World, WorldError> {
        let mut parts = match &options.parts {
            None => scene.clone(),
            Some(path) => {
                let other = load_parts(path)?;
                let names = |p: &Parts| format!("`{}` in `{}`", p.held.name, p.environment.name);
                if (other.held.name.as_str(), other.environment.name.as_str())
                    != (scene.held.name.as_str(), scene.environment.name.as_str())
                {
                    return Err(WorldError::Names {
                        source_file: path.clone(),
                        found: names(&other),
                        expected: names(scene),
                    });
                }
                other
            }
        };
        let friction = options.friction.or(parts.friction).unwrap_or(0.0);
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(WorldError::Friction(friction));
        }
        let clearance = options.clearance;
        if !(clearance.is_finite() && clearance >= 0.0) {
            return Err(WorldError::Clearance(clearance));
        }
        if clearance > 0.0 {
            parts.held.mesh =
                offset::offset_faces(&parts.held.mesh, -clearance / 2.0).map_err(|source| {
                    WorldError::Offset {
                        model: parts.held.model.clone(),
                        clearance,
                        source,
                    }
                })?;
        }
        let solid = |part: &Part| {
            Polyhedron::from_mesh(&part.mesh).map_err(|source| WorldError::Geometry {
                model: part.model.clone(),
                source,
            })
        };
        Ok(World {
            held: solid(&parts.held)?,
            environment: solid(&parts.environment)?,
            friction,
            clearance,
            parts,
        })
    }

    /// The world as JSON for an external engine (docs/world.md): both parts as convex pieces,
    /// the friction, and the held part's start pose if given.
    pub fn to_json(&self, start: Option<&Pose>) -> Result<serde_json::Value, WorldError> {
        let object = |name: &str, model: &Path, solid: &Polyhedron| {
            let pieces = convex::decompose(solid).map_err(|source| WorldError::Decomposition {
                model: model.to_path_buf(),
                source,
            })?;
            Ok::<_, WorldError>(json!({
                "name": name,
                "model": model.display().to_string(),
                "pieces": pieces.iter().map(piece_json).collect::<Vec<_>>(),
            }))
        };
        let mut world = json!({
            "format": "apo-world",
            "version": 1,
            "units": "mm",
            "source": self.parts.source.display().to_string(),
            "environment": object(&self.parts.environment.name, &self.parts.environment.model, &self.environment)?,
            "held": object(&self.parts.held.name, &self.parts.held.model, &self.held)?,
            "friction": self.friction,
            "clearance": self.clearance,
        });
        if let Some(pose) = start {
            // As the remote protocol writes poses: x y z (mm), then the quaternion, scalar last.
            let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
            world["start"] = json!([t.x, t.y, t.z, q.i, q.j, q.k, q.w]);
        }
        Ok(world)
    }
}

fn piece_json(piece: &ConvexPiece) -> serde_json::Value {
    json!({
        "vertices": piece.vertices.iter().map(|v| [v.x, v.y, v.z]).collect::<Vec<_>>(),
        "planes": piece.planes.iter().map(|p| [p.normal.x, p.normal.y, p.normal.z, p.offset]).collect::<Vec<_>>(),
        "outer": piece.outer,
    })
}

fn load_parts(path: &Path) -> Result<Parts, WorldError> {
    let demonstration = observe::load(path).map_err(|e| WorldError::Parts(Box::new(e)))?;
    Ok(Parts::of_demonstration(&demonstration))
}
