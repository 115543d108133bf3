//! The detection pass: singular groups first (a held vertex on an environment vertex — convex,
//! or a saddle such as a hole's rim corner — or convex edge, an environment vertex on a held
//! convex edge), then the regular VF, FV and EE contacts that no group has taken.

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use super::features::{edge_crossing, in_normal_cone, EdgeCrossing, EdgeGeometry, PlacedHeld};
use super::{
    Contact, ContactKind, ContactSet, ContactSettings, Feature, SingularGroup, SingularKind,
};
use crate::geom::{na, Edge, Point, Polyhedron, Pose, Vector};

/// Edges this close to parallel have no well-defined crossing, even for a known pair.
const DEGENERATE_SINE: f64 = 1e-9;
/// Sine of 1°: a held vertex at a saddle whose edges leave no more than this into the faces of
/// a concave edge lies in that corner.
const CORNER_SLACK: f64 = 0.017_452_4;
/// Alternatives of a singular group closer than this (cosine of 1 mrad) are the same half-space.
const SAME_NORMAL_COSINE: f64 = 0.999_999_5;

/// All contacts of `held` at `pose` (its frame in the environment frame) with `env`.
pub fn detect(
    held: &Polyhedron,
    env: &Polyhedron,
    pose: &Pose,
    settings: &ContactSettings,
) -> ContactSet {
    detect_prepared(
        held,
        env,
        &EnvironmentGeometry::new(env, settings),
        pose,
        settings,
    )
}

/// [`detect`] with the environment's geometry worked out beforehand (by
/// [`EnvironmentGeometry::new`] for `env` and `settings`), for many poses of one scene.
pub fn detect_prepared(
    held: &Polyhedron,
    env: &Polyhedron,
    geometry: &EnvironmentGeometry,
    pose: &Pose,
    settings: &ContactSettings,
) -> ContactSet {
    debug_assert!(geometry.edges.len() == env.edges.len() && geometry.reach == settings.reach());
    let placed = PlacedHeld::new(held, pose);
    Detector::new(&placed, env, geometry, settings).run()
}

/// What detection needs of the environment that is the same at every pose of the held body:
/// its edges' geometry and the bounding boxes, loosened by the detection's reach.
#[derive(Debug, Clone)]
pub struct EnvironmentGeometry {
    edges: Vec<EdgeGeometry>,
    cone_axes: Vec<Option<Vector>>,
    /// Each convex edge's box, loosened by the reach (`None` for a concave edge: no EE contact).
    convex_edge_boxes: Vec<Option<Aabb>>,
    /// Each edge's box, loosened by the boundary tolerance (singular vertex–edge contacts).
    edge_bounds: Vec<SegmentBounds>,
    bounds: Aabb,
    reach: f64,
}

impl EnvironmentGeometry {
    pub fn new(env: &Polyhedron, settings: &ContactSettings) -> EnvironmentGeometry {
        let reach = settings.reach();
        let edges: Vec<EdgeGeometry> = (0..env.edges.len())
            .map(|e| EdgeGeometry::of_environment(env, e))
            .collect();
        EnvironmentGeometry {
            cone_axes: edges.iter().map(EdgeGeometry::cone_axis).collect(),
            convex_edge_boxes: env
                .edges
                .iter()
                .zip(&edges)
                .map(|(edge, g)| {
                    edge.convex
                        .then(|| Aabb::from_points_ref([&g.start, &g.end]).loosened(reach))
                })
                .collect(),
            edge_bounds: edges
                .iter()
                .map(|g| SegmentBounds::new(g, settings.boundary_tolerance))
                .collect(),
            edges,
            bounds: Aabb::from_points_ref(&env.vertices).loosened(reach),
            reach,
        }
    }
}

/// Feature pairs a singular group has taken as alternatives: a handful, so a linear search
/// costs less than hashing every candidate.
#[derive(Default)]
struct Taken(Vec<(ContactKind, Feature, Feature)>);

impl Taken {
    fn contains(&self, pair: &(ContactKind, Feature, Feature)) -> bool {
        self.0.contains(pair)
    }

