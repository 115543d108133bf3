//! Exact convex decomposition of a polyhedron, for engines that collide convex pieces only
//! (MuJoCo's convex meshes; docs/world.md).
//!
//! The solid's bounding box is split recursively: a cell that some face of the solid crosses is
//! cut by that face's plane (faces at concave edges first, since they are what keeps a cell from
//! being convex); a cell that no face crosses lies wholly inside or wholly outside the solid.
//! The inside cells are then merged greedily wherever two of them form a convex union. Every
//! piece is a convex polytope bounded by planes of the solid's faces and of its bounding box, so
//! the union of the pieces is the solid, exactly (up to rounding), whatever its shape.

use parry3d_f64::transformation::try_convex_hull;

use super::{Point, Polyhedron, Vector};

/// A half-space `normal · x ≤ offset` (unit outward normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: Vector,
    pub offset: f64,
}

impl Plane {
    fn distance(&self, p: &Point) -> f64 {
        self.normal.dot(&p.coords) - self.offset
    }

    fn same(&self, other: &Plane, tolerance: f64) -> bool {
        self.normal.dot(&other.normal) > 1.0 - 1e-9
            && (self.offset - other.offset).abs() <= tolerance
    }
}

/// One convex piece of a solid, in the solid's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPiece {
    /// The piece's corners.
    pub vertices: Vec<Point>,
    /// Its bounding planes: the piece is where every plane's `normal · x ≤ offset`.
    pub planes: Vec<Plane>,
    /// Per plane: whether part of the piece's facet on it lies on the solid's surface (rather than
    /// on an internal cut between pieces).
    pub outer: Vec<bool>,
}

impl ConvexPiece {
    /// The piece's volume.
    pub fn volume(&self) -> f64 {
        hull_volume(&self.vertices).unwrap_or(0.0)
    }

    /// Whether `p` lies in the piece (within `margin`).
    pub fn contains(&self, p: &Point, margin: f64) -> bool {
        self.planes.iter().all(|plane| plane.distance(p) <= margin)
    }
}

/// Why a solid could not be decomposed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecompositionError {
    #[error("the solid splits into more than {0} convex cells; it is too finely curved to decompose exactly")]
    TooManyCells(usize),
    #[error("a convex piece's hull could not be computed: {0}")]
    Hull(String),
}

/// Cells beyond this many make the decomposition refuse (a finely tessellated curved surface).
const MAX_CELLS: usize = 4096;

/// A convex cell of the recursion: its half-spaces and its corners.
#[derive(Debug, Clone)]
struct Cell {
    planes: Vec<Plane>,
    vertices: Vec<Point>,
}

/// The convex pieces whose union is `solid`.
pub fn decompose(solid: &Polyhedron) -> Result<Vec<ConvexPiece>, DecompositionError> {
    let (lo, hi) = bounds(&solid.vertices);
    let size = (hi - lo).norm();
    let eps = size * 1e-9;
    let margin = size * 1e-3;
    let mut box_planes = Vec::new();
    for axis in 0..3 {
        let mut n = Vector::zeros();
        n[axis] = 1.0;
        box_planes.push(Plane {
            normal: n,
            offset: hi[axis] + margin,
        });
        box_planes.push(Plane {
            normal: -n,
            offset: -(lo[axis] - margin),
        });
    }
    let root = cell(box_planes, eps).expect("a box has corners");
    // Faces at a concave edge first: cutting there is what makes the cells convex.
    let mut order: Vec<usize> = (0..solid.faces.len()).collect();
    order.sort_by_key(|&f| !solid.face_edges[f].iter().any(|&e| !solid.edges[e].convex));
    let mut pending = vec![root];
    let mut inside = Vec::new();
    let mut cells = 0;
    while let Some(current) = pending.pop() {
        cells += 1;
        if cells > MAX_CELLS {
            return Err(DecompositionError::TooManyCells(MAX_CELLS));
        }
        let crossing = order
            .iter()
            .copied()
            .find(|&f| face_crosses(solid, f, &current, eps));
        match crossing {
            Some(f) => {
                let face = &solid.faces[f];
                let plane = Plane {
                    normal: face.normal.into_inner(),
                    offset: face.offset,
                };
                let flipped = Plane {
                    normal: -plane.normal,
                    offset: -plane.offset,
                };
                for half in [plane, flipped] {
                    let mut planes = current.planes.clone();
                    planes.push(half);
                    if let Some(child) = cell(planes, eps) {
                        pending.push(child);
                    }
                }
            }
            None => {
                let centre = centroid(&current.vertices);
                if point_inside(solid, &centre) {
                    inside.push(current);
                }
            }
        }
    }
    let mut pieces: Vec<Vec<Point>> = inside.into_iter().map(|c| c.vertices).collect();
    merge(&mut pieces, eps)?;
    pieces
        .into_iter()
        .map(|vertices| piece(solid, vertices, eps))
        .collect()
}

