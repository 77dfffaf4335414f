//! The glyph mesh: a constrained Delaunay triangulation (spade) of the
//! sampled outline, faces inside the glyph only. The Jacobian and ARAP losses
//! measure how each face is stretched.

use super::Outline;
use glam::Vec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<Vec2>,
    pub faces: Vec<[u32; 3]>,
}

impl Mesh {
    /// Triangulates `outline` sampled at `per_segment` points per cubic.
    /// Faces whose centroid lies outside the glyph (non-zero rule) are dropped.
    pub fn of_outline(outline: &Outline, per_segment: usize) -> Mesh {
        Self::triangulate(outline, per_segment, false)
    }

    /// Like [`Mesh::of_outline`], but keeps the faces of counters and of the
    /// gaps between strokes too (the convex hull of the samples): a map that
    /// keeps these faces undistorted keeps holes open and parts together.
    pub fn of_outline_filled(outline: &Outline, per_segment: usize) -> Mesh {
        Self::triangulate(outline, per_segment, true)
    }

    fn triangulate(outline: &Outline, per_segment: usize, keep_outside: bool) -> Mesh {
        let mut points: Vec<Point2<f64>> = Vec::new();
        let mut edges: Vec<[usize; 2]> = Vec::new();
        let mut rings: Vec<Vec<Vec2>> = Vec::new();
        for contour in &outline.contours {
            let mut ring = contour.sample(per_segment);
            ring.dedup_by(|a, b| a.distance_squared(*b) < 1e-8);
            while ring.len() > 1 && ring[0].distance_squared(ring[ring.len() - 1]) < 1e-8 {
                ring.pop();
            }
            if ring.len() < 3 {
                continue;
            }
            let base = points.len();
            for (i, p) in ring.iter().enumerate() {
                points.push(Point2::new(p.x as f64, p.y as f64));
                edges.push([base + i, base + (i + 1) % ring.len()]);
            }
            rings.push(ring);
        }
        if points.len() < 3 {
            return Mesh::default();
        }
        // Duplicate points across contours are merged by spade; conflicting
        // constraints (touching contours) are skipped rather than panicking.
        let Ok(cdt) = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(points, edges, |_| {}) else {
            return Mesh::default();
        };
        let vertices: Vec<Vec2> =
            cdt.vertices().map(|v| Vec2::new(v.position().x as f32, v.position().y as f32)).collect();
        let mut faces = Vec::new();
        for f in cdt.inner_faces() {
            let vs = f.vertices().map(|v| v.fix().index() as u32);
            let c = (vertices[vs[0] as usize] + vertices[vs[1] as usize] + vertices[vs[2] as usize]) / 3.0;
            if keep_outside || winding(&rings, c) != 0 {
                faces.push(vs);
            }
        }
        Mesh { vertices, faces }
    }

    /// Total area of the faces (always positive).
    pub fn area(&self) -> f32 {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| self.vertices[i as usize]);
                0.5 * (b - a).perp_dot(c - a).abs()
            })
            .sum()
    }
}

/// Winding number of the closed polylines `rings` around `p`.
pub fn winding(rings: &[Vec<Vec2>], p: Vec2) -> i32 {
    let mut w = 0;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let a = ring[i];
            let b = ring[(i + 1) % n];
            let side = (b - a).perp_dot(p - a);
            if a.y <= p.y {
                if b.y > p.y && side > 0.0 {
                    w += 1;
                }
            } else if b.y <= p.y && side < 0.0 {
                w -= 1;
            }
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Contour;

    #[test]
    fn ring_mesh_covers_the_ring_only() {
        let sq = |x: f32, s: f32, rev: bool| {
            let mut pts = vec![Vec2::new(x, x), Vec2::new(x + s, x), Vec2::new(x + s, x + s), Vec2::new(x, x + s)];
            if rev {
                pts.reverse();
            }
            Contour::from_polygon(&pts)
        };
        let o = Outline { contours: vec![sq(0.0, 10.0, false), sq(3.0, 4.0, true)] };
        let m = Mesh::of_outline(&o, 4);
        assert!((m.area() - 84.0).abs() < 1e-3, "area {}", m.area());
        assert!(m.faces.len() >= 8);
        let filled = Mesh::of_outline_filled(&o, 4);
        assert!((filled.area() - 100.0).abs() < 1e-3, "filled area {}", filled.area());
    }
}
