//! Kriging: Gaussian-process regression with a polynomial trend ("universal kriging"), its
//! hyperparameters by maximum likelihood, and the prediction's standard error.
//!
//! The response at the scaled point `u` is modelled as a trend plus a stationary Gaussian
//! process, observed with a small independent error (the nugget η, relative to σ²):
//!
//! ```text
//! y(u) = f(u)ᵀβ + Z(u),   cov(Z(u), Z(u')) = σ² r(u − u'),   observations y_i + ε_i, var ε_i = σ² η
//! squared exponential:  r(d) = exp(−½ s²)
//! Matérn 5/2:           r(d) = (1 + √5 s + 5 s²/3) exp(−√5 s)         s² = Σ_k (d_k / ℓ_k)²
//! trend f:              the monomials of total degree 0 to 3 (constant, linear, quadratic, cubic)
//! ```
//!
//! For given length scales ℓ and nugget η, with `R = [r(u_i − u_j)] + η I = L Lᵀ` (Cholesky) and
//! `F = [f(u_i)ᵀ]` (p columns): the generalised least-squares trend
//! `β = (FᵀR⁻¹F)⁻¹ FᵀR⁻¹ y`, the process variance `σ² = (y − Fβ)ᵀ R⁻¹ (y − Fβ) / (n − p)`, and
//! the restricted (REML) negative log-likelihood concentrated on σ²,
//! `½ (n − p) ln σ² + ½ ln det R + ½ ln det FᵀR⁻¹F` (constants dropped; Harville, JASA 72, 1977).
//! The hyperparameters maximise the likelihood: ln ℓ_k
//! in [ln 0.02, ln 20] (the scaled box is 2 wide) and log₁₀ η in [−10, −1], each mapped from an
//! unbounded variable by a logistic function, by Nelder–Mead (argmin) from several starts spread
//! over the box (a low-discrepancy set), the best optimum kept.
//!
//! Prediction and its mean squared error (Sacks, Welch, Mitchell & Wynn, *Design and Analysis
//! of Computer Experiments*, Stat. Sci. 4, 1989; Rasmussen & Williams, *Gaussian Processes for
//! Machine Learning*, 2006, §2.7):
//!
//! ```text
//! ŷ(u) = f(u)ᵀβ + r(u)ᵀ w,      w = R⁻¹ (y − Fβ),   r(u)_i = r(u − u_i)
//! s²(u) = σ² [1 + η − r(u)ᵀ R⁻¹ r(u) + vᵀ (FᵀR⁻¹F)⁻¹ v],   v = f(u) − FᵀR⁻¹ r(u)
//! ```
//!
//! `s²` includes the trend's uncertainty (the last term) and the nugget: it is the error to
//! expect of a new observation at `u`, which a simulation there would be.
//!
//! For the searches that place simulations by these models: the normal distribution, the
//! expected improvement below a value and the probability of lying below one.
//!
//! No I/O. A model file holds the hyperparameters, the centres and the values fitted (and, for
//! a reader, β, w and σ²); the factorisation is rebuilt from them on reading.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::monomials as basis;

/// The correlation function of the process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Gaussian correlation, `exp(-r²/2)`.
    SquaredExponential,
    /// Matérn correlation with smoothness 5/2.
    Matern52,
}

impl Kernel {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::SquaredExponential => "squared exponential",
            Self::Matern52 => "Matérn 5/2",
        }
    }

    /// r at the scaled squared distance `s2 = Σ (d_k/ℓ_k)²`.
    fn corr(self, s2: f64) -> f64 {
        match self {
            Self::SquaredExponential => (-0.5 * s2).exp(),
            Self::Matern52 => {
                let s = (5.0 * s2).sqrt();
                (1.0 + s + s * s / 3.0) * (-s).exp()
            }
        }
    }

    /// `∂r/∂d_j · ℓ_j² / d_j`: the slope along `d_j` is this times `d_j / ℓ_j²` (finite at d = 0).
    fn slope_factor(self, s2: f64) -> f64 {
        match self {
            Self::SquaredExponential => -(-0.5 * s2).exp(),
            Self::Matern52 => {
                let s = (5.0 * s2).sqrt();
                -(5.0 / 3.0) * (1.0 + s) * (-s).exp()
            }
        }
    }
}

