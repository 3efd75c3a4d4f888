//! Spatial relations derived from 3-D boxes, and checks of stated relations
//! against them.
//!
//! Boxes are axis-aligned, in metres, in the robot frame of DESIGN.md: x
//! forward (away from the robot), y left, z up. For an edge `object1 REL
//! object2` with boxes `a` and `b`:
//!
//! * `left_of` when `a.center.y - b.center.y > direction_margin`, `right_of`
//!   when `b.center.y - a.center.y > direction_margin`;
//! * `in_front_of` (nearer the robot) when `b.center.x - a.center.x >
//!   direction_margin`, `behind` when `a.center.x - b.center.x >
//!   direction_margin`;
//! * `higher_than` / `lower_than` likewise from z;
//! * the *surface gap* is the Euclidean length of the per-axis gaps
//!   `max(0, |a.c - b.c| - (a.s + b.s)/2)` (0 when the boxes meet or overlap);
//!   `touching` when gap <= `touching_max_gap`, `close` when gap <=
//!   `close_max_gap`, `far` when gap >= `far_min_gap` (between the two:
//!   neither).
//!
//! A stated relation *contradicts* the boxes when the boxes give its
//! opposite (`left_of` stated, `right_of` derived; `close` stated, `far`
//! derived and the reverse), or when `touching` (or `is_touching: true`) is
//! stated and the gap is over `touching_max_gap`. Relations the boxes leave
//! open (within the margin, or a gap between close and far) never
//! contradict.

use nalgebra::Vector3;
use rustc_hash::FxHashMap;

use crate::diagnostic::Diagnostic;
use crate::model::{BBox, SpatialRelation, TaskGraph};

/// Thresholds of the derivation, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryConfig {
    /// Centre offset along an axis below which no direction holds (default 0.05).
    pub direction_margin: f64,
    /// Largest surface gap that still counts as touching (default 0.02).
    pub touching_max_gap: f64,
    /// Largest surface gap that counts as close, within reach (default 1.0).
    pub close_max_gap: f64,
    /// Smallest surface gap that counts as far, navigation needed (default 2.0).
    pub far_min_gap: f64,
}

