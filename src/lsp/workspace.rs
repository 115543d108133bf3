//! The server's state: the open documents with their latest analysis, and the caches that make
//! an edit cheap. Each scene's geometry is loaded once (again only when its file changes) and
//! each state's contact analysis is kept by pose, so re-checking after an edit analyses only
//! the states whose poses are new; names, types, units and contracts are checked anew.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::SystemTime;

use lsp_types::Uri;

use crate::check::{
    check_text, scene_decl, scene_path, state_pose, AnalysisGeometry, GeometryFailure,
    GeometrySource, SceneInfo, StateFacts, StateGeometry,
};
use crate::geom::Pose;
use crate::lang::ast::{Program, StateDecl};
use crate::lang::Report;

use super::text::{uri_to_path, LineIndex};

/// A pose as an exact key: equal poses (bit for bit) share their analysis.
type PoseKey = [u64; 7];

fn pose_key(pose: &Pose) -> PoseKey {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
}

/// One scene's geometry and the analyses of the poses asked so far.
struct CachedScene {
    /// The scene file's modification time when it was loaded.
    modified: Option<SystemTime>,
    geometry: Result<Box<dyn StateGeometry>, GeometryFailure>,
    facts: HashMap<PoseKey, Result<StateFacts, GeometryFailure>>,
    /// How many poses this scene has analysed (not answered from the cache).
    analysed: usize,
}

impl CachedScene {
    fn facts(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure> {
        let key = pose_key(pose);
        if let Some(known) = self.facts.get(&key) {
            return known.clone();
        }
        let computed = match &mut self.geometry {
            Ok(geometry) => geometry.analyze(pose),
            Err(failure) => Err(failure.clone()),
        };
        self.analysed += 1;
        self.facts.insert(key, computed.clone());
        computed
    }
}

/// A scene's states as the checker sees them, answered from the shared cache.
struct SharedStates(Rc<RefCell<CachedScene>>);

impl StateGeometry for SharedStates {
    fn analyze(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure> {
        self.0.borrow_mut().facts(pose)
    }
}

/// The geometry of every scene the documents name, loaded once, with each state's analysis.
pub struct SceneCache {
    source: Box<dyn GeometrySource>,
    scenes: HashMap<PathBuf, Rc<RefCell<CachedScene>>>,
}

impl SceneCache {
    /// Scenes opened with the contact analysis (`tolerance` overrides the scenes' own, in
    /// scene units), as `apo check` opens them.
    pub fn new(tolerance: Option<f64>) -> SceneCache {
        SceneCache::with_source(Box::new(AnalysisGeometry { tolerance }))
    }

    /// Scenes opened by `source` (tests give hand-written facts).
    pub fn with_source(source: Box<dyn GeometrySource>) -> SceneCache {
        SceneCache {
            source,
            scenes: HashMap::new(),
        }
    }

    fn scene(&mut self, info: &SceneInfo) -> Rc<RefCell<CachedScene>> {
        let modified = std::fs::metadata(&info.path)
            .and_then(|metadata| metadata.modified())
            .ok();
        if let Some(known) = self.scenes.get(&info.path) {
            if known.borrow().modified == modified {
                return known.clone();
            }
        }
        let loaded = Rc::new(RefCell::new(CachedScene {
            modified,
            geometry: self.source.open(info),
            facts: HashMap::new(),
            analysed: 0,
        }));
        self.scenes.insert(info.path.clone(), loaded.clone());
        loaded
    }

    /// The analysis of `state` in the scene at `scene` (loaded already by a check), if the
    /// state has a pose and the scene geometry.
    pub fn state_facts(
        &self,
        scene: &Path,
        state: &StateDecl,
    ) -> Option<Result<StateFacts, GeometryFailure>> {
        let cached = self.scenes.get(scene)?;
        let pose = state_pose(state)?;
        let mut cached = cached.borrow_mut();
        cached.geometry.as_ref().ok()?;
        Some(cached.facts(&pose))
    }

    /// How many poses have been analysed in all scenes (each pose once).
    pub fn analysed(&self) -> usize {
        self.scenes
            .values()
            .map(|scene| scene.borrow().analysed)
            .sum()
    }
}

impl GeometrySource for SceneCache {
    fn open(&mut self, info: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
        let scene = self.scene(info);
        if let Err(failure) = &scene.borrow().geometry {
            return Err(failure.clone());
        }
        Ok(Box::new(SharedStates(scene)))
    }
}

/// An open document and its latest analysis.
pub struct Document {
    pub uri: Uri,
    /// The path the program is checked as: its file, or for an unsaved buffer without one the
    /// URI itself (a scene relative to it cannot be found, which the diagnostics say).
    pub path: PathBuf,
    pub text: String,
    pub lines: LineIndex,
    /// The tree of the latest text that parsed; completion reads its names while the text
    /// being typed does not parse.
    pub last_program: Option<Program>,
    /// Whether `last_program` is the tree of `text`.
    pub parses: bool,
    /// Every problem `apo check` reports on this text.
    pub report: Report,
    /// The scene file the program names, resolved against its path.
    pub scene: Option<PathBuf>,
}

impl Document {
    fn new(uri: Uri, text: String) -> Document {
        let path = uri_to_path(&uri).unwrap_or_else(|| PathBuf::from(uri.as_str()));
        Document {
            uri,
            path,
            lines: LineIndex::new(&text),
            text,
            last_program: None,
            parses: false,
            report: Report::new(),
            scene: None,
        }
    }