/// The trends by name, indexed by their total degree (the degrees a trend may have are the
/// indices).
pub const TREND_NAMES: [&str; 4] = ["constant", "linear", "quadratic", "cubic"];

/// The trend in words.
pub(crate) fn trend_name(degree: usize) -> &'static str {
    TREND_NAMES.get(degree).copied().unwrap_or("unknown")
}

/// The trends' degrees and names for a message: `0 (constant), 1 (linear), 2 (quadratic) or
/// 3 (cubic)`.
pub fn trend_degrees_in_words() -> String {
    let named: Vec<String> = TREND_NAMES
        .iter()
        .enumerate()
        .map(|(d, n)| format!("{d} ({n})"))
        .collect();
    match named.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => named.join(""),
    }
}

/// Bounds of the length scales in scaled units (the box is [-1, 1] per input).
const LENGTH_SCALE_RANGE: (f64, f64) = (0.02, 20.0);
/// Bounds of log₁₀ of the nugget η (relative to σ²).
const LOG10_NUGGET_RANGE: (f64, f64) = (-10.0, -1.0);
/// A trend's columns count as dependent where a QR diagonal entry is below this fraction of the
/// factor's largest entry.
const TREND_RANK_TOLERANCE: f64 = 1e-12;
/// Likelihood evaluations allowed to one Nelder–Mead run, per hyperparameter.
const EVALS_PER_PARAMETER: u64 = 120;

/// How the hyperparameters are estimated.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Maximum likelihood from this many starts spread over the bounds.
    Restarts(usize),
    /// Maximum likelihood by one local search from these hyperparameters (e.g. those of a fit
    /// to more data).
    From(Hyper),
    /// These hyperparameters, not re-estimated.
    Fixed(Hyper),
}

/// The hyperparameters: a length scale per input and the nugget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyper {
    /// The kriging correlation lengths, one per input (scaled inputs).
    pub length_scales: Vec<f64>,
    /// The kriging nugget (relative).
    pub nugget: f64,
}

/// What a model file stores of a kriging surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct KrigingFile {
    pub kernel: Kernel,
    pub trend_degree: usize,
    pub length_scales: Vec<f64>,
    pub nugget: f64,
    pub process_variance: f64,
    pub trend: Vec<f64>,
    pub centers: Vec<Vec<f64>>,
    /// The fitted values at the centres (scaled variables, transformed response).
    pub values: Vec<f64>,
    pub weights: Vec<f64>,
}

/// A fitted kriging model in scaled variables, with its factorisation.
#[derive(Debug, Clone)]
pub struct Kriging {
    /// The correlation function.
    pub kernel: Kernel,
    /// Degree of the polynomial trend.
    pub trend_degree: usize,
    /// The fitted hyperparameters.
    pub hyper: Hyper,
    terms: Vec<Vec<u32>>,
    centers: Vec<Vec<f64>>,
    values: Vec<f64>,
    /// Cholesky factor of R (lower).
    l: DMatrix<f64>,
    /// L⁻¹F.
    ft: DMatrix<f64>,
    /// Upper-triangular R_ of the QR factorisation of L⁻¹F: FᵀR⁻¹F = R_ᵀR_.
    rf: DMatrix<f64>,
    beta: DVector<f64>,
    weights: DVector<f64>,
    sigma2: f64,
    /// The restricted negative log-likelihood at the hyperparameters.
    pub neg_log_likelihood: f64,
}

