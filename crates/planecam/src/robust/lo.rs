//! Local optimization of a so-far-the-best hypothesis (LO-RANSAC: Chum, Matas & Kittler,
//! "Locally optimized RANSAC", DAGM 2003; the iteratively reweighted inner step and the
//! shrinking threshold as in Lebeda, Matas & Chum, "Fixing the locally optimized RANSAC",
//! BMVC 2012).
//!
//! Each round takes the points within a threshold of the current hypothesis, weights them
//! by Tukey's biweight of their error, w_i = (1 - e_i^2 / c^2)^2 for e_i < c, refits the
//! homography by the weighted normalized DLT and solves eq. (10) for the camera. The radius c
//! starts at [`LO_THRESHOLD_MULTIPLIERS`]`[0]` times the inlier threshold and shrinks to it:
//! a minimal sample's camera is noisy, so true inliers may lie a little beyond the threshold
//! of it. A refit is kept only if its MSAC score is better.

use nalgebra::Vector2;

use crate::robust::model::{weighted, Plausible};
use crate::robust::scoring::{msac, Hypothesis, Score};

/// The radius of the weights in each round, in units of the inlier threshold.
pub const LO_THRESHOLD_MULTIPLIERS: [f64; 4] = [3.0, 2.0, 1.5, 1.0];

/// Reused buffers of the local optimization.
#[derive(Debug, Default)]
pub struct Workspace {
    object: Vec<Vector2<f64>>,
    image: Vec<Vector2<f64>>,
    weights: Vec<f64>,
}

/// Improves `best` (with score `score`) by iteratively reweighted refits; returns the best
/// hypothesis and score found (the input when nothing improved).
pub fn optimize(
    best: Hypothesis,
    score: Score,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    threshold: f64,
    opts: &Plausible,
    ws: &mut Workspace,
) -> (Hypothesis, Score) {
    let t2 = threshold * threshold;
    let (mut best, mut score) = (best, score);
    let mut current = best;
    for mult in LO_THRESHOLD_MULTIPLIERS {
        let c2 = t2 * mult * mult;
        ws.object.clear();
        ws.image.clear();
        ws.weights.clear();
        for (p, q) in object.iter().zip(image) {
            let e2 = current.error2(p, q);
            if e2 < c2 {
                let a = 1.0 - e2 / c2;
                ws.object.push(*p);
                ws.image.push(*q);
                ws.weights.push(a * a);
            }
        }
        if ws.object.len() < 5 {
            break;
        }
        let Ok(h) = weighted(&ws.object, &ws.image, &ws.weights, opts) else {
            continue;
        };
        current = h;
        if let Some(s) = msac(&h, object, image, t2, score.cost) {
            if s.cost < score.cost {
                best = h;
                score = s;
            }
        }
    }
    (best, score)
}
