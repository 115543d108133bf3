//! The diagnostics of demonstration loading: every variant names its file, and carries a labelled
//! span over the file's text where the problem has a location.

use std::path::PathBuf;

use miette::{NamedSource, SourceSpan};

use crate::geom::import::ImportError;

/// Why a demonstration (scene, trajectory, Motive export or pose list) could not be loaded.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ObserveError {
    #[error("cannot read {}: {error}", path.display())]
    #[diagnostic(
        code(apo::observe::read),
        help("check that the file exists, is a file and is readable")
    )]
    Read {
        path: PathBuf,
        /// Part of the message, not a separate cause, so that reports do not repeat it.
        error: std::io::Error,
    },

    #[error("{}: not a demonstration file", path.display())]
    #[diagnostic(
        code(apo::observe::unknown_kind),
        help("a demonstration is a scene file (.toml) or an APO pose list (.list)")
    )]
    UnknownKind { path: PathBuf },

    #[error("{}: {message}", path.display())]
    #[diagnostic(code(apo::observe::scene))]
    Scene {
        path: PathBuf,
        message: String,
        #[help]
        help: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("{label}")]
        span: Option<SourceSpan>,
        label: &'static str,
    },

    #[error("{}: unknown units {units:?}", path.display())]
    #[diagnostic(
        code(apo::observe::units),
        help("units must be \"mm\" (millimetres) or \"m\" (metres)")
    )]
    UnknownUnits {
        path: PathBuf,
        units: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not a known unit")]
        span: SourceSpan,
    },

    #[error("{}: the tolerance must be a positive number, not {value}", path.display())]
    #[diagnostic(
        code(apo::observe::tolerance),
        help("the tolerance is the contact distance in scene units, e.g. 0.5 for half a millimetre in a mm scene")
    )]
    BadTolerance {
        path: PathBuf,
        value: f64,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not positive and finite")]
        span: SourceSpan,
    },

    #[error("{}: the friction coefficient must be a non-negative number, not {value}", path.display())]
    #[diagnostic(
        code(apo::observe::friction),
        help("`friction` is the Coulomb coefficient between the held part and the environment, e.g. 0.3 (0 for none)")
    )]
    BadFriction {
        path: PathBuf,
        value: f64,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not a non-negative, finite number")]
        span: SourceSpan,
    },

    #[error("{}: the {role} object {name:?} is not defined", path.display())]
    #[diagnostic(
        code(apo::observe::unknown_object),
        help("define it as [objects.{name}], or name one of the defined objects: {defined}")
    )]
    UnknownObject {
        path: PathBuf,
        role: &'static str,
        name: String,
        defined: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("no [objects.{name}] table")]
        span: SourceSpan,
    },

    #[error("{}: {name:?} is both the held and the environment object", path.display())]
    #[diagnostic(
        code(apo::observe::held_is_environment),
        help("the held object is the one the hand moves; the environment is another object, whose frame the analysis uses")
    )]
    HeldIsEnvironment {
        path: PathBuf,
        name: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("the held object")]
        held: SourceSpan,
        #[label("the same object again")]
        environment: SourceSpan,
    },

    #[error("{}: object {name:?} is neither the held nor the environment object", path.display())]
    #[diagnostic(
        code(apo::observe::extra_object),
        help("a scene has exactly two objects; merge extra fixed parts into the environment model, or remove [objects.{name}]")
    )]
    ExtraObject {
        path: PathBuf,
        name: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not used")]
        span: SourceSpan,
    },

    #[error("{}: object {name:?} has {problem}", path.display())]
    #[diagnostic(
        code(apo::observe::pose_source),
        help("give an object either `trajectory = \"FILE.csv\"` (a pose per frame) or `pose = [x, y, z, qx, qy, qz, qw]` (fixed), not both")
    )]
    PoseSource {
        path: PathBuf,
        name: String,
        problem: &'static str,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("this object")]
        span: SourceSpan,
    },

    #[error("{}: the pose of object {name:?} is malformed: {problem}", path.display())]
    #[diagnostic(
        code(apo::observe::fixed_pose),
        help("a fixed pose is seven finite numbers: the position x, y, z in scene units, then the unit quaternion qx, qy, qz, qw")
    )]
    FixedPose {
        path: PathBuf,
        name: String,
        problem: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("here")]
        span: SourceSpan,
    },

    #[error("{}: object {name:?} names rigid body {body:?}, but its trajectory is not a Motive export", path.display())]
    #[diagnostic(
        code(apo::observe::body_without_motive),
        help("`body` picks a rigid body in an OptiTrack Motive CSV export; remove it for a plain `time,x,y,z,qx,qy,qz,qw` trajectory or a fixed pose")
    )]
    BodyWithoutMotive {
        path: PathBuf,
        name: String,
        body: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not used")]
        span: SourceSpan,
    },

    #[error("{}: cannot read {what} {} of object {name:?}: {error}", path.display(), file.display())]
    #[diagnostic(
        code(apo::observe::missing_file),
        help("paths in a scene are relative to the scene file's directory; the file must be UTF-8 text")
    )]
    MissingFile {
        path: PathBuf,
        name: String,
        what: &'static str,
        file: PathBuf,
        error: std::io::Error,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("referenced here")]
        span: SourceSpan,
    },

    #[error("{}: cannot load the model {} of object {name:?}", path.display(), model.display())]
    #[diagnostic(
        code(apo::observe::model),
        help("the model file's own error says what is wrong with it")
    )]
    Model {
        path: PathBuf,
        name: String,
        model: PathBuf,
        #[source]
        #[diagnostic_source]
        source: ImportError,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("referenced here")]
        span: SourceSpan,
    },

    #[error("{}: the header must be `time,x,y,z,qx,qy,qz,qw`", path.display())]
    #[diagnostic(
        code(apo::observe::trajectory_header),
        help("a trajectory has the header `time,x,y,z,qx,qy,qz,qw` and one row per frame; an OptiTrack Motive export starts with `Format Version`")
    )]
    TrajectoryHeader {
        path: PathBuf,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("found this")]
        span: SourceSpan,
    },

    #[error("{}:{line}: {problem}", path.display())]
    #[diagnostic(code(apo::observe::trajectory_cell))]
    TrajectoryCell {
        path: PathBuf,
        line: u64,
        problem: String,
        #[help]
        help: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("here")]
        span: SourceSpan,
    },

    #[error("{}:{line}: the quaternion has norm {norm}, not 1", path.display())]
    #[diagnostic(
        code(apo::observe::quaternion),
        help("orientations are unit quaternions (x, y, z, w); a norm within 1% of 1 is normalised, anything else is taken as a corrupt row")
    )]
    Quaternion {
        path: PathBuf,
        line: u64,
        norm: f64,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not a unit quaternion")]
        span: SourceSpan,
    },

    #[error("{}: the trajectory has no frames", path.display())]
    #[diagnostic(
        code(apo::observe::empty_trajectory),
        help("add one row per frame below the header")
    )]
    EmptyTrajectory {
        path: PathBuf,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("no rows after this")]
        span: Option<SourceSpan>,
    },

    #[error("{}:{line}: time {time} does not increase (the row before has {previous})", path.display())]
    #[diagnostic(
        code(apo::observe::time_order),
        help("rows must be in recording order, with strictly increasing time stamps")
    )]
    TimeNotIncreasing {
        path: PathBuf,
        line: u64,
        time: f64,
        previous: f64,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("not after the previous row")]
        span: SourceSpan,
    },

    #[error("{}: the held object's trajectory has {held_frames} frames, the environment's {environment_frames}", path.display())]
    #[diagnostic(
        code(apo::observe::frame_count),
        help("both trajectories must come from the same recording, one row per frame each")
    )]
    FrameCountMismatch {
        path: PathBuf,
        held_frames: usize,
        environment_frames: usize,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("{held_frames} frames")]
        held: SourceSpan,
        #[label("{environment_frames} frames")]
        environment: SourceSpan,
    },

    #[error("{}: {problem}", path.display())]
    #[diagnostic(code(apo::observe::motive))]
    Motive {
        path: PathBuf,
        problem: String,
        #[help]
        help: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("{label}")]
        span: Option<SourceSpan>,
        label: &'static str,
    },

    #[error("{}: rigid body {body:?} is occluded in every frame", path.display())]
    #[diagnostic(
        code(apo::observe::all_occluded),
        help("the body is never tracked in this export; check the body name, the export range and the recording")
    )]
    AllOccluded { path: PathBuf, body: String },

    #[error("{}: the held and the environment body are never tracked in the same frame", path.display())]
    #[diagnostic(
        code(apo::observe::never_together),
        help("every frame has one of the two bodies occluded; check the recording")
    )]
    NeverTogether { path: PathBuf },

    #[error("{}: {problem}", path.display())]
    #[diagnostic(code(apo::observe::pose_list))]
    PoseList {
        path: PathBuf,
        problem: String,
        #[help]
        help: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("here")]
        span: SourceSpan,
    },
}