    fn insert(&mut self, pair: (ContactKind, Feature, Feature)) {
        if !self.contains(&pair) {
            self.0.push(pair);
        }
    }
}

struct Detector<'a> {
    held: &'a PlacedHeld<'a>,
    env: &'a Polyhedron,
    settings: &'a ContactSettings,
    slack: f64,
    held_edges: Vec<EdgeGeometry>,
    held_cone_axes: Vec<Option<Vector>>,
    held_edge_bounds: Vec<SegmentBounds>,
    env_edges: &'a [EdgeGeometry],
    env_cone_axes: &'a [Option<Vector>],
    env_edge_boxes: &'a [Option<Aabb>],
    env_edge_bounds: &'a [SegmentBounds],
    /// Faces whose normals are within the angle tolerance of opposite lie on each other.
    opposed_cosine: f64,
    held_box: Aabb,
    env_box: Aabb,
    taken: Taken,
    set: ContactSet,
}

impl<'a> Detector<'a> {
    fn new(
        held: &'a PlacedHeld<'a>,
        env: &'a Polyhedron,
        geometry: &'a EnvironmentGeometry,
        settings: &'a ContactSettings,
    ) -> Self {
        let held_edges: Vec<EdgeGeometry> = (0..held.shape.edges.len())
            .map(|e| EdgeGeometry::of_held(held, e))
            .collect();
        Detector {
            held,
            env,
            settings,
            slack: settings.angle_tolerance.sin(),
            held_cone_axes: held_edges.iter().map(EdgeGeometry::cone_axis).collect(),
            held_edge_bounds: held_edges
                .iter()
                .map(|g| SegmentBounds::new(g, settings.boundary_tolerance))
                .collect(),
            held_edges,
            env_edges: &geometry.edges,
            env_cone_axes: &geometry.cone_axes,
            env_edge_boxes: &geometry.convex_edge_boxes,
            env_edge_bounds: &geometry.edge_bounds,
            opposed_cosine: settings.angle_tolerance.cos(),
            held_box: Aabb::from_points_ref(&held.vertices).loosened(geometry.reach),
            env_box: geometry.bounds,
            taken: Taken::default(),
            set: ContactSet::default(),
        }
    }

    fn run(mut self) -> ContactSet {
        if !self.held_box.intersects(&self.env_box) {
            return self.set;
        }
        self.singular_groups();
        self.vertex_face();
        self.face_vertex();
        self.edge_edge();
        self.set
    }

    fn held_vertex_near(&self, v: usize) -> bool {
        self.env_box.contains_local_point(&self.held.vertices[v])
    }

    fn env_vertex_near(&self, u: usize) -> bool {
        self.held_box.contains_local_point(&self.env.vertices[u])
    }