impl PartialEq for Kriging {
    fn eq(&self, other: &Self) -> bool {
        KrigingFile::from(self.clone()) == KrigingFile::from(other.clone())
    }
}

impl From<Kriging> for KrigingFile {
    fn from(k: Kriging) -> Self {
        Self {
            kernel: k.kernel,
            trend_degree: k.trend_degree,
            length_scales: k.hyper.length_scales.clone(),
            nugget: k.hyper.nugget,
            process_variance: k.sigma2,
            trend: k.beta.iter().copied().collect(),
            centers: k.centers,
            values: k.values,
            weights: k.weights.iter().copied().collect(),
        }
    }
}

impl TryFrom<KrigingFile> for Kriging {
    type Error = String;
    fn try_from(f: KrigingFile) -> Result<Self, String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let dim = f.length_scales.len();
        if f.centers.iter().any(|c| c.len() != dim) || f.centers.len() != f.values.len() {
            return Err("kriging centres, values and length scales do not match".into());
        }
        if !(finite(&f.length_scales)
            && f.length_scales.iter().all(|&l| l > 0.0)
            && f.nugget.is_finite()
            && f.nugget >= 0.0
            && finite(&f.values)
            && f.centers.iter().all(|c| finite(c)))
        {
            return Err("kriging hyperparameters or data are not finite positive numbers".into());
        }
        if f.trend_degree >= TREND_NAMES.len() {
            return Err(format!(
                "the kriging trend's degree must be {}",
                trend_degrees_in_words()
            ));
        }
        let hyper = Hyper {
            length_scales: f.length_scales,
            nugget: f.nugget,
        };
        Kriging::build(f.kernel, f.trend_degree, hyper, f.centers, f.values)
    }
}

impl Serialize for Kriging {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        KrigingFile::from(self.clone()).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Kriging {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let f = KrigingFile::deserialize(d)?;
        Kriging::try_from(f).map_err(serde::de::Error::custom)
    }
}

/// Squared scaled distance `Σ ((a_k − b_k)/ℓ_k)²`.
fn scaled_dist2(a: &[f64], b: &[f64], ls: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(ls)
        .map(|((x, y), l)| ((x - y) / l).powi(2))
        .sum()
}

impl Kriging {
    /// Fit to `values` at `centers` (scaled variables). Errors: too few points for the trend,
    /// or no hyperparameters with a positive-definite correlation matrix.
    pub fn fit(
        kernel: Kernel,
        trend_degree: usize,
        centers: &[Vec<f64>],
        values: &[f64],
        start: &Start,
    ) -> Result<Self, String> {
        let dim = centers.first().map_or(0, Vec::len);
        let p = basis::n_terms(dim, trend_degree);
        if centers.len() <= p {
            return Err(format!(
                "{} points cannot fit a {} trend ({p} coefficients) and a process",
                centers.len(),
                trend_name(trend_degree)
            ));
        }
        if !trend_determined(&basis::exponents(dim, trend_degree), centers) {
            return Err(format!(
                "{} points do not determine a {} trend's {p} coefficients: an input takes \
                 fewer distinct values than the trend's degree plus one",
                centers.len(),
                trend_name(trend_degree)
            ));
        }
        let build =
            |h: Hyper| Self::build(kernel, trend_degree, h, centers.to_vec(), values.to_vec());
        let hyper = match start {
            Start::Fixed(h) => return build(h.clone()),
            Start::From(h) => local_search(kernel, trend_degree, centers, values, encode(h)).0,
            Start::Restarts(n) => {
                let m = dim + 1;
                (0..(*n).max(1))
                    .map(|r| local_search(kernel, trend_degree, centers, values, spread(r, *n, m)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(h, _)| h)
                    .expect("at least one start")
            }
        };
        build(hyper)
    }

    /// The factorisation and the GLS trend at given hyperparameters.
    fn build(
        kernel: Kernel,
        trend_degree: usize,
        hyper: Hyper,
        centers: Vec<Vec<f64>>,
        values: Vec<f64>,
    ) -> Result<Self, String> {
        let dim = centers.first().map_or(0, Vec::len);
        let terms = basis::exponents(dim, trend_degree);
        let f = Factor::new(kernel, &terms, &hyper, &centers, &values)
            .ok_or("the correlation matrix is not positive definite (repeated points?)")?;
        let weights =
            f.l.transpose()
                .solve_upper_triangular(&f.resid)
                .ok_or("singular factor")?;
        Ok(Self {
            kernel,
            trend_degree,
            hyper,
            terms,
            centers,
            values,
            neg_log_likelihood: f.nll,
            l: f.l,
            ft: f.ft,
            rf: f.rf,
            beta: f.beta,
            weights,
            sigma2: f.sigma2,
        })
    }

    fn corr_vector(&self, u: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.centers.len(),
            self.centers.iter().map(|c| {
                self.kernel
                    .corr(scaled_dist2(u, c, &self.hyper.length_scales))
            }),
        )
    }

