//! Polyhedra built from triangle meshes: adjacent coplanar triangles merged into polygon faces
//! (outer loop plus holes), edges with their two faces and a convex/concave flag, vertex convexity.

use std::collections::HashMap;

use super::{na, Point, TriangleMesh, Vector};

/// A planar polygon face: `normal · x = offset` on the face, `normal` pointing out of the solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub normal: na::Unit<Vector>,
    pub offset: f64,
    /// Vertex indices, counter-clockwise seen from outside (about `normal`).
    pub outer: Vec<usize>,
    /// Inner boundaries, clockwise seen from outside.
    pub holes: Vec<Vec<usize>>,
    /// An orthonormal in-plane basis `(u, w)` with `u × w = normal`.
    basis: [Vector; 2],
    /// Every boundary loop (outer first) in the plane coordinates of `basis`.
    loops_2d: Vec<Vec<[f64; 2]>>,
}

/// An edge between two faces. `faces[0]` traverses it from `vertices[0]` to `vertices[1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    pub vertices: [usize; 2],
    pub faces: [usize; 2],
    /// The solid's interior angle at the edge is below 180°.
    pub convex: bool,
}

/// A closed, consistently oriented polyhedral solid, convex or not.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyhedron {
    pub vertices: Vec<Point>,
    pub faces: Vec<Face>,
    pub edges: Vec<Edge>,
    /// Per vertex: the edges that end there.
    pub vertex_edges: Vec<Vec<usize>>,
    /// Per face: the edges that bound it.
    pub face_edges: Vec<Vec<usize>>,
    /// Per vertex: the solid is locally convex there (all incident edges and face corners convex).
    pub vertex_convex: Vec<bool>,
}

/// Why a mesh is not a usable polyhedron.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    #[error("triangle {0} refers to vertex {1}, which does not exist")]
    BadIndex(usize, usize),
    #[error("the mesh is not closed: the edge from {0} to {1} has a triangle on one side only")]
    Open(Point, Point),
    #[error(
        "the mesh is not consistently oriented (or not manifold): the edge from {0} to {1} is \
         used twice in the same direction"
    )]
    Inconsistent(Point, Point),
    #[error("the mesh encloses no volume (its triangles are degenerate or flat)")]
    Degenerate,
}

/// Triangles whose normals differ by less than this angle (rad) are merged into one face.
const COPLANAR_ANGLE: f64 = 1e-4;
/// Vertices closer than this fraction of the bounding-box diagonal are welded.
const WELD_FRACTION: f64 = 1e-7;

