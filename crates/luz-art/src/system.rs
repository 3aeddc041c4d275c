//! The linear model `y = A c` ART and SIRT solve (theory §5), seen through one trait, and the
//! schedules in which ART visits its equations.

use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// One row or column of A: (index, a_ij) pairs.
pub type Entries = Vec<(u32, f64)>;

/// The order in which ART visits equations (theory §5: random or multilevel orders converge
/// faster than sequential ones). What is ordered depends on the system: projection systems
/// order their views, voxel systems the voxels within each slab (see their docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Order {
    /// The natural order.
    Sequential,
    /// A random permutation from the seed (the same seed gives the same result).
    Random {
        /// Seed of the permutation.
        seed: u64,
    },
    /// Consecutive equations far apart: views chosen greedily to be as far as possible from
    /// the previous ones; voxels visited by interleaved sub-grids of stride 4.
    Spread,
}

impl std::str::FromStr for Order {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sequential" => Ok(Order::Sequential),
            "random" => Ok(Order::Random { seed: 1 }),
            "spread" => Ok(Order::Spread),
            other => match other.strip_prefix("random:").map(str::parse::<u64>) {
                Some(Ok(seed)) => Ok(Order::Random { seed }),
                _ => Err(format!(
                    "unknown order '{other}': expected sequential, random, random:SEED or spread"
                )),
            },
        }
    }
}

impl std::fmt::Display for Order {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Order::Sequential => f.write_str("sequential"),
            Order::Random { seed } => write!(f, "random:{seed}"),
            Order::Spread => f.write_str("spread"),
        }
    }
}

/// How ART visits the equations in one iteration: phases run one after the other; the
/// blocks of a phase share no unknown, so they may run in parallel, and the result equals
/// visiting them one after the other (the Kaczmarz updates of rows with disjoint supports
/// commute). Each block lists equation indices in visiting order.
pub type Schedule = Vec<Vec<Vec<u32>>>;

/// A linear system `y = A c` with sparse rows, as ART and SIRT need it.
pub trait LinearSystem: Sync {
    /// Number of unknowns (coefficients), including the inactive ones.
    fn unknowns(&self) -> usize;

    /// The measurements y, one per equation.
    fn measurements(&self) -> &[f64];

    /// Replaces `out` with the non-zero entries (j, a_ij) of row i, every unknown included.
    fn row(&self, i: usize, out: &mut Entries);

    /// Replaces `out` with the non-zero entries (i, a_ij) of column j over the equations.
    fn column(&self, j: usize, out: &mut Entries);

    /// Whether unknown j is solved for; inactive unknowns keep their value (band
    /// restriction).
    fn is_active(&self, _j: usize) -> bool {
        true
    }

    /// The schedule of one ART iteration for `order`.
    fn schedule(&self, order: Order) -> Schedule;

    /// One ART iteration over `schedule` with relaxation `lambda` (theory §5 eq 3.8, see
    /// [`crate::art`]), updating `c`. The default is [`row_action_sweep`], row by row
    /// through [`LinearSystem::row`]; a system with a faster kernel for the same rows may
    /// override it (the result may differ by rounding only).
    fn art_sweep(&self, schedule: &Schedule, lambda: f64, c: &mut [f64]) {
        row_action_sweep(self, schedule, lambda, c);
    }

    /// One SIRT iteration `c_j ← c_j + λ / C_j · Σ_i a_ij (y_i − (Ac)_i)/R_i` (see
    /// [`crate::sirt`]) with a kernel of the system's own; returns false, changing
    /// nothing, when the system has none (the default), and the solver goes through rows
    /// and columns.
    fn simultaneous_sweep(&self, _lambda: f64, _c: &mut [f64]) -> bool {
        false
    }

    /// (‖y − Ac‖², ‖y‖²). The default goes through [`LinearSystem::row`]; a system may
    /// override it with a faster forward projection of the same matrix.
    fn residual_parts(&self, c: &[f64]) -> (f64, f64) {
        row_residual_parts(self, c)
    }
}