    /// The prediction at `u`.
    pub fn mean(&self, u: &[f64]) -> f64 {
        let f = basis::poly_row(&self.terms, u);
        let trend: f64 = f.iter().zip(self.beta.iter()).map(|(a, b)| a * b).sum();
        trend + self.corr_vector(u).dot(&self.weights)
    }

    /// ∂ŷ/∂u_j at `u`.
    pub fn slope(&self, u: &[f64], j: usize) -> f64 {
        let f = basis::poly_row_deriv(&self.terms, u, j);
        let trend: f64 = f.iter().zip(self.beta.iter()).map(|(a, b)| a * b).sum();
        let ls = &self.hyper.length_scales;
        let radial: f64 = self
            .centers
            .iter()
            .zip(self.weights.iter())
            .map(|(c, w)| {
                let s2 = scaled_dist2(u, c, ls);
                w * self.kernel.slope_factor(s2) * (u[j] - c[j]) / (ls[j] * ls[j])
            })
            .sum();
        trend + radial
    }

    /// The prediction and its mean squared error at `u` (the module header's `s²`).
    pub fn mean_and_variance(&self, u: &[f64]) -> (f64, f64) {
        let r = self.corr_vector(u);
        let f = DVector::from_vec(basis::poly_row(&self.terms, u));
        let mean = f.dot(&self.beta) + r.dot(&self.weights);
        let rt = self
            .l
            .solve_lower_triangular(&r)
            .unwrap_or_else(|| DVector::zeros(r.len()));
        let v = &f - self.ft.tr_mul(&rt);
        let vt = self
            .rf
            .transpose()
            .solve_lower_triangular(&v)
            .unwrap_or_else(|| DVector::zeros(v.len()));
        let s2 = self.sigma2 * (1.0 + self.hyper.nugget - rt.norm_squared() + vt.norm_squared());
        (mean, s2.max(0.0))
    }

    /// The model's description, e.g. "kriging Matérn 5/2 + linear trend".
    pub fn describe(&self) -> String {
        describe(self.kernel, self.trend_degree)
    }
}

/// "kriging Matérn 5/2 + linear trend".
pub fn describe(kernel: Kernel, trend_degree: usize) -> String {
    format!(
        "kriging {} + {} trend",
        kernel.name(),
        trend_name(trend_degree)
    )
}

/// The complementary error function, erfc x (Numerical Recipes' `erfcc`, a Chebyshev fit with
/// fractional error below 1.2e-7 everywhere).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// The standard normal distribution function Φ(z).
pub(crate) fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// The standard normal density φ(z).
pub(crate) fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// The expected improvement below `best` of a prediction `mean` with standard error `sd`
/// (Jones, Schonlau & Welch, *J. Global Optim.* 13, 1998): `(best − μ) Φ(z) + σ φ(z)`,
/// `z = (best − μ)/σ`; `max(best − μ, 0)` when σ = 0.
pub fn expected_improvement(best: f64, mean: f64, sd: f64) -> f64 {
    let d = best - mean;
    if sd <= 0.0 || !sd.is_finite() {
        return d.max(0.0);
    }
    let z = d / sd;
    (d * normal_cdf(z) + sd * normal_pdf(z)).max(0.0)
}