/// Merges pairs of pieces whose union is convex until none is left.
fn merge(pieces: &mut Vec<Vec<Point>>, eps: f64) -> Result<(), DecompositionError> {
    let volumes: Result<Vec<f64>, _> = pieces.iter().map(|p| hull_volume(p)).collect();
    let mut volumes = volumes?;
    let tolerance = |v: f64| v * 1e-9 + eps;
    'again: loop {
        for i in 0..pieces.len() {
            for j in i + 1..pieces.len() {
                let union: Vec<Point> = pieces[i].iter().chain(&pieces[j]).copied().collect();
                let hull = hull_volume(&union)?;
                let sum = volumes[i] + volumes[j];
                if (hull - sum).abs() <= tolerance(sum) {
                    let merged = corners(&union, eps)?;
                    pieces[i] = merged;
                    volumes[i] = hull;
                    pieces.swap_remove(j);
                    volumes.swap_remove(j);
                    continue 'again;
                }
            }
        }
        return Ok(());
    }
}

/// The corners of the convex hull of `points` (points inside faces or edges dropped).
fn corners(points: &[Point], eps: f64) -> Result<Vec<Point>, DecompositionError> {
    let planes = hull_planes(points, eps)?;
    Ok(cell(planes, eps).map(|c| c.vertices).unwrap_or_default())
}

/// The distinct facet planes of the convex hull of `points`.
fn hull_planes(points: &[Point], eps: f64) -> Result<Vec<Plane>, DecompositionError> {
    let (vertices, triangles) =
        try_convex_hull(points).map_err(|e| DecompositionError::Hull(format!("{e:?}")))?;
    let mut planes: Vec<Plane> = Vec::new();
    for t in &triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let Some(normal) = (b - a).cross(&(c - a)).try_normalize(1e-300) else {
            continue;
        };
        let plane = Plane {
            normal,
            offset: normal.dot(&a.coords),
        };
        if !planes.iter().any(|p| p.same(&plane, eps * 10.0)) {
            planes.push(plane);
        }
    }
    Ok(planes)
}

fn hull_volume(points: &[Point]) -> Result<f64, DecompositionError> {
    let (vertices, triangles) =
        try_convex_hull(points).map_err(|e| DecompositionError::Hull(format!("{e:?}")))?;
    Ok(triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].coords);
            a.dot(&b.cross(&c))
        })
        .sum::<f64>()
        / 6.0)
}

/// The piece with corners `vertices`: its planes and which of them lie on the solid's surface.
fn piece(
    solid: &Polyhedron,
    vertices: Vec<Point>,
    eps: f64,
) -> Result<ConvexPiece, DecompositionError> {
    let planes = hull_planes(&vertices, eps)?;
    let outer = planes
        .iter()
        .map(|plane| {
            let facet: Vec<Point> = vertices
                .iter()
                .copied()
                .filter(|v| plane.distance(v).abs() <= eps * 10.0)
                .collect();
            on_surface(solid, plane, &facet, eps)
        })
        .collect();
    Ok(ConvexPiece {
        vertices,
        planes,
        outer,
    })
}

/// Whether the convex facet (its corners, in any order) on `plane` overlaps a face of the solid
/// in that plane with positive area (holes subtracted).
fn on_surface(solid: &Polyhedron, plane: &Plane, facet: &[Point], eps: f64) -> bool {
    let facet = ordered(facet, &plane.normal);
    if facet.len() < 3 {
        return false;
    }
    // The facet as the in-plane half-spaces of its edges.
    let centre = centroid(&facet);
    let edges: Vec<Plane> = (0..facet.len())
        .map(|i| {
            let (a, b) = (facet[i], facet[(i + 1) % facet.len()]);
            let mut normal = (b - a).cross(&plane.normal).normalize();
            if normal.dot(&(centre - a)) > 0.0 {
                normal = -normal;
            }
            Plane {
                normal,
                offset: normal.dot(&a.coords),
            }
        })
        .collect();
    let overlap = |loop_: &[usize]| {
        let polygon: Vec<Point> = loop_.iter().map(|&v| solid.vertices[v]).collect();
        polygon_area(&clip_all(polygon, &edges, 0.0), &plane.normal)
    };
    solid.faces.iter().any(|face| {
        let face_plane = Plane {
            normal: face.normal.into_inner(),
            offset: face.offset,
        };
        if !face_plane.same(plane, eps * 10.0) {
            return false;
        }
        let area = overlap(&face.outer) - face.holes.iter().map(|h| overlap(h)).sum::<f64>();
        area > eps.max(1e-12)
    })
}

