//! Minimal samples of four correspondences: uniform (RANSAC, Fischler & Bolles 1981) or
//! progressive (PROSAC, Chum & Matas, "Matching with PROSAC - progressive sample consensus",
//! CVPR 2005) when the caller ranks the points by a quality score.
//!
//! Both draw from the crate's portable generator ([`crate::rng::Rng`]), so a seed gives the
//! same samples on every platform.

use crate::rng::Rng;

/// The size of a minimal sample: four points fix the plane's homography (paper eq. 8).
pub const SAMPLE_SIZE: usize = 4;

/// Uniform in [0, n) (Lemire's multiply-shift; the bias is below n / 2^64).
fn below(rng: &mut Rng, n: usize) -> usize {
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

/// Fills `out` with `out.len()` distinct indices uniform in [0, n) (n >= out.len()).
fn distinct(rng: &mut Rng, n: usize, out: &mut [usize]) {
    for k in 0..out.len() {
        loop {
            let i = below(rng, n);
            if !out[..k].contains(&i) {
                out[k] = i;
                break;
            }
        }
    }
}

/// PROSAC's schedule: after `t` samples, draws come from the `n` best-ranked points.
#[derive(Debug, Clone)]
struct Prosac {
    /// Point indices from the best score to the worst.
    order: Vec<usize>,
    /// The current size of the drawing set.
    n: usize,
    /// T_n of the paper (real-valued) and T'_n (the sample count at which n grows).
    t_n: f64,
    t_prime: usize,
    /// T_N: the number of samples after which PROSAC draws like RANSAC.
    t_max: f64,
}

impl Prosac {
    fn new(scores: &[f64]) -> Self {
        let mut order: Vec<usize> = (0..scores.len()).collect();
        // Best first; ties keep the input order (a stable sort), NaN scores last.
        order.sort_by(|&a, &b| {
            let (sa, sb) = (scores[a], scores[b]);
            match (sa.is_nan(), sb.is_nan()) {
                (false, false) => sb.total_cmp(&sa),
                (x, y) => x.cmp(&y),
            }
        });
        let big_n = scores.len();
        let t_max = 200_000.0;
        // T_m = T_N prod_{i=0}^{m-1} (m - i) / (N - i), the expected number of samples
        // drawn from the m best points among T_N uniform ones (Chum & Matas 2005, eq. 3).
        let m = SAMPLE_SIZE;
        let mut t_n = t_max;
        for i in 0..m {
            t_n *= (m - i) as f64 / (big_n - i) as f64;
        }
        Prosac {
            order,
            n: m,
            t_n,
            t_prime: 1,
            t_max,
        }
    }

    /// The `t`-th sample (t = 1, 2, ...), as indices into the original points.
    fn sample(&mut self, rng: &mut Rng, t: usize, out: &mut [usize; SAMPLE_SIZE]) {
        let big_n = self.order.len();
        let m = SAMPLE_SIZE;
        if t as f64 > self.t_max || self.n >= big_n {
            distinct(rng, big_n, out);
            return;
        }
        if t == self.t_prime && self.n < big_n {
            // Grow the drawing set: T_{n+1} = T_n (n + 1) / (n + 1 - m) (eq. 4), and
            // T'_{n+1} = T'_n + ceil(T_{n+1} - T_n).
            let next = self.t_n * (self.n + 1) as f64 / (self.n + 1 - m) as f64;
            self.t_prime += (next - self.t_n).ceil().max(1.0) as usize;
            self.t_n = next;
            self.n += 1;
        }
        // The newest point of the drawing set with m - 1 others from the better ones, as the
        // paper's step 2 (while T'_n >= t); the set is at least m points.
        let mut local = [0usize; SAMPLE_SIZE];
        distinct(rng, self.n - 1, &mut local[..m - 1]);
        local[m - 1] = self.n - 1;
        for (o, l) in out.iter_mut().zip(local) {
            *o = self.order[l];
        }
    }
}

/// The sampler of the estimator: uniform, or PROSAC when scores are given.
#[derive(Debug, Clone)]
pub struct Sampler {
    rng: Rng,
    n: usize,
    prosac: Option<Prosac>,
    drawn: usize,
}

impl Sampler {
    /// A sampler over `n >= 4` points; `scores` (one per point, higher is better) switch on
    /// PROSAC ordering.
    pub fn new(seed: u64, n: usize, scores: Option<&[f64]>) -> Self {
        Sampler {
            rng: Rng::new(seed),
            n,
            prosac: scores.map(Prosac::new),
            drawn: 0,
        }
    }

    /// With PROSAC: the point indices from the best score down, and how many of them the
    /// samples are currently drawn from.
    pub fn drawing_set(&self) -> Option<(&[usize], usize)> {
        self.prosac.as_ref().map(|p| (&p.order[..], p.n))
    }

    /// The next sample of four distinct indices.
    pub fn next(&mut self, out: &mut [usize; SAMPLE_SIZE]) {
        self.drawn += 1;
        match &mut self.prosac {
            Some(p) => p.sample(&mut self.rng, self.drawn, out),
            None => distinct(&mut self.rng, self.n, out),
        }
    }
}

/// Every sample of four of `n` indices, in an order shuffled by the seed (Fisher-Yates), when
/// there are at most `limit` of them; `None` otherwise. For few elements (a field of a dozen
/// lines has a few hundred samples) drawing at random repeats samples and, when none is good,
/// runs to the sample limit; the list ends the search after each sample was tried once.
pub fn every_sample(seed: u64, n: usize, limit: usize) -> Option<Vec<[usize; SAMPLE_SIZE]>> {
    let count = (n as u128
        * n.saturating_sub(1) as u128
        * n.saturating_sub(2) as u128
        * n.saturating_sub(3) as u128)
        / 24;
    if count > limit as u128 {
        return None;
    }
    let mut all = Vec::with_capacity(count as usize);
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    all.push([a, b, c, d]);
                }
            }
        }
    }
    let mut rng = Rng::new(seed);
    for i in (1..all.len()).rev() {
        all.swap(i, below(&mut rng, i + 1));
    }
    Some(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_distinct_in_range_and_reproducible() {
        let mut a = Sampler::new(7, 10, None);
        let mut b = Sampler::new(7, 10, None);
        let mut counts = [0usize; 10];
        for _ in 0..2000 {
            let (mut x, mut y) = ([0; 4], [0; 4]);
            a.next(&mut x);
            b.next(&mut y);
            assert_eq!(x, y);
            for i in 0..4 {
                assert!(x[i] < 10);
                assert!(!x[..i].contains(&x[i]));
                counts[x[i]] += 1;
            }
        }
        // 8000 draws over 10 points: each near 800.
        assert!(
            counts.iter().all(|&c| (700..900).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn every_sample_lists_each_combination_once_in_a_seeded_order() {
        let a = every_sample(3, 7, 1000).unwrap();
        assert_eq!(a.len(), 35);
        let mut sorted = a.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 35);
        assert!(a
            .iter()
            .all(|s| s.windows(2).all(|w| w[0] < w[1]) && s[3] < 7));
        assert_eq!(every_sample(3, 7, 1000).unwrap(), a);
        assert_ne!(every_sample(4, 7, 1000).unwrap(), a);
        assert!(every_sample(3, 7, 34).is_none());
        assert_eq!(every_sample(0, 3, 10).unwrap().len(), 0);
    }

    #[test]
    fn prosac_starts_with_the_best_ranked_points() {
        let scores: Vec<f64> = (0..100).map(|i| i as f64).collect(); // best = 99, 98, ...
        let mut s = Sampler::new(1, 100, Some(&scores));
        let mut x = [0; 4];
        s.next(&mut x);
        // The first sample: the fifth best with three of the four best (the paper's step 2).
        assert!(x.contains(&95) && x.iter().all(|&i| i >= 95), "{x:?}");
        // Early samples stay among the best-ranked points.
        for _ in 0..50 {
            s.next(&mut x);
            assert!(x.iter().all(|&i| i >= 80), "{x:?}");
        }
    }
}