/// The probability that a prediction `mean` with standard error `sd` lies at or below
/// `threshold`: `Φ((threshold − μ)/σ)` (0 or 1 when σ = 0).
pub fn probability_below(threshold: f64, mean: f64, sd: f64) -> f64 {
    if sd <= 0.0 || !sd.is_finite() {
        return if mean <= threshold { 1.0 } else { 0.0 };
    }
    normal_cdf((threshold - mean) / sd)
}

/// Whether the triangular factor of a QR factorisation has a diagonal entry below
/// [`TREND_RANK_TOLERANCE`] of its largest entry: its columns are dependent.
fn rank_deficient(r: &DMatrix<f64>) -> bool {
    let scale = r.amax().max(1e-300);
    (0..r.nrows().min(r.ncols())).any(|k| r[(k, k)].abs() <= TREND_RANK_TOLERANCE * scale)
}

/// Whether the points determine every coefficient of the trend with exponents `terms` (the
/// trend's matrix F has full column rank; e.g. a cubic in an input needs 4 distinct values of it).
fn trend_determined(terms: &[Vec<u32>], centers: &[Vec<f64>]) -> bool {
    !rank_deficient(&trend_matrix(terms, centers).qr().r())
}

/// The trend's matrix F: row i the monomials `terms` at `centers[i]`.
fn trend_matrix(terms: &[Vec<u32>], centers: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(centers.len(), terms.len(), |i, k| {
        basis::poly_row(&terms[k..=k], &centers[i])[0]
    })
}

/// The factorisation at one set of hyperparameters.
struct Factor {
    l: DMatrix<f64>,
    ft: DMatrix<f64>,
    rf: DMatrix<f64>,
    beta: DVector<f64>,
    /// L⁻¹(y − Fβ).
    resid: DVector<f64>,
    sigma2: f64,
    nll: f64,
}

impl Factor {
    fn new(
        kernel: Kernel,
        terms: &[Vec<u32>],
        hyper: &Hyper,
        centers: &[Vec<f64>],
        values: &[f64],
    ) -> Option<Self> {
        let n = centers.len();
        let ls = &hyper.length_scales;
        let mut r = DMatrix::zeros(n, n);
        for i in 0..n {
            r[(i, i)] = 1.0 + hyper.nugget;
            for j in 0..i {
                let c = kernel.corr(scaled_dist2(&centers[i], &centers[j], ls));
                r[(i, j)] = c;
                r[(j, i)] = c;
            }
        }
        let l = r.cholesky()?.l();
        let ft = l.solve_lower_triangular(&trend_matrix(terms, centers))?;
        let yt = l.solve_lower_triangular(&DVector::from_column_slice(values))?;
        let qr = ft.clone().qr();
        let rf = qr.r();
        if rank_deficient(&rf) {
            return None; // the trend is not identifiable from these points
        }
        let qty = qr.q().transpose() * &yt;
        let beta = rf.solve_upper_triangular(&qty)?;
        let resid = &yt - &ft * &beta;
        let sigma2 = resid.norm_squared() / (n - rf.nrows()) as f64;
        let log_det: f64 = (0..n).map(|i| l[(i, i)].ln()).sum();
        // A response reproduced exactly by the trend has σ² = 0: the floor keeps the likelihood
        // finite (it then prefers the largest length scales, which is right).
        // Restricted likelihood (of the error contrasts, free of β): the plain one's
        // `½ n ln σ²` underrates the variance a fitted trend leaves, and on the paper's Figs. 5–7
        // grid chose shorter length scales that predicted points between the grid's worse
        // (tests/fit.rs).
        let dof = (n - rf.nrows()) as f64;
        let log_det_f: f64 = (0..rf.nrows()).map(|k| rf[(k, k)].abs().ln()).sum();
        let nll = 0.5 * dof * (resid.norm_squared() / dof).max(1e-300).ln() + log_det + log_det_f;
        nll.is_finite().then_some(Self {
            l,
            ft,
            rf,
            beta,
            resid,
            sigma2,
            nll,
        })
    }
}