    fn singular_groups(&mut self) {
        let mu = self.settings.boundary_tolerance;
        // A few pairs at most: a linear search costs less than hashing.
        let mut at_vertex: Vec<(usize, usize)> = Vec::new();
        for v in 0..self.held.vertices.len() {
            if !self.held.shape.vertex_convex[v] || !self.held_vertex_near(v) {
                continue;
            }
            let p = self.held.vertices[v];
            for u in 0..self.env.vertices.len() {
                if (self.env.vertices[u] - p).norm_squared() > mu * mu {
                    continue;
                }
                // A convex vertex, or a saddle (a hole's rim corner: convex rim edges meeting
                // a concave wall edge), whose convex edges make singular contacts as well.
                let saddle = !self.env.vertex_convex[u]
                    && self.env.vertex_edges[u]
                        .iter()
                        .any(|&e| self.env.edges[e].convex);
                // A vertex down in a saddle's concave corner (a peg's corner in a slot's floor
                // corner) touches the faces on both sides of the concave edge at once: regular
                // contacts, not alternatives.
                if !(self.env.vertex_convex[u] || (saddle && !self.in_concave_corner(v, u))) {
                    continue;
                }
                if !at_vertex.contains(&(v, u)) {
                    at_vertex.push((v, u));
                }
                let mut alternatives = Vec::new();
                for f in self.env.vertex_faces(u) {
                    alternatives.extend(self.vertex_face_contact(v, f, true));
                }
                for g in self.held.shape.vertex_faces(v) {
                    alternatives.extend(self.face_vertex_contact(u, g, true));
                }
                // Only convex edges give EE contacts: none through a saddle's concave edge.
                for &eh in &self.held.shape.vertex_edges[v] {
                    for &ee in &self.env.vertex_edges[u] {
                        alternatives.extend(self.edge_edge_contact(eh, ee));
                    }
                }
                self.add_group(
                    SingularKind::VertexVertex,
                    Feature::Vertex(v),
                    Feature::Vertex(u),
                    alternatives,
                );
            }
        }
        // A held vertex on an environment convex edge.
        for v in 0..self.held.vertices.len() {
            if !self.held.shape.vertex_convex[v] || !self.held_vertex_near(v) {
                continue;
            }
            let p = self.held.vertices[v];
            for (e, edge) in self.env.edges.iter().enumerate() {
                if !edge.convex
                    || !self.env_edge_bounds[e].contains(&p)
                    || edge.vertices.iter().any(|&u| at_vertex.contains(&(v, u)))
                {
                    continue;
                }
                let g = &self.env_edges[e];
                let (distance, s) = g.point_line(&p);
                if distance > mu || s < mu || s > g.length - mu {
                    continue;
                }
                let mut alternatives: Vec<Contact> = edge
                    .faces
                    .iter()
                    .filter_map(|&f| self.vertex_face_contact(v, f, true))
                    .collect();
                for &eh in &self.held.shape.vertex_edges[v] {
                    alternatives.extend(self.edge_edge_contact(eh, e));
                }
                self.add_group(
                    SingularKind::VertexEdge,
                    Feature::Vertex(v),
                    Feature::Edge(e),
                    alternatives,
                );
            }
        }
        // An environment vertex on a held convex edge.
        for u in 0..self.env.vertices.len() {
            if !self.env.vertex_convex[u] || !self.env_vertex_near(u) {
                continue;
            }
            let p = self.env.vertices[u];
            for (e, edge) in self.held.shape.edges.iter().enumerate() {
                if !edge.convex
                    || !self.held_edge_bounds[e].contains(&p)
                    || edge.vertices.iter().any(|&v| at_vertex.contains(&(v, u)))
                {
                    continue;
                }
                let g = &self.held_edges[e];
                let (distance, s) = g.point_line(&p);
                if distance > mu || s < mu || s > g.length - mu {
                    continue;
                }
                let mut alternatives: Vec<Contact> = edge
                    .faces
                    .iter()
                    .filter_map(|&f| self.face_vertex_contact(u, f, true))
                    .collect();
                for &ee in &self.env.vertex_edges[u] {
                    alternatives.extend(self.edge_edge_contact(e, ee));
                }
                self.add_group(
                    SingularKind::EdgeVertex,
                    Feature::Edge(e),
                    Feature::Vertex(u),
                    alternatives,
                );
            }
        }
    }

    /// Whether held vertex `v` at saddle `u` lies down in the corner of one of its concave edges:
    /// every held edge at `v` leaves on the outer side of both faces of that edge. Within a
    /// degree only, not the angle tolerance: a peg tilted a few degrees on a rim corner leans
    /// over the wall below the rim, it is not in the corner.
    fn in_concave_corner(&self, v: usize, u: usize) -> bool {
        let outside = |f: usize| {
            let normal = self.env.faces[f].normal;
            self.held.shape.vertex_edges[v]
                .iter()
                .all(|&e| normal.dot(&self.held.edge_direction_from(e, v)) >= -CORNER_SLACK)
        };
        self.env.vertex_edges[u].iter().any(|&e| {
            let edge = &self.env.edges[e];
            !edge.convex && edge.faces.iter().all(|&f| outside(f))
        })
    }