/// ART through [`LinearSystem::row`]: for each equation i of the schedule,
/// `c_j ← c_j + λ (y_i − Σ_k a_ik c_k) / (Σ_k a_ik²) · a_ij` for every active unknown j
/// of the row (inactive unknowns enter the sum Σ a_ik c_k only). Blocks of one phase run in
/// parallel; they share no unknown, so the result equals one sequential sweep.
pub fn row_action_sweep<S: LinearSystem + ?Sized>(
    system: &S,
    schedule: &Schedule,
    lambda: f64,
    c: &mut [f64],
) {
    let y = system.measurements();
    let shared: Vec<AtomicU64> = c.iter().map(|v| AtomicU64::new(v.to_bits())).collect();
    let get = |j: usize| f64::from_bits(shared[j].load(Ordering::Relaxed));
    for phase in schedule {
        phase.par_iter().for_each_init(Entries::new, |buf, block| {
            for &i in block {
                let i = i as usize;
                system.row(i, buf);
                let mut dot = 0.0;
                let mut norm = 0.0;
                for &(j, a) in buf.iter() {
                    dot += a * get(j as usize);
                    if system.is_active(j as usize) {
                        norm += a * a;
                    }
                }
                if norm <= 0.0 {
                    continue;
                }
                let delta = lambda * (y[i] - dot) / norm;
                for &(j, a) in buf.iter() {
                    let j = j as usize;
                    if system.is_active(j) {
                        let v = get(j) + delta * a;
                        shared[j].store(v.to_bits(), Ordering::Relaxed);
                    }
                }
            }
        });
    }
    for (cj, a) in c.iter_mut().zip(&shared) {
        *cj = f64::from_bits(a.load(Ordering::Relaxed));
    }
}

/// (‖y − Ac‖², ‖y‖²) through [`LinearSystem::row`], parallel over equations.
pub fn row_residual_parts<S: LinearSystem + ?Sized>(system: &S, c: &[f64]) -> (f64, f64) {
    let y = system.measurements();
    (0..y.len())
        .into_par_iter()
        .map_init(Entries::new, |buf, i| {
            system.row(i, buf);
            let ac: f64 = buf.iter().map(|&(j, a)| a * c[j as usize]).sum();
            let r = y[i] - ac;
            (r * r, y[i] * y[i])
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// A small deterministic generator (SplitMix64) for random orders.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix(pub u64);

impl SplitMix {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Fisher–Yates shuffle.
    pub(crate) fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = (self.next() % (i as u64 + 1)) as usize;
            v.swap(i, j);
        }
    }
}

/// The view order for `order`: identity, a seeded shuffle, or greedy spreading (each next
/// view minimises its largest |cos| to the previous 8 views; d and −d give the same
/// parallel projection).
pub fn view_order(directions: &[DVec3], order: Order) -> Vec<usize> {
    let n = directions.len();
    match order {
        Order::Sequential => (0..n).collect(),
        Order::Random { seed } => {
            let mut v: Vec<usize> = (0..n).collect();
            SplitMix(seed).shuffle(&mut v);
            v
        }
        Order::Spread => {
            let mut used = vec![false; n];
            let mut out = Vec::with_capacity(n);
            if n == 0 {
                return out;
            }
            out.push(0);
            used[0] = true;
            while out.len() < n {
                let recent = &out[out.len().saturating_sub(8)..];
                let mut best = (f64::INFINITY, 0);
                for (j, &u) in used.iter().enumerate() {
                    if u {
                        continue;
                    }
                    let worst = recent
                        .iter()
                        .map(|&r| directions[r].dot(directions[j]).abs())
                        .fold(0.0, f64::max);
                    if worst < best.0 {
                        best = (worst, j);
                    }
                }
                used[best.1] = true;
                out.push(best.1);
            }
            out
        }
    }
}