impl Default for GeometryConfig {
    fn default() -> Self {
        GeometryConfig {
            direction_margin: 0.05,
            touching_max_gap: 0.02,
            close_max_gap: 1.0,
            far_min_gap: 2.0,
        }
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// The distance between the surfaces of two boxes (0 when they meet or overlap).
pub fn surface_gap(a: &BBox, b: &BBox) -> f64 {
    let d = (v3(a.center) - v3(b.center)).abs();
    let half = (v3(a.size) + v3(b.size)) * 0.5;
    (d - half).map(|x| x.max(0.0)).norm()
}

/// The spatial relations `a REL b` that the boxes imply, in canonical order.
pub fn derive_relations(a: &BBox, b: &BBox, cfg: &GeometryConfig) -> Vec<SpatialRelation> {
    let d = v3(a.center) - v3(b.center);
    let m = cfg.direction_margin;
    let mut out = Vec::new();
    if d.y > m {
        out.push(SpatialRelation::LeftOf);
    }
    if d.y < -m {
        out.push(SpatialRelation::RightOf);
    }
    if d.x < -m {
        out.push(SpatialRelation::InFrontOf);
    }
    if d.x > m {
        out.push(SpatialRelation::Behind);
    }
    if d.z > m {
        out.push(SpatialRelation::HigherThan);
    }
    if d.z < -m {
        out.push(SpatialRelation::LowerThan);
    }
    let gap = surface_gap(a, b);
    if gap <= cfg.close_max_gap {
        out.push(SpatialRelation::Close);
    }
    if gap >= cfg.far_min_gap {
        out.push(SpatialRelation::Far);
    }
    if gap <= cfg.touching_max_gap {
        out.push(SpatialRelation::Touching);
    }
    out.sort();
    out
}

/// The stated relations the boxes contradict, each with the reason.
pub fn contradictions(
    stated: &[SpatialRelation],
    is_touching: Option<bool>,
    a: &BBox,
    b: &BBox,
    cfg: &GeometryConfig,
) -> Vec<(SpatialRelation, String)> {
    let derived = derive_relations(a, b, cfg);
    let gap = surface_gap(a, b);
    let d = v3(a.center) - v3(b.center);
    let mut out = Vec::new();
    for &r in stated {
        if r == SpatialRelation::Touching {
            if gap > cfg.touching_max_gap {
                out.push((
                    r,
                    format!("touching is stated but the boxes are {gap:.2} m apart"),
                ));
            }
            continue;
        }
        let Some(opp) = r.opposite() else { continue };
        if derived.contains(&opp) {
            let why = match r {
                SpatialRelation::LeftOf | SpatialRelation::RightOf => {
                    format!("y {:+.2} m", d.y)
                }
                SpatialRelation::InFrontOf | SpatialRelation::Behind => {
                    format!("x {:+.2} m", d.x)
                }
                SpatialRelation::HigherThan | SpatialRelation::LowerThan => {
                    format!("z {:+.2} m", d.z)
                }
                _ => format!("surface gap {gap:.2} m"),
            };
            out.push((r, format!("{r} is stated but the boxes give {opp} ({why})")));
        }
    }
    if is_touching == Some(true)
        && gap > cfg.touching_max_gap
        && !stated.contains(&SpatialRelation::Touching)
    {
        out.push((
            SpatialRelation::Touching,
            format!("is_touching is true but the boxes are {gap:.2} m apart"),
        ));
    }
    out
}

/// The relations the boxes imply for each edge whose two ends have boxes:
/// (edge index, relations object1 REL object2), in edge order.
pub fn derive_edge_relations(
    g: &TaskGraph,
    cfg: &GeometryConfig,
) -> Vec<(usize, Vec<SpatialRelation>)> {
    let boxes = boxes_by_id(g);
    g.edges
        .iter()
        .enumerate()
        .filter_map(|(i, e)| {
            let a = boxes.get(e.object1.id.as_str()).copied().flatten()?;
            let b = boxes.get(e.object2.id.as_str()).copied().flatten()?;
            Some((i, derive_relations(a, b, cfg)))
        })
        .collect()
}

fn boxes_by_id(g: &TaskGraph) -> FxHashMap<&str, Option<&BBox>> {
    let mut boxes: FxHashMap<&str, Option<&BBox>> = FxHashMap::default();
    for n in &g.nodes {
        boxes.entry(n.id.as_str()).or_insert(n.bbox.as_ref());
    }
    boxes
}

/// Checks every edge whose two ends have boxes: stated relations that
/// contradict the boxes are errors (code `geometry-contradiction`).
pub fn check_geometry(g: &TaskGraph, cfg: &GeometryConfig) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let boxes = boxes_by_id(g);
    for (i, e) in g.edges.iter().enumerate() {
        let (Some(Some(a)), Some(Some(b))) = (
            boxes.get(e.object1.id.as_str()),
            boxes.get(e.object2.id.as_str()),
        ) else {
            continue;
        };
        for (r, why) in contradictions(&e.spatial, e.is_touching, a, b, cfg) {
            let path = match e.spatial.iter().position(|&s| s == r) {
                Some(_) => format!("edges[{i}].spatial_relations"),
                None => format!("edges[{i}].is_touching"),
            };
            out.push(Diagnostic::error(
                path,
                "geometry-contradiction",
                format!("'{}' {r} '{}': {why}", e.object1.id, e.object2.id),
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use SpatialRelation::*;

    fn bx(c: [f64; 3], s: [f64; 3]) -> BBox {
        BBox { center: c, size: s }
    }

    #[test]
    fn gap_between_surfaces() {
        let a = bx([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        assert_eq!(surface_gap(&a, &bx([1.0, 0.0, 0.0], [1.0, 1.0, 1.0])), 0.0);
        assert!((surface_gap(&a, &bx([3.0, 0.0, 0.0], [1.0, 1.0, 1.0])) - 2.0).abs() < 1e-12);
        // Diagonal: gaps 3 and 4 on two axes give 5.
        let far = bx([4.0, 5.0, 0.0], [1.0, 1.0, 1.0]);
        assert!((surface_gap(&a, &far) - 5.0).abs() < 1e-12);
        assert_eq!(surface_gap(&a, &bx([0.2, 0.1, 0.0], [0.1, 0.1, 0.1])), 0.0);
    }

    #[test]
    fn robot_frame_directions() {
        let cfg = GeometryConfig::default();
        // a: nearer the robot (smaller x), to the left (larger y), above (larger z).
        let a = bx([1.0, 0.5, 1.2], [0.1, 0.1, 0.1]);
        let b = bx([1.5, 0.0, 0.8], [0.1, 0.1, 0.1]);
        let r = derive_relations(&a, &b, &cfg);
        assert_eq!(r, vec![LeftOf, InFrontOf, HigherThan, Close]);
        let r = derive_relations(&b, &a, &cfg);
        assert_eq!(r, vec![RightOf, Behind, LowerThan, Close]);
    }

    #[test]
    fn distance_classes_and_margin() {
        let cfg = GeometryConfig::default();
        let a = bx([0.0, 0.0, 0.0], [0.2, 0.2, 0.2]);
        // Offsets within the margin give no direction; overlapping boxes touch.
        let b = bx([0.03, 0.02, 0.0], [0.2, 0.2, 0.2]);
        assert_eq!(derive_relations(&a, &b, &cfg), vec![Close, Touching]);
        // 1.5 m gap: neither close nor far.
        let mid = bx([1.7, 0.0, 0.0], [0.2, 0.2, 0.2]);
        assert_eq!(derive_relations(&a, &mid, &cfg), vec![InFrontOf]);
        let far = bx([3.2, 0.0, 0.0], [0.2, 0.2, 0.2]);
        assert_eq!(derive_relations(&a, &far, &cfg), vec![InFrontOf, Far]);
    }

    #[test]
    fn edge_relations_from_a_graph() {
        let g = crate::json::parse_graph(
            r#"{"task_instruction": "t", "nodes": [
                {"id": "remote", "label": "remote", "bbox": {"center": [1, 0.5, 0.5], "size": [0.2, 0.1, 0.05]}},
                {"id": "tv", "label": "tv", "bbox": {"center": [4, 0, 1], "size": [0.1, 1.2, 0.7]}},
                {"id": "lamp", "label": "lamp"}],
              "edges": [{"functional_relationship": "control", "object1": "remote", "object2": "tv"},
                        {"functional_relationship": "control", "object1": "remote", "object2": "lamp"}]}"#,
        )
        .unwrap();
        let d = derive_edge_relations(&g, &GeometryConfig::default());
        assert_eq!(d, vec![(0, vec![LeftOf, InFrontOf, LowerThan, Far])]);
    }

    #[test]
    fn contradiction_reports() {
        let cfg = GeometryConfig::default();
        let a = bx([1.0, 0.0, 1.0], [0.1, 0.1, 0.1]);
        let b = bx([1.0, 2.0, 1.0], [0.1, 0.1, 0.1]);
        // a is right of b (smaller y) and 1.9 m away.
        let c = contradictions(&[LeftOf, Close, Touching], None, &a, &b, &cfg);
        let rels: Vec<SpatialRelation> = c.iter().map(|(r, _)| *r).collect();
        assert_eq!(rels, vec![LeftOf, Touching]);
        assert!(c[0].1.contains("right_of"), "{}", c[0].1);
        // Close is not contradicted at 1.9 m (far starts at 2.0); far is not either.
        assert!(contradictions(&[Far], None, &a, &b, &cfg).is_empty());
        assert_eq!(
            contradictions(&[RightOf], Some(true), &a, &b, &cfg).len(),
            1
        );
        let near = bx([1.0, 0.3, 1.0], [0.1, 0.1, 0.1]);
        assert_eq!(contradictions(&[Far], None, &a, &near, &cfg)[0].0, Far);
    }
}