    /// Records a singular group; with fewer than two valid alternatives the contact is regular.
    fn add_group(
        &mut self,
        kind: SingularKind,
        held_feature: Feature,
        env_feature: Feature,
        mut alternatives: Vec<Contact>,
    ) {
        for c in &alternatives {
            self.taken.insert(c.pair());
        }
        // Alternatives that all share one normal are one half-space: a regular contact.
        let first = alternatives.first().map(|c| c.normal);
        let one_half_space = first.is_some_and(|n| {
            alternatives
                .iter()
                .all(|c| c.normal.dot(&n) >= SAME_NORMAL_COSINE)
        });
        match alternatives.len() {
            0 => {}
            _ if one_half_space => self.set.contacts.append(&mut alternatives),
            _ => {
                let group = self.set.groups.len();
                self.set.groups.push(SingularGroup {
                    kind,
                    held_feature,
                    env_feature,
                    point: alternatives[0].point,
                });
                for mut c in alternatives {
                    c.group = Some(group);
                    self.set.contacts.push(c);
                }
            }
        }
    }

    fn vertex_face(&mut self) {
        for v in 0..self.held.vertices.len() {
            if !self.held_vertex_near(v) {
                continue;
            }
            for f in 0..self.env.faces.len() {
                // Cheapest test first: most pairs are far apart.
                let c = vertex_face_geometry(self.held, self.env, v, f);
                if self.settings.within(c.gap)
                    && !self.taken.contains(&c.pair())
                    && self
                        .env
                        .face_contains(f, &c.point, self.settings.boundary_tolerance)
                    && self.vertex_face_valid(v, f, false)
                {
                    self.set.contacts.push(c);
                }
            }
        }
    }

    fn face_vertex(&mut self) {
        for u in 0..self.env.vertices.len() {
            if !self.env_vertex_near(u) {
                continue;
            }
            for g in 0..self.held.shape.faces.len() {
                let c = face_vertex_geometry(self.held, self.env, u, g);
                if self.settings.within(c.gap)
                    && !self.taken.contains(&c.pair())
                    && self
                        .held
                        .face_contains(g, &c.point, self.settings.boundary_tolerance)
                    && self.face_vertex_valid(u, g, false)
                {
                    self.set.contacts.push(c);
                }
            }
        }
    }

    fn edge_edge(&mut self) {
        let env_boxes = self.env_edge_boxes;
        for (eh, held_edge) in self.held.shape.edges.iter().enumerate() {
            if !held_edge.convex {
                continue;
            }
            let g = &self.held_edges[eh];
            let held_box = Aabb::from_points_ref([&g.start, &g.end]);
            if !held_box.intersects(&self.env_box) {
                continue;
            }
            for (ee, env_box) in env_boxes.iter().enumerate() {
                if !env_box.is_some_and(|b| b.intersects(&held_box)) {
                    continue;
                }
                let pair = (ContactKind::EE, Feature::Edge(eh), Feature::Edge(ee));
                if self.taken.contains(&pair) {
                    continue;
                }
                // The normal cones last: most crossings are too far or outside the edges.
                let Some(crossing) = edge_crossing(g, &self.env_edges[ee], self.slack) else {
                    continue;
                };
                let c = edge_edge_at(&crossing, eh, ee);
                if self.settings.within(c.gap)
                    && self.crosses_inside(eh, ee, &crossing)
                    && self.in_normal_cones(eh, ee, &c)
                {
                    self.set.contacts.push(c);
                }
            }
        }
    }

    /// The closest points `x` of the two edges lie inside both, away from their ends.
    fn crosses_inside(&self, eh: usize, ee: usize, x: &EdgeCrossing) -> bool {
        let mu = self.settings.boundary_tolerance;
        let (h, e) = (&self.held_edges[eh], &self.env_edges[ee]);
        x.held_parameter >= mu
            && x.held_parameter <= h.length - mu
            && x.env_parameter >= mu
            && x.env_parameter <= e.length - mu
    }