/// Whether face `f` of the solid crosses the interior of `cell` (not merely its boundary).
fn face_crosses(solid: &Polyhedron, f: usize, cell: &Cell, eps: f64) -> bool {
    let face = &solid.faces[f];
    let polygon: Vec<Point> = face.outer.iter().map(|&v| solid.vertices[v]).collect();
    // Quick rejection: the face's plane must cut the cell.
    let plane = Plane {
        normal: face.normal.into_inner(),
        offset: face.offset,
    };
    let (mut below, mut above) = (false, false);
    for v in &cell.vertices {
        let d = plane.distance(v);
        below |= d < -eps;
        above |= d > eps;
    }
    if !(below && above) {
        return false;
    }
    let clipped = clip_all(polygon, &cell.planes, -eps * 10.0);
    polygon_area(&clipped, &face.normal) > eps
}

/// Clips `polygon` by every half-space `normal · x ≤ offset + shift`.
fn clip_all(mut polygon: Vec<Point>, planes: &[Plane], shift: f64) -> Vec<Point> {
    for plane in planes {
        if polygon.is_empty() {
            break;
        }
        polygon = clip(&polygon, plane, shift);
    }
    polygon
}

/// Sutherland–Hodgman: the part of `polygon` where `normal · x ≤ offset + shift`.
fn clip(polygon: &[Point], plane: &Plane, shift: f64) -> Vec<Point> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (da, db) = (plane.distance(&a) - shift, plane.distance(&b) - shift);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0) != (db < 0.0) && da != db {
            let s = da / (da - db);
            out.push(a + (b - a) * s);
        }
    }
    out
}

/// The area of a planar polygon about `normal`.
fn polygon_area(polygon: &[Point], normal: &Vector) -> f64 {
    if polygon.len() < 3 {
        return 0.0;
    }
    let n = polygon.len();
    (0..n)
        .map(|i| polygon[i].coords.cross(&polygon[(i + 1) % n].coords))
        .sum::<Vector>()
        .dot(normal)
        .abs()
        / 2.0
}

/// The points of a convex planar polygon in counter-clockwise order about `normal`.
fn ordered(points: &[Point], normal: &Vector) -> Vec<Point> {
    if points.len() < 3 {
        return points.to_vec();
    }
    let centre = centroid(points);
    let u = super::polyhedron::any_perpendicular(normal);
    let w = normal.cross(&u);
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| {
        let angle = |p: &Point| (p - centre).dot(&w).atan2((p - centre).dot(&u));
        angle(a).total_cmp(&angle(b))
    });
    sorted
}

/// The cell bounded by `planes`, with its corners; `None` when it has no volume.
fn cell(planes: Vec<Plane>, eps: f64) -> Option<Cell> {
    let mut vertices: Vec<Point> = Vec::new();
    let n = planes.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let m = crate::geom::na::Matrix3::from_rows(&[
                    planes[i].normal.transpose(),
                    planes[j].normal.transpose(),
                    planes[k].normal.transpose(),
                ]);
                if m.determinant().abs() < 1e-9 {
                    continue;
                }
                let Some(x) = m.lu().solve(&Vector::new(
                    planes[i].offset,
                    planes[j].offset,
                    planes[k].offset,
                )) else {
                    continue;
                };
                let p = Point::from(x);
                if planes.iter().all(|q| q.distance(&p) <= eps * 10.0)
                    && !vertices.iter().any(|v| (v - p).norm() <= eps * 10.0)
                {
                    vertices.push(p);
                }
            }
        }
    }
    if vertices.len() < 4 {
        return None;
    }
    // A cell thinner than the tolerance along some plane is no cell.
    let thin = planes.iter().any(|q| {
        vertices
            .iter()
            .map(|v| q.distance(v))
            .fold(0.0f64, f64::min)
            > -eps * 100.0
    });
    if thin {
        return None;
    }
    // Keep the planes that bound a facet (three corners or more on them).
    let planes = planes
        .into_iter()
        .filter(|q| {
            vertices
                .iter()
                .filter(|v| q.distance(v).abs() <= eps * 10.0)
                .count()
                >= 3
        })
        .collect();
    Some(Cell { planes, vertices })
}

fn bounds(points: &[Point]) -> (Vector, Vector) {
    let mut lo = Vector::repeat(f64::INFINITY);
    let mut hi = Vector::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (lo, hi)
}

fn centroid(points: &[Point]) -> Point {
    Point::from(points.iter().map(|p| p.coords).sum::<Vector>() / points.len() as f64)
}