    /// Checks the text as `apo check` does, with the scenes from `scenes`.
    fn analyse(&mut self, scenes: &mut SceneCache) {
        self.lines = LineIndex::new(&self.text);
        let checked = check_text(&self.path, self.text.clone(), scenes);
        if let Some(program) = &checked.program {
            self.scene = scene_decl(program).map(|decl| scene_path(&self.path, decl));
        }
        self.parses = checked.program.is_some();
        if checked.program.is_some() {
            self.last_program = checked.program;
        }
        self.report = checked.report;
    }

    /// The tree of the text, when it parses (spans point into `text`).
    pub fn program(&self) -> Option<&Program> {
        self.last_program.as_ref().filter(|_| self.parses)
    }

    /// The state declared as `name`.
    pub fn state(&self, name: &str) -> Option<&StateDecl> {
        self.program()?
            .states()
            .find(|state| state.name.text == name)
    }
}

/// The open documents and the scene cache they share.
pub struct Workspace {
    pub documents: HashMap<Uri, Document>,
    pub scenes: SceneCache,
}

impl Workspace {
    pub fn new(scenes: SceneCache) -> Workspace {
        Workspace {
            documents: HashMap::new(),
            scenes,
        }
    }

    /// Opens (or replaces) a document and analyses it.
    pub fn open(&mut self, uri: Uri, text: String) -> &Document {
        let mut document = Document::new(uri.clone(), text);
        document.analyse(&mut self.scenes);
        self.documents.insert(uri.clone(), document);
        &self.documents[&uri]
    }

    /// Applies `edit` to an open document's text and analyses it again; `None` when the
    /// document is not open.
    pub fn edit(&mut self, uri: &Uri, edit: impl FnOnce(&mut String)) -> Option<&Document> {
        let document = self.documents.get_mut(uri)?;
        edit(&mut document.text);
        document.analyse(&mut self.scenes);
        Some(document)
    }

    pub fn close(&mut self, uri: &Uri) -> Option<Document> {
        self.documents.remove(uri)
    }

    /// An open document, or a `file:` document read from disk and analysed (kept until it is
    /// opened or closed), with the scene cache.
    pub fn document(&mut self, uri: &Uri) -> Result<(&Document, &SceneCache), String> {
        if !self.documents.contains_key(uri) {
            let path = uri_to_path(uri)
                .ok_or_else(|| format!("{} is not open and not a file", uri.as_str()))?;
            let text = std::fs::read_to_string(&path)
                .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
            let mut document = Document::new(uri.clone(), text);
            document.analyse(&mut self.scenes);
            self.documents.insert(uri.clone(), document);
        }
        Ok((&self.documents[uri], &self.scenes))
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;
    use std::str::FromStr;

    use super::*;
    use crate::check::{DofIndices, StateFacts};

    /// Counts scene loads and state analyses; every state is free.
    #[derive(Default, Clone)]
    struct Counts {
        opens: Rc<Cell<usize>>,
        analyses: Rc<Cell<usize>>,
    }

    impl GeometrySource for Counts {
        fn open(&mut self, _: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
            self.opens.set(self.opens.get() + 1);
            Ok(Box::new(self.clone()))
        }
    }

    impl StateGeometry for Counts {
        fn analyze(&mut self, _: &Pose) -> Result<StateFacts, GeometryFailure> {
            self.analyses.set(self.analyses.get() + 1);
            Ok(StateFacts {
                indices: DofIndices::new([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]),
                contacts: Vec::new(),
            })
        }
    }

    #[test]
    fn an_edit_loads_nothing_again_and_analyses_only_moved_states() {
        let dir = std::env::temp_dir().join(format!("apo-workspace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("scene.toml"),
            "held = \"peg\"\nenvironment = \"block\"\n",
        )
        .unwrap();
        let text = "scene \"scene.toml\"\nhold peg in block\n\
                    state a = pose [0, 0, 50] mm\nstate b = pose [0, 0, 60] mm\n\
                    task t from a {\n  depart dir [0, 0, 1] by 10 mm -> b\n}\n";
        let counts = Counts::default();
        let mut workspace = Workspace::new(SceneCache::with_source(Box::new(counts.clone())));
        let uri = Uri::from_str(&format!("file://{}/p.skill", dir.display())).unwrap();
        workspace.open(uri.clone(), text.to_string());
        assert_eq!((counts.opens.get(), counts.analyses.get()), (1, 2));
        // A statement edited: no state moved.
        workspace.edit(&uri, |text| *text = text.replace("by 10 mm", "by 12 mm"));
        assert_eq!((counts.opens.get(), counts.analyses.get()), (1, 2));
        // One state moved: that one is analysed.
        workspace.edit(&uri, |text| {
            *text = text.replace("[0, 0, 60]", "[0, 0, 61]")
        });
        assert_eq!((counts.opens.get(), counts.analyses.get()), (1, 3));
        assert_eq!(workspace.scenes.analysed(), 3);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