    /// A VF contact of held vertex `v` on environment face `f`, if the held body near `v` lies
    /// on the face's outer side, or if `v` is a corner of a held face lying on `f` (a face-face
    /// contact, whose corners may sit on concave features); the gap is not checked. As a
    /// singular alternative (`separating`), the face's plane must separate the bodies locally.
    fn vertex_face_contact(&self, v: usize, f: usize, separating: bool) -> Option<Contact> {
        self.vertex_face_valid(v, f, separating)
            .then(|| vertex_face_geometry(self.held, self.env, v, f))
    }

    /// The test of [`Self::vertex_face_contact`], without the contact's geometry.
    fn vertex_face_valid(&self, v: usize, f: usize, separating: bool) -> bool {
        let normal = self.env.faces[f].normal;
        let outside = self.held.shape.vertex_edges[v]
            .iter()
            .all(|&e| normal.dot(&self.held.edge_direction_from(e, v)) >= -self.slack);
        // Asked only where `outside` does not already decide.
        let face_on_face = !separating
            && !outside
            && self
                .held
                .shape
                .vertex_faces(v)
                .any(|g| self.held.face_normals[g].dot(&normal) <= -self.opposed_cosine);
        let on_boundary = !separating && !outside && !face_on_face && {
            let point = self.held.vertices[v];
            let across: Vec<Vector> = self
                .faces_across_boundary(&self.env.edges, &self.env.face_edges[f], f, &point, |e| {
                    &self.env_edges[e]
                })
                .map(|g| self.env.faces[g].normal.into_inner())
                .collect();
            let directions: Vec<EdgeLeaving> = self.held.shape.vertex_edges[v]
                .iter()
                .map(|&e| EdgeLeaving {
                    direction: self.held.edge_direction_from(e, v),
                    into_body: self.held.shape.edges[e].convex.then(|| {
                        let [a, b] = self.held.shape.edges[e].faces;
                        -(self.held.face_normals[a].into_inner()
                            + self.held.face_normals[b].into_inner())
                    }),
                })
                .collect();
            supported_across_boundary(&normal, &across, &directions, self.slack)
        };
        outside || face_on_face || on_boundary
    }

    /// An FV contact of environment vertex `u` on held face `g`, if the environment near `u`
    /// stays outside the face, or if `u` is a corner of an environment face lying on `g`.
    fn face_vertex_contact(&self, u: usize, g: usize, separating: bool) -> Option<Contact> {
        self.face_vertex_valid(u, g, separating)
            .then(|| face_vertex_geometry(self.held, self.env, u, g))
    }

    /// The test of [`Self::face_vertex_contact`], without the contact's geometry.
    fn face_vertex_valid(&self, u: usize, g: usize, separating: bool) -> bool {
        let held_normal = self.held.face_normals[g];
        let outside = self.env.vertex_edges[u]
            .iter()
            .all(|&e| held_normal.dot(&self.env.edge_direction_from(e, u)) >= -self.slack);
        // Asked only where `outside` does not already decide.
        let face_on_face = !separating
            && !outside
            && self
                .env
                .vertex_faces(u)
                .any(|f| self.env.faces[f].normal.dot(&held_normal) <= -self.opposed_cosine);
        let on_boundary = !separating && !outside && !face_on_face && {
            let point = self.env.vertices[u];
            let across: Vec<Vector> = self
                .faces_across_boundary(
                    &self.held.shape.edges,
                    &self.held.shape.face_edges[g],
                    g,
                    &point,
                    |e| &self.held_edges[e],
                )
                .map(|h| self.held.face_normals[h].into_inner())
                .collect();
            let directions: Vec<EdgeLeaving> = self.env.vertex_edges[u]
                .iter()
                .map(|&e| EdgeLeaving {
                    direction: self.env.edge_direction_from(e, u),
                    into_body: self.env.edges[e].convex.then(|| {
                        let [a, b] = self.env.edges[e].faces;
                        -(self.env.faces[a].normal.into_inner()
                            + self.env.faces[b].normal.into_inner())
                    }),
                })
                .collect();
            supported_across_boundary(&held_normal, &across, &directions, self.slack)
        };
        outside || face_on_face || on_boundary
    }