/// Logistic map of an unbounded variable onto `[lo, hi]`.
fn bounded(p: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) / (1.0 + (-p).exp())
}

/// The inverse of [`bounded`], clamped just inside the bounds.
fn unbounded(x: f64, (lo, hi): (f64, f64)) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
    (t / (1.0 - t)).ln()
}

fn log_range((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo.ln(), hi.ln())
}

/// Hyperparameters from the search variables: ln ℓ_k, then log₁₀ η.
fn decode(p: &[f64]) -> Hyper {
    let m = p.len();
    Hyper {
        length_scales: p[..m - 1]
            .iter()
            .map(|&q| bounded(q, log_range(LENGTH_SCALE_RANGE)).exp())
            .collect(),
        nugget: 10f64.powf(bounded(p[m - 1], LOG10_NUGGET_RANGE)),
    }
}

fn encode(h: &Hyper) -> Vec<f64> {
    let mut p: Vec<f64> = h
        .length_scales
        .iter()
        .map(|&l| unbounded(l.ln(), log_range(LENGTH_SCALE_RANGE)))
        .collect();
    p.push(unbounded(h.nugget.max(1e-300).log10(), LOG10_NUGGET_RANGE));
    p
}

/// Start `r` of `n` in the `m` search variables: a rank-1 lattice (golden-ratio multiples per
/// coordinate) over the middle of the logistic range, so that the starts cover short, medium
/// and long length scales and small and large nuggets.
fn spread(r: usize, n: usize, m: usize) -> Vec<f64> {
    const ALPHA: [f64; 4] = [
        0.618_033_988_75,
        0.754_877_666_25,
        0.569_840_290_99,
        0.671_043_606_00,
    ];
    (0..m)
        .map(|k| {
            let t = ((r as f64 + 0.5) / n as f64 + k as f64 * ALPHA[k % ALPHA.len()]).fract();
            // t in (0, 1) → the logistic variable between −2.5 and 2.5 (8 % to 92 % of the range).
            -2.5 + 5.0 * t
        })
        .collect()
}

/// The negative log-likelihood in the search variables (+∞ where R is not positive definite).
struct Likelihood<'a> {
    kernel: Kernel,
    terms: Vec<Vec<u32>>,
    centers: &'a [Vec<f64>],
    values: &'a [f64],
}

impl argmin::core::CostFunction for Likelihood<'_> {
    type Param = DVector<f64>;
    type Output = f64;
    fn cost(&self, p: &DVector<f64>) -> Result<f64, argmin::core::Error> {
        let h = decode(p.as_slice());
        Ok(
            Factor::new(self.kernel, &self.terms, &h, self.centers, self.values)
                .map_or(f64::MAX, |f| f.nll),
        )
    }
}