impl Polyhedron {
    /// Builds the polyhedron of a closed triangle mesh: welds duplicate vertices, checks that the
    /// mesh is closed and consistently oriented (flipping it if it is inside out), merges adjacent
    /// coplanar triangles into faces and drops vertices that only subdivide a straight edge.
    pub fn from_mesh(mesh: &TriangleMesh) -> Result<Polyhedron, GeometryError> {
        if mesh.triangles.is_empty() {
            return Err(GeometryError::Empty);
        }
        if let Some(i) = mesh
            .vertices
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(GeometryError::NonFinite(i));
        }
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v >= mesh.vertices.len()) {
                return Err(GeometryError::BadIndex(t, v));
            }
        }
        let diagonal = bounding_diagonal(&mesh.vertices);
        if diagonal == 0.0 {
            return Err(GeometryError::Degenerate);
        }
        let (points, remap) = weld(&mesh.vertices, diagonal * WELD_FRACTION);
        let mut triangles: Vec<[usize; 3]> = mesh
            .triangles
            .iter()
            .map(|t| [remap[t[0]], remap[t[1]], remap[t[2]]])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        if triangles.is_empty() {
            return Err(GeometryError::Degenerate);
        }

        let volume: f64 = triangles
            .iter()
            .map(|t| {
                points[t[0]]
                    .coords
                    .dot(&points[t[1]].coords.cross(&points[t[2]].coords))
            })
            .sum::<f64>()
            / 6.0;
        if volume.abs() <= diagonal.powi(3) * 1e-12 {
            return Err(GeometryError::Degenerate);
        }
        if volume < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }

        // Directed edge → triangle; a closed, oriented mesh has every edge once each way.
        let mut half_edges: HashMap<(usize, usize), usize> = HashMap::new();
        for (i, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let key = (t[k], t[(k + 1) % 3]);
                if half_edges.insert(key, i).is_some() {
                    return Err(GeometryError::Inconsistent(points[key.0], points[key.1]));
                }
            }
        }
        for &(a, b) in half_edges.keys() {
            if !half_edges.contains_key(&(b, a)) {
                return Err(GeometryError::Open(points[a], points[b]));
            }
        }

        let groups = coplanar_groups(&points, &triangles, &half_edges);
        build(points, &triangles, &half_edges, &groups, diagonal)
    }

    /// The edge's direction from `vertices[0]` to `vertices[1]`, not normalised.
    pub fn edge_vector(&self, edge: usize) -> Vector {
        let [a, b] = self.edges[edge].vertices;
        self.vertices[b] - self.vertices[a]
    }

    /// Whether `point` (object frame, on or near the face's plane) projects into the face, holes
    /// excluded, counting points within `margin` of the boundary as inside.
    pub fn face_contains(&self, face: usize, point: &Point, margin: f64) -> bool {
        let f = &self.faces[face];
        let q = [point.coords.dot(&f.basis[0]), point.coords.dot(&f.basis[1])];
        let sides = || {
            f.loops_2d
                .iter()
                .flat_map(|lp| (0..lp.len()).map(|i| (lp[i], lp[(i + 1) % lp.len()])))
        };
        let mut inside = false;
        for (a, b) in sides() {
            if (a[1] > q[1]) != (b[1] > q[1]) {
                let x = a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > q[0] {
                    inside = !inside;
                }
            }
        }
        // The distances to the boundary only for a point outside: most tested points are in.
        inside || sides().any(|(a, b)| segment_distance_2d(q, a, b) <= margin)
    }

    /// The faces that meet at a vertex.
    pub fn vertex_faces(&self, vertex: usize) -> impl Iterator<Item = usize> + '_ {
        let mut faces: Vec<usize> = self.vertex_edges[vertex]
            .iter()
            .flat_map(|&e| self.edges[e].faces)
            .collect();
        faces.sort_unstable();
        faces.dedup();
        faces.into_iter()
    }

    /// The unit direction of edge `edge` leaving `vertex` (one of its ends).
    pub fn edge_direction_from(&self, edge: usize, vertex: usize) -> Vector {
        let [a, b] = self.edges[edge].vertices;
        let other = if a == vertex { b } else { a };
        (self.vertices[other] - self.vertices[vertex]).normalize()
    }
}

fn bounding_diagonal(points: &[Point]) -> f64 {
    let mut lo = Vector::repeat(f64::INFINITY);
    let mut hi = Vector::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (hi - lo).norm()
}

/// Merges points closer than `tolerance`; returns the distinct points and each input's index.
fn weld(points: &[Point], tolerance: f64) -> (Vec<Point>, Vec<usize>) {
    let cell = tolerance.max(f64::MIN_POSITIVE);
    let key = |p: &Point| {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut unique: Vec<Point> = Vec::new();
    let mut remap = Vec::with_capacity(points.len());
    for p in points {
        let k = key(p);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        if let Some(&u) =
                            list.iter().find(|&&u| (unique[u] - p).norm() <= tolerance)
                        {
                            found = Some(u);
                            break 'search;
                        }
                    }
                }
            }
        }
        let index = found.unwrap_or_else(|| {
            unique.push(*p);
            grid.entry(k).or_default().push(unique.len() - 1);
            unique.len() - 1
        });
        remap.push(index);
    }
    (unique, remap)
}

fn triangle_normal(points: &[Point], t: &[usize; 3]) -> Vector {
    (points[t[1]] - points[t[0]]).cross(&(points[t[2]] - points[t[0]]))
}

/// Union-find over triangles: each group is one planar face.
fn coplanar_groups(
    points: &[Point],
    triangles: &[[usize; 3]],
    half_edges: &HashMap<(usize, usize), usize>,
) -> Vec<usize> {
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let normals: Vec<Option<Vector>> = triangles
        .iter()
        .map(|t| triangle_normal(points, t).try_normalize(1e-300))
        .collect();
    let cos_limit = COPLANAR_ANGLE.cos();
    let mut parent: Vec<usize> = (0..triangles.len()).collect();
    for (&(a, b), &t1) in half_edges {
        if a > b {
            continue;
        }
        let t2 = half_edges[&(b, a)];
        // A sliver with no usable normal joins whichever neighbour it has.
        let same_plane = match (normals[t1], normals[t2]) {
            (Some(n1), Some(n2)) => n1.dot(&n2) >= cos_limit,
            _ => true,
        };
        if same_plane {
            let (r1, r2) = (find(&mut parent, t1), find(&mut parent, t2));
            parent[r1] = r2;
        }
    }
    (0..triangles.len()).map(|i| find(&mut parent, i)).collect()
}