    /// The faces beyond the convex edges of `face` that pass within the boundary tolerance of
    /// `point` (a point on the face's boundary, where the body's neighbourhood is a wedge).
    fn faces_across_boundary<'e>(
        &'e self,
        edges: &'e [Edge],
        bounding: &'e [usize],
        face: usize,
        point: &'e Point,
        geometry: impl Fn(usize) -> &'e EdgeGeometry + 'e,
    ) -> impl Iterator<Item = usize> + 'e {
        let mu = self.settings.boundary_tolerance;
        bounding.iter().filter_map(move |&e| {
            let edge = &edges[e];
            let other = match edge.faces {
                [a, b] if a == face => b,
                [a, b] if b == face => a,
                _ => return None,
            };
            let g = geometry(e);
            let (distance, s) = g.point_line(point);
            (edge.convex && distance <= mu && s >= -mu && s <= g.length + mu).then_some(other)
        })
    }

    /// An EE contact of two convex, non-parallel edges whose wedges lie on either side of the
    /// common normal.
    fn edge_edge_contact(&self, eh: usize, ee: usize) -> Option<Contact> {
        if !self.held.shape.edges[eh].convex || !self.env.edges[ee].convex {
            return None;
        }
        // Edges parallel within the angle tolerance give no EE: their endpoints give VF/FV.
        let x = edge_crossing(&self.held_edges[eh], &self.env_edges[ee], self.slack)?;
        let c = edge_edge_at(&x, eh, ee);
        self.in_normal_cones(eh, ee, &c).then_some(c)
    }

    /// Whether the normal of EE contact `c` lies in the environment edge's normal cone and its
    /// opposite in the held edge's: their wedges lie on either side of it.
    fn in_normal_cones(&self, eh: usize, ee: usize, c: &Contact) -> bool {
        let n = c.normal.into_inner();
        let (h, e) = (&self.held_edges[eh], &self.env_edges[ee]);
        in_normal_cone(&n, &e.normals, self.env_cone_axes[ee].as_ref(), self.slack)
            && in_normal_cone(
                &-n,
                &h.normals,
                self.held_cone_axes[eh].as_ref(),
                self.slack,
            )
    }
}

/// The box around an edge, loosened by a reach: a cheap test before the point-line distance,
/// which most vertex-edge pairs fail.
#[derive(Debug, Clone, Copy)]
struct SegmentBounds {
    low: [f64; 3],
    high: [f64; 3],
}

impl SegmentBounds {
    fn new(g: &EdgeGeometry, reach: f64) -> SegmentBounds {
        SegmentBounds {
            low: [0, 1, 2].map(|k| g.start[k].min(g.end[k]) - reach),
            high: [0, 1, 2].map(|k| g.start[k].max(g.end[k]) + reach),
        }
    }

    /// Whether `p` lies in the box.
    fn contains(&self, p: &Point) -> bool {
        (0..3).all(|k| p[k] >= self.low[k] && p[k] <= self.high[k])
    }
}

/// An edge leaving a vertex: its unit direction and, for a convex edge, a direction from it into
/// its body (between its two faces).
struct EdgeLeaving {
    direction: Vector,
    into_body: Option<Vector>,
}

/// Whether a vertex whose edges are `edges` touches a face (outward normal `normal`) at a point
/// on the face's convex boundary, beyond which lie faces with normals `across`, although some
/// edge points behind the face's plane. There the face's body is a wedge, so an edge penetrates
/// only if it points behind every plane of the wedge (an edge along a face beyond the boundary
/// touches that face, as at a zero-clearance hole's corner). The contact holds only if some
/// edge within the wedge supports the face: it leaves in front of the face or along it with its
/// own body in front (a hole's rim under a tilted peg's bottom) — not, say, the edges of a block
/// under a cube of the same size, which support the cube's bottom, not its sides.
fn supported_across_boundary(
    normal: &Vector,
    across: &[Vector],
    edges: &[EdgeLeaving],
    slack: f64,
) -> bool {
    let behind_across = |d: &Vector| across.iter().all(|n| n.dot(d) < -slack);
    let penetrates =
        |e: &EdgeLeaving| normal.dot(&e.direction) < -slack && behind_across(&e.direction);
    let supports = |e: &EdgeLeaving| {
        let along = normal.dot(&e.direction).abs() <= slack;
        let in_front = normal.dot(&e.direction) > slack
            || (along && e.into_body.is_some_and(|b| normal.dot(&b) > slack));
        in_front && behind_across(&e.direction)
    };
    !across.is_empty() && !edges.iter().any(penetrates) && edges.iter().any(supports)
}