/// One Nelder–Mead run from `p0`; the best hyperparameters seen and their likelihood.
fn local_search(
    kernel: Kernel,
    trend_degree: usize,
    centers: &[Vec<f64>],
    values: &[f64],
    p0: Vec<f64>,
) -> (Hyper, f64) {
    use argmin::core::{CostFunction, Executor};
    use argmin::solver::neldermead::NelderMead;
    let dim = centers.first().map_or(0, Vec::len);
    let cost = Likelihood {
        kernel,
        terms: basis::exponents(dim, trend_degree),
        centers,
        values,
    };
    let m = p0.len();
    let x0 = DVector::from_vec(p0);
    let mut simplex = vec![x0.clone()];
    for k in 0..m {
        let mut v = x0.clone();
        v[k] += 0.8;
        simplex.push(v);
    }
    let c0 = cost.cost(&x0).unwrap_or(f64::MAX);
    let solver = match NelderMead::new(simplex).with_sd_tolerance(1e-7) {
        Ok(s) => s,
        Err(_) => return (decode(x0.as_slice()), c0),
    };
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(EVALS_PER_PARAMETER * m as u64))
        .run();
    match res {
        Ok(r) => {
            let st = r.state();
            match (&st.best_param, st.best_cost) {
                (Some(p), c) if c < c0 => (decode(p.as_slice()), c),
                _ => (decode(x0.as_slice()), c0),
            }
        }
        Err(_) => (decode(x0.as_slice()), c0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(m: usize) -> Vec<Vec<f64>> {
        let a = |k: usize| -1.0 + 2.0 * k as f64 / (m - 1) as f64;
        (0..m * m).map(|i| vec![a(i / m), a(i % m)]).collect()
    }

    #[test]
    fn interpolates_a_smooth_function_and_knows_where_it_is_unsure() {
        let f = |u: &[f64]| (1.3 * u[0]).sin() + 0.5 * u[1] * u[1] + 0.2 * u[0] * u[1];
        let x = grid(6);
        let y: Vec<f64> = x.iter().map(|u| f(u)).collect();
        for kernel in [Kernel::SquaredExponential, Kernel::Matern52] {
            let k = Kriging::fit(kernel, 1, &x, &y, &Start::Restarts(4)).unwrap();
            // At the data the model reproduces it; between grid points it is close and sure of
            // it; beyond the box it grows, and far outside it reverts to the trend's error.
            let (m0, _) = k.mean_and_variance(&x[7]);
            assert!((m0 - y[7]).abs() < 1e-4, "{kernel:?}: {m0} vs {}", y[7]);
            let q = [0.1, -0.3];
            let (m, v) = k.mean_and_variance(&q);
            assert!((m - f(&q)).abs() < 2e-3, "{kernel:?}: {m} vs {}", f(&q));
            assert!((m - f(&q)).abs() < 4.0 * v.sqrt() + 1e-4, "{kernel:?}");
            let (_, v_edge) = k.mean_and_variance(&[1.5, 1.5]);
            let (_, v_far) = k.mean_and_variance(&[4.0, 4.0]);
            assert!(
                v < v_edge && v_edge < v_far,
                "{kernel:?}: {v} {v_edge} {v_far}"
            );
        }
    }

    #[test]
    fn normal_distribution_and_expected_improvement_by_hand() {
        // Φ(0) = 1/2, Φ(1.959964) = 0.975, Φ(−1) = 0.158655 (tables).
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 1e-6);
        assert!((normal_cdf(-1.0) - 0.158_655_25).abs() < 1e-6);
        // At the best value, EI = σ φ(0) = σ/√(2π).
        assert!(
            (expected_improvement(1.0, 1.0, 0.2) - 0.2 / (2.0 * std::f64::consts::PI).sqrt()).abs()
                < 1e-9
        );
        // Far above the best it vanishes; far below it is the gap.
        assert!(expected_improvement(0.0, 10.0, 1.0) < 1e-20);
        assert!((expected_improvement(10.0, 0.0, 1.0) - 10.0).abs() < 1e-9);
        assert_eq!(expected_improvement(1.0, 0.5, 0.0), 0.5);
        assert!((probability_below(0.0, -1.0, 1.0) - 0.841_344_75).abs() < 1e-6);
        assert_eq!(probability_below(0.0, 1.0, 0.0), 0.0);
    }

    #[test]
    fn slope_matches_a_finite_difference() {
        let f = |u: &[f64]| (u[0] - 0.2).powi(3) + u[1].cos();
        let x = grid(5);
        let y: Vec<f64> = x.iter().map(|u| f(u)).collect();
        for kernel in [Kernel::SquaredExponential, Kernel::Matern52] {
            let k = Kriging::fit(kernel, 2, &x, &y, &Start::Restarts(3)).unwrap();
            let u = [0.37, -0.61];
            for j in 0..2 {
                let h = 1e-6;
                let (mut a, mut b) = (u, u);
                a[j] += h;
                b[j] -= h;
                let fd = (k.mean(&a) - k.mean(&b)) / (2.0 * h);
                assert!((k.slope(&u, j) - fd).abs() < 1e-6 * fd.abs().max(1.0));
            }
        }
    }

    #[test]
    fn a_trend_only_response_is_reproduced_by_the_trend() {
        // y of total degree d: the trend of degree d fits it exactly, the process has nothing left.
        let x = grid(4);
        fn quadratic(u: &[f64]) -> f64 {
            1.0 + u[0] - 2.0 * u[1] + 0.5 * u[0] * u[1]
        }
        fn cubic(u: &[f64]) -> f64 {
            quadratic(u) + 0.3 * u[0].powi(3) - 0.7 * u[0] * u[1] * u[1]
        }
        for (degree, f) in [(2, quadratic as fn(&[f64]) -> f64), (3, cubic)] {
            let y: Vec<f64> = x.iter().map(|u| f(u)).collect();
            let k = Kriging::fit(Kernel::Matern52, degree, &x, &y, &Start::Restarts(2)).unwrap();
            let q = [0.77, 0.13];
            assert!((k.mean(&q) - f(&q)).abs() < 1e-9, "degree {degree}");
        }
    }

    #[test]
    fn file_round_trip_rebuilds_the_same_model() {
        let x = grid(4);
        let y: Vec<f64> = x.iter().map(|u| u[0].exp() * (1.0 + u[1])).collect();
        let k = Kriging::fit(Kernel::SquaredExponential, 1, &x, &y, &Start::Restarts(2)).unwrap();
        let text = serde_json::to_string(&k).unwrap();
        let back: Kriging = serde_json::from_str(&text).unwrap();
        let q = [0.3, 0.4];
        assert_eq!(k.mean_and_variance(&q), back.mean_and_variance(&q));
        assert_eq!(k, back);
    }

    #[test]
    fn a_trend_the_points_do_not_determine_is_an_error_that_says_so() {
        // 3 × 5 points: enough for the cubic's 10 coefficients in number, but u₀ takes 3 values,
        // which determine no u₀³. The quadratic fits.
        let x: Vec<Vec<f64>> = (0..15)
            .map(|i| vec![-1.0 + (i / 5) as f64, -1.0 + 0.5 * (i % 5) as f64])
            .collect();
        let y: Vec<f64> = x.iter().map(|u| u[0] + u[1] * u[1]).collect();
        let e = Kriging::fit(Kernel::Matern52, 3, &x, &y, &Start::Restarts(1)).unwrap_err();
        assert!(e.contains("do not determine a cubic trend"), "{e}");
        assert!(Kriging::fit(Kernel::Matern52, 2, &x, &y, &Start::Restarts(1)).is_ok());
    }

    #[test]
    fn the_trends_in_words_name_each_degree() {
        assert_eq!(
            trend_degrees_in_words(),
            "0 (constant), 1 (linear), 2 (quadratic) or 3 (cubic)"
        );
        assert_eq!(trend_name(2), "quadratic");
    }

    #[test]
    fn too_few_points_for_the_trend_is_an_error() {
        let x = grid(2); // 4 points, the quadratic trend in 2 inputs has 6 coefficients
        let y = vec![1.0, 2.0, 3.0, 4.0];
        assert!(Kriging::fit(Kernel::Matern52, 2, &x, &y, &Start::Restarts(1)).is_err());
    }
}
