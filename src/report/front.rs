//! Reading a run directory (`front.toml`, `history.csv`) and picking its notable designs.

use anyhow::{bail, Context, Result};
use std::path::Path;

use crate::design::file::{DesignFile, ObjectivesRecord};
use crate::design::front::{FrontFile, HistoryRow};

pub const FRONT: &str = "front.toml";
pub const HISTORY: &str = "history.csv";

/// A run as the report sees it.
pub struct Run {
    pub front: FrontFile,
    pub history: Vec<HistoryRow>,
}

/// Front members of note, as indices into `front.designs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Picks {
    /// Minimum energy f1 (the paper's S1).
    pub s1: usize,
    /// Minimum tracking error f2 (the paper's S2).
    pub s2: usize,
    /// Closest to the ideal point after min-max normalization.
    pub knee: usize,
}

pub fn load(dir: &Path) -> Result<Run> {
    let path = dir.join(FRONT);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let front: FrontFile =
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    if front.designs.is_empty() {
        bail!("{}: the front holds no designs", path.display());
    }
    let history = load_history(&dir.join(HISTORY))?;
    Ok(Run { front, history })
}

/// The history is optional: an absent file gives an empty one.
fn load_history(path: &Path) -> Result<Vec<HistoryRow>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    reader
        .deserialize()
        .collect::<Result<Vec<HistoryRow>, _>>()
        .with_context(|| format!("parsing {}", path.display()))
}

/// The objectives of a front member, or an error naming it.
pub fn objectives(d: &DesignFile, k: usize) -> Result<&ObjectivesRecord> {
    d.objectives
        .as_ref()
        .with_context(|| format!("{FRONT}: design {} has no [objectives]", k + 1))
}

pub fn vector(o: &ObjectivesRecord) -> [f64; 3] {
    [o.energy_w2_s, o.tracking_rad2_s, o.weight_kg]
}

/// S1, S2 and the knee among the feasible members (among all when none is feasible).
pub fn picks(front: &FrontFile) -> Result<Picks> {
    let all: Vec<(usize, [f64; 3], bool)> = front
        .designs
        .iter()
        .enumerate()
        .map(|(k, d)| objectives(d, k).map(|o| (k, vector(o), o.feasible)))
        .collect::<Result<_>>()?;
    let feasible: Vec<(usize, [f64; 3])> = all.iter().filter(|p| p.2).map(|p| (p.0, p.1)).collect();
    let pool = if feasible.is_empty() {
        all.iter().map(|p| (p.0, p.1)).collect()
    } else {
        feasible
    };
    let argmin = |score: &dyn Fn(&[f64; 3]) -> f64| {
        pool.iter()
            .min_by(|a, b| score(&a.1).total_cmp(&score(&b.1)))
            .map(|p| p.0)
            .unwrap_or(0)
    };
    let points: Vec<[f64; 3]> = pool.iter().map(|p| p.1).collect();
    let (lo, hi) = extent(&points);
    Ok(Picks {
        s1: argmin(&|f| f[0]),
        s2: argmin(&|f| f[1]),
        knee: argmin(&|f| knee_distance(f, &lo, &hi)),
    })
}

fn extent(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Euclidean distance to the ideal point after scaling each objective to [0, 1] over the
/// pool; a flat objective contributes nothing.
pub fn knee_distance(f: &[f64; 3], lo: &[f64; 3], hi: &[f64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let span = hi[k] - lo[k];
            let z = if span > 0.0 {
                (f[k] - lo[k]) / span
            } else {
                0.0
            };
            z * z
        })
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_knee_is_the_balanced_point() {
        let lo = [0.0, 0.0, 0.0];
        let hi = [1.0, 1.0, 1.0];
        let balanced = knee_distance(&[0.3, 0.3, 0.3], &lo, &hi);
        let extreme = knee_distance(&[0.0, 1.0, 0.0], &lo, &hi);
        assert!(balanced < extreme);
        assert_eq!(knee_distance(&[5.0, 0.0, 0.0], &lo, &[5.0, 1.0, 1.0]), 1.0);
    }
}