fn vertex_face_geometry(held: &PlacedHeld, env: &Polyhedron, v: usize, f: usize) -> Contact {
    vertex_face_at(held.vertices[v], env, v, f)
}

/// The VF contact of held vertex `v`, placed at `point`, on environment face `f`.
fn vertex_face_at(point: Point, env: &Polyhedron, v: usize, f: usize) -> Contact {
    let face = &env.faces[f];
    Contact {
        kind: ContactKind::VF,
        held_feature: Feature::Vertex(v),
        env_feature: Feature::Face(f),
        point,
        normal: face.normal,
        gap: face.normal.dot(&point.coords) - face.offset,
        group: None,
    }
}

fn face_vertex_geometry(held: &PlacedHeld, env: &Polyhedron, u: usize, g: usize) -> Contact {
    face_vertex_at(held.face_normals[g], held.face_offsets[g], env, u, g)
}

/// The FV contact of environment vertex `u` on held face `g`, placed with normal `held_normal`
/// and plane offset `held_offset`.
fn face_vertex_at(
    held_normal: na::Unit<Vector>,
    held_offset: f64,
    env: &Polyhedron,
    u: usize,
    g: usize,
) -> Contact {
    let point = env.vertices[u];
    Contact {
        kind: ContactKind::FV,
        held_feature: Feature::Face(g),
        env_feature: Feature::Vertex(u),
        point,
        normal: -held_normal,
        gap: held_normal.dot(&point.coords) - held_offset,
        group: None,
    }
}

/// The EE contact of held edge `eh` and environment edge `ee` whose lines' closest points are `x`.
fn edge_edge_at(x: &EdgeCrossing, eh: usize, ee: usize) -> Contact {
    Contact {
        kind: ContactKind::EE,
        held_feature: Feature::Edge(eh),
        env_feature: Feature::Edge(ee),
        point: na::center(&x.held_point, &x.env_point),
        normal: x.normal,
        gap: x.normal.dot(&(x.held_point - x.env_point)),
        group: None,
    }
}

/// The geometry (point, normal, gap) of a known feature pair with the held body at `pose`,
/// without any tolerance or validity test: what pose correction drives to zero gap. Only the
/// pair's own features are placed, by the same arithmetic as [`PlacedHeld`] (pose correction
/// evaluates a few pairs many times).
pub(crate) fn evaluate(
    held: &Polyhedron,
    env: &Polyhedron,
    pose: &Pose,
    (kind, held_feature, env_feature): (ContactKind, Feature, Feature),
) -> Option<Contact> {
    match (kind, held_feature, env_feature) {
        (ContactKind::VF, Feature::Vertex(v), Feature::Face(f)) => {
            Some(vertex_face_at(pose * held.vertices[v], env, v, f))
        }
        (ContactKind::FV, Feature::Face(g), Feature::Vertex(u)) => {
            let face = &held.faces[g];
            let normal = PlacedHeld::face_normal(face, pose);
            let offset = PlacedHeld::face_offset(face, &normal, pose);
            Some(face_vertex_at(normal, offset, env, u, g))
        }
        (ContactKind::EE, Feature::Edge(eh), Feature::Edge(ee)) => edge_crossing(
            &EdgeGeometry::of_held_at(held, pose, eh),
            &EdgeGeometry::of_environment(env, ee),
            DEGENERATE_SINE,
        )
        .map(|x| edge_edge_at(&x, eh, ee)),
        _ => None,
    }
}