fn build(
    points: Vec<Point>,
    triangles: &[[usize; 3]],
    half_edges: &HashMap<(usize, usize), usize>,
    groups: &[usize],
    diagonal: f64,
) -> Result<Polyhedron, GeometryError> {
    // Faces in order of their first triangle, so that the numbering follows the file.
    let mut face_of_group: HashMap<usize, usize> = HashMap::new();
    let mut group_triangles: Vec<Vec<usize>> = Vec::new();
    for (t, &g) in groups.iter().enumerate() {
        let f = *face_of_group.entry(g).or_insert_with(|| {
            group_triangles.push(Vec::new());
            group_triangles.len() - 1
        });
        group_triangles[f].push(t);
    }
    let face_of_triangle: Vec<usize> = groups.iter().map(|g| face_of_group[g]).collect();

    // Boundary half-edges of each face: those whose twin lies in another face.
    let mut outgoing: Vec<HashMap<usize, Vec<usize>>> = vec![HashMap::new(); group_triangles.len()];
    let mut sorted_half_edges: Vec<(&(usize, usize), &usize)> = half_edges.iter().collect();
    sorted_half_edges.sort_unstable();
    for (&(a, b), &t) in sorted_half_edges {
        let f = face_of_triangle[t];
        if face_of_triangle[half_edges[&(b, a)]] != f {
            outgoing[f].entry(a).or_default().push(b);
        }
    }
    let across = |a: usize, b: usize| face_of_triangle[half_edges[&(b, a)]];

    let mut raw_loops: Vec<Vec<Vec<usize>>> = Vec::with_capacity(group_triangles.len());
    for out in &mut outgoing {
        let mut loops = Vec::new();
        let mut starts: Vec<usize> = out.keys().copied().collect();
        starts.sort_unstable();
        for start in starts {
            while let Some(mut next) = out.get_mut(&start).and_then(|v| v.pop()) {
                let mut lp = vec![start];
                while next != start {
                    lp.push(next);
                    match out.get_mut(&next).and_then(|v| v.pop()) {
                        Some(n) => next = n,
                        None => return Err(GeometryError::Degenerate),
                    }
                }
                loops.push(lp);
            }
        }
        raw_loops.push(loops);
    }

    // A loop vertex only subdivides a straight edge when it is collinear with its neighbours and
    // the same face lies across both of its boundary edges; it is then dropped from both faces.
    let collinear_tolerance = diagonal * 1e-9;
    let face_normals: Vec<Vector> = group_triangles
        .iter()
        .map(|ts| {
            ts.iter()
                .map(|&t| triangle_normal(&points, &triangles[t]))
                .sum()
        })
        .collect();
    let mut loops_per_face: Vec<Vec<Vec<usize>>> = Vec::with_capacity(raw_loops.len());
    for loops in &raw_loops {
        let mut kept = Vec::new();
        for lp in loops {
            let n = lp.len();
            let simplified: Vec<usize> = (0..n)
                .filter(|&i| {
                    let (u, v, w) = (lp[(i + n - 1) % n], lp[i], lp[(i + 1) % n]);
                    let straight = (points[v] - points[u])
                        .normalize()
                        .cross(&(points[w] - points[v]))
                        .norm()
                        <= collinear_tolerance;
                    !(straight && across(u, v) == across(v, w))
                })
                .map(|i| lp[i])
                .collect();
            if simplified.len() >= 3 {
                kept.push(simplified);
            } else {
                return Err(GeometryError::Degenerate);
            }
        }
        loops_per_face.push(kept);
    }

    // Compact the vertex list to the vertices that remain corners.
    let mut new_index = vec![usize::MAX; points.len()];
    let mut vertices = Vec::new();
    for lp in loops_per_face.iter().flatten() {
        for &v in lp {
            if new_index[v] == usize::MAX {
                new_index[v] = vertices.len();
                vertices.push(points[v]);
            }
        }
    }

    let mut faces = Vec::with_capacity(loops_per_face.len());
    for (f, loops) in loops_per_face.iter().enumerate() {
        let normal = na::Unit::try_new(face_normals[f], 0.0).ok_or(GeometryError::Degenerate)?;
        let mut loops: Vec<Vec<usize>> = loops
            .iter()
            .map(|lp| lp.iter().map(|&v| new_index[v]).collect())
            .collect();
        // The outer loop is the one with positive area about the normal (and the largest).
        let area = |lp: &Vec<usize>| signed_area(&vertices, lp, &normal);
        let outer_pos = (0..loops.len())
            .max_by(|&i, &j| area(&loops[i]).total_cmp(&area(&loops[j])))
            .ok_or(GeometryError::Degenerate)?;
        let outer = loops.remove(outer_pos);
        let count: usize = loops.iter().map(Vec::len).sum::<usize>() + outer.len();
        let offset = outer
            .iter()
            .chain(loops.iter().flatten())
            .map(|&v| normal.dot(&vertices[v].coords))
            .sum::<f64>()
            / count as f64;
        let u = any_perpendicular(&normal);
        let w = normal.cross(&u);
        let to_2d = |lp: &Vec<usize>| -> Vec<[f64; 2]> {
            lp.iter()
                .map(|&v| [vertices[v].coords.dot(&u), vertices[v].coords.dot(&w)])
                .collect()
        };
        let loops_2d = std::iter::once(&outer).chain(&loops).map(to_2d).collect();
        faces.push(Face {
            normal,
            offset,
            outer,
            holes: loops,
            basis: [u, w],
            loops_2d,
        });
    }

    let mut edges: Vec<Edge> = Vec::new();
    let mut edge_index: HashMap<(usize, usize), usize> = HashMap::new();
    for (f, face) in faces.iter().enumerate() {
        for lp in std::iter::once(&face.outer).chain(&face.holes) {
            for i in 0..lp.len() {
                let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
                match edge_index.get(&(a.min(b), a.max(b))) {
                    Some(&e) => edges[e].faces[1] = f,
                    None => {
                        edge_index.insert((a.min(b), a.max(b)), edges.len());
                        edges.push(Edge {
                            vertices: [a, b],
                            faces: [f, usize::MAX],
                            convex: false,
                        });
                    }
                }
            }
        }
    }
    for edge in &mut edges {
        if edge.faces[1] == usize::MAX {
            return Err(GeometryError::Degenerate);
        }
        let e = vertices[edge.vertices[1]] - vertices[edge.vertices[0]];
        let n0 = faces[edge.faces[0]].normal;
        let n1 = faces[edge.faces[1]].normal;
        edge.convex = n0.dot(&e.cross(&n1)) < 0.0;
    }

    let mut vertex_edges = vec![Vec::new(); vertices.len()];
    let mut face_edges = vec![Vec::new(); faces.len()];
    for (e, edge) in edges.iter().enumerate() {
        for &v in &edge.vertices {
            vertex_edges[v].push(e);
        }
        for &f in &edge.faces {
            face_edges[f].push(e);
        }
    }
    let mut vertex_convex: Vec<bool> = vertex_edges
        .iter()
        .map(|es| es.iter().all(|&e| edges[e].convex))
        .collect();
    for face in &faces {
        for lp in std::iter::once(&face.outer).chain(&face.holes) {
            let n = lp.len();
            for i in 0..n {
                let (u, v, w) = (lp[(i + n - 1) % n], lp[i], lp[(i + 1) % n]);
                let turn = (vertices[v] - vertices[u]).cross(&(vertices[w] - vertices[v]));
                if turn.dot(&face.normal) < -collinear_tolerance * diagonal {
                    vertex_convex[v] = false;
                }
            }
        }
    }

    Ok(Polyhedron {
        vertices,
        faces,
        edges,
        vertex_edges,
        face_edges,
        vertex_convex,
    })
}

fn signed_area(vertices: &[Point], lp: &[usize], normal: &Vector) -> f64 {
    let n = lp.len();
    (0..n)
        .map(|i| {
            vertices[lp[i]]
                .coords
                .cross(&vertices[lp[(i + 1) % n]].coords)
        })
        .sum::<Vector>()
        .dot(normal)
        / 2.0
}

/// A unit vector perpendicular to `n`.
pub(crate) fn any_perpendicular(n: &Vector) -> Vector {
    let helper = if n.x.abs() < 0.9 {
        Vector::x()
    } else {
        Vector::y()
    };
    n.cross(&helper).normalize()
}

fn segment_distance_2d(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let aq = [q[0] - a[0], q[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let s = if len2 > 0.0 {
        ((aq[0] * ab[0] + aq[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [aq[0] - s * ab[0], aq[1] - s * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}