/// Whether `p` lies inside the solid: the parity of a ray's crossings with its faces (rays in a
/// few skew directions, until one passes clear of every face boundary).
pub fn point_inside(solid: &Polyhedron, p: &Point) -> bool {
    const DIRECTIONS: [[f64; 3]; 4] = [
        [0.5771, 0.3182, 0.7519],
        [-0.2719, 0.6932, 0.4143],
        [0.1415, -0.8661, 0.2237],
        [0.9003, 0.1733, -0.3989],
    ];
    let mut parity = false;
    for direction in DIRECTIONS {
        let d = Vector::from(direction).normalize();
        let mut crossings = 0usize;
        let mut clear = true;
        for (f, face) in solid.faces.iter().enumerate() {
            let n = face.normal.into_inner();
            let along = n.dot(&d);
            if along.abs() < 1e-9 {
                continue;
            }
            let t = (face.offset - n.dot(&p.coords)) / along;
            if t <= 0.0 {
                continue;
            }
            let hit = p + d * t;
            let scale = 1e-7 * (1.0 + t);
            let near = solid.face_contains(f, &hit, scale);
            let inside = solid.face_contains(f, &hit, 0.0);
            if near != inside {
                clear = false;
                break;
            }
            crossings += usize::from(inside);
        }
        parity = crossings % 2 == 1;
        if clear {
            break;
        }
    }
    parity
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::shapes;

    fn volume_of(solid: &Polyhedron) -> f64 {
        // Divergence theorem over the polygon faces (holes subtract).
        solid
            .faces
            .iter()
            .map(|f| {
                let area = |lp: &[usize]| {
                    let pts: Vec<Point> = lp.iter().map(|&v| solid.vertices[v]).collect();
                    polygon_area(&pts, &f.normal)
                };
                let a = area(&f.outer) - f.holes.iter().map(|h| area(h)).sum::<f64>();
                a * f.offset
            })
            .sum::<f64>()
            / 3.0
    }

    fn check(solid: &Polyhedron, expected_pieces: usize) -> Vec<ConvexPiece> {
        let pieces = decompose(solid).expect("decomposes");
        assert_eq!(pieces.len(), expected_pieces, "{pieces:#?}");
        let total: f64 = pieces.iter().map(ConvexPiece::volume).sum();
        let exact = volume_of(solid);
        assert!((total - exact).abs() <= exact * 1e-9, "{total} vs {exact}");
        // Every corner of every piece lies in the solid, on or inside its surface.
        for piece in &pieces {
            for v in &piece.vertices {
                let inward =
                    Point::from(v.coords + (centroid(&piece.vertices).coords - v.coords) * 1e-3);
                assert!(point_inside(solid, &inward), "{v}");
            }
        }
        pieces
    }

    #[test]
    fn a_box_is_one_piece_all_outer() {
        let solid = Polyhedron::from_mesh(&shapes::cuboid([0.0; 3], [1.0, 2.0, 3.0])).unwrap();
        let pieces = check(&solid, 1);
        assert_eq!(pieces[0].vertices.len(), 8);
        assert_eq!(pieces[0].planes.len(), 6);
        assert!(pieces[0].outer.iter().all(|&o| o));
    }

    #[test]
    fn the_t_peg_is_two_boxes_and_the_u_block_three() {
        let peg = Polyhedron::from_mesh(&shapes::t_peg()).unwrap();
        let pieces = check(&peg, 2);
        // Each piece is a box: eight corners, six planes; one internal cut at most per piece.
        for piece in &pieces {
            assert_eq!(piece.vertices.len(), 8);
            assert_eq!(piece.planes.len(), 6);
            assert!(piece.outer.iter().filter(|&&o| !o).count() <= 1);
        }
        let block = Polyhedron::from_mesh(&shapes::u_block()).unwrap();
        check(&block, 3);
    }

    #[test]
    fn a_block_with_a_blind_hole_decomposes_exactly() {
        // A 30 mm cube with a 10 mm square hole 20 mm deep in its top.
        let solid = Polyhedron::from_mesh(&shapes::rectilinear(
            &[0.0, 10.0, 20.0, 30.0],
            &[0.0, 10.0, 20.0, 30.0],
            &[0.0, 10.0, 30.0],
            |i, j, k| !(i == 1 && j == 1 && k == 1),
        ))
        .unwrap();
        let pieces = decompose(&solid).unwrap();
        assert!(pieces.len() <= 5, "{}", pieces.len());
        check(&solid, pieces.len());
        // The hole is empty: its centre lies in no piece.
        let centre = Point::new(15.0, 15.0, 25.0);
        assert!(pieces.iter().all(|p| !p.contains(&centre, 0.0)));
    }
}
