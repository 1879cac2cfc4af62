//! Three-layer sigmoid network of Lewis, Yesildirek & Liu (1996),
//! eqs (2.20)–(2.25), with the e-modification tuning laws.
//!
//! Call [`Mlp::forward`] with the current input, then [`Mlp::update`] with
//! the filtered tracking error; the update reuses the activations cached by
//! that forward pass.

use nalgebra::Vector2;

use super::rng::SplitMix64;
use super::{NetError, check_size};
use crate::rule::Rule;

/// Capacity for the number of inputs N1 (the bias input is extra).
pub const MLP_MAX_INPUTS: usize = 16;
/// Capacity for the number of hidden sigmoids N2 (the hidden bias is extra).
pub const MLP_MAX_HIDDEN: usize = 32;

/// Rows of V̂: bias + inputs.
const V_ROWS: usize = MLP_MAX_INPUTS + 1;
/// Rows of Ŵ: hidden bias + hidden units.
const W_ROWS: usize = MLP_MAX_HIDDEN + 1;

/// Size and tuning gains of an [`Mlp`]. Gains are per second (the update
/// is integrated over `dt_s`); all must be finite and non-negative.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MlpConfig {
    /// Number of hidden sigmoid units N2, 1..=[`MLP_MAX_HIDDEN`].
    pub hidden: usize,
    /// Output-layer gain, H1 = gain_w·I in (2.24).
    pub gain_w: f64,
    /// Hidden-layer gain, H2 = gain_v·I in (2.25).
    pub gain_v: f64,
    /// e-modification gain α in (2.24)–(2.25); 0 disables it.
    pub e_mod: f64,
    /// V̂(0) entries are drawn uniformly from ±init_v_scale.
    pub init_v_scale: f64,
    /// Seed of the [`SplitMix64`] that draws V̂(0).
    pub seed: u64,
}

/// Three-layer network f̂(x) = Ŵᵀ σ(V̂ᵀ x̄), x̄ = [1, xᵀ]ᵀ   (2.20)–(2.22).
///
/// V̂ is (N1+1)×N2, Ŵ is (N2+1)×2, σ(z) = [1, σ(z_1) … σ(z_N2)]ᵀ with the
/// logistic σ(z) = 1/(1+e^(−z)). Ŵ(0) = 0, so the initial output is zero.
#[derive(Debug, Clone)]
pub struct Mlp {
    n_in: usize,
    cfg: MlpConfig,
    /// V̂: `v[i][j]` weighs x̄_i into hidden unit j.
    v: [[f64; MLP_MAX_HIDDEN]; V_ROWS],
    /// Ŵ: `w[l][k]` weighs σ_l into output k.
    w: [[f64; 2]; W_ROWS],
    // Cache of the last forward pass.
    xbar: [f64; V_ROWS],
    /// z = V̂ᵀ x̄.
    z: [f64; MLP_MAX_HIDDEN],
    /// Augmented σ(z), `sigma[0] = 1`.
    sigma: [f64; W_ROWS],
    /// Diagonal part of σ̂′: σ_j(1 − σ_j).
    dsigma: [f64; MLP_MAX_HIDDEN],
}

/// Logistic function, written so that neither branch can overflow.
fn logistic(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

impl Mlp {
    /// Network with `n_inputs` inputs (N1, 1..=[`MLP_MAX_INPUTS`]).
    ///
    /// Errors name the offending field: `n_inputs`, `hidden`, `gain_w`,
    /// `gain_v`, `e_mod` or `init_v_scale`.
    pub fn new(n_inputs: usize, cfg: &MlpConfig) -> Result<Self, NetError> {
        check_size("n_inputs", n_inputs, 1, MLP_MAX_INPUTS)?;
        check_size("hidden", cfg.hidden, 1, MLP_MAX_HIDDEN)?;
        Rule::NonNegative.check("gain_w", cfg.gain_w)?;
        Rule::NonNegative.check("gain_v", cfg.gain_v)?;
        Rule::NonNegative.check("e_mod", cfg.e_mod)?;
        Rule::NonNegative.check("init_v_scale", cfg.init_v_scale)?;
        Ok(Self::initial(n_inputs, *cfg))
    }

    /// Fresh network from an already validated configuration.
    fn initial(n_in: usize, cfg: MlpConfig) -> Self {
        let mut v = [[0.0; MLP_MAX_HIDDEN]; V_ROWS];
        let mut rng = SplitMix64::new(cfg.seed);
        let s = cfg.init_v_scale;
        // Row-major draw over the active block only, so V̂(0) does not
        // depend on the capacities.
        for row in v.iter_mut().take(n_in + 1) {
            for vij in row.iter_mut().take(cfg.hidden) {
                *vij = rng.uniform(-s, s);
            }
        }
        Self {
            n_in,
            cfg,
            v,
            w: [[0.0; 2]; W_ROWS],
            xbar: [0.0; V_ROWS],
            z: [0.0; MLP_MAX_HIDDEN],
            sigma: [0.0; W_ROWS],
            dsigma: [0.0; MLP_MAX_HIDDEN],
        }
    }

    /// Number of inputs N1.
    pub fn n_inputs(&self) -> usize {
        self.n_in
    }

    /// Configuration the network was built with.
    pub fn config(&self) -> &MlpConfig {
        &self.cfg
    }

    /// Output f̂ = Ŵᵀ σ(V̂ᵀ x̄) for input `x` (length N1; the bias is
    /// prepended internally)   (2.20).
    ///
    /// Caches x̄, z = V̂ᵀx̄, σ̂ and σ̂′ for the next [`update`](Self::update).
    ///
    /// # Panics
    /// If `x.len() != N1`.
    pub fn forward(&mut self, x: &[f64]) -> Vector2<f64> {
        assert_eq!(x.len(), self.n_in, "Mlp::forward: wrong input length");
        let (n_in, n_hid) = (self.n_in, self.cfg.hidden);
        self.xbar[0] = 1.0;
        self.xbar[1..=n_in].copy_from_slice(x);
        self.sigma[0] = 1.0;
        for j in 0..n_hid {
            let z: f64 = (0..=n_in).map(|i| self.v[i][j] * self.xbar[i]).sum();
            let s = logistic(z);
            self.z[j] = z;
            self.sigma[j + 1] = s;
            self.dsigma[j] = s * (1.0 - s);
        }
        let mut f = Vector2::zeros();
        for (wl, &sl) in self.w.iter().zip(&self.sigma).take(n_hid + 1) {
            f[0] += wl[0] * sl;
            f[1] += wl[1] * sl;
        }
        f
    }

    /// One explicit-Euler step of length `dt_s` (seconds) of the tuning laws
    ///
    /// Ŵ̇ = H1 (σ̂ φᵀ − σ̂′ V̂ᵀ x̄ φᵀ) − α ‖φ‖ H1 Ŵ   (2.24)
    /// V̂̇ = H2 x̄ (σ̂′ᵀ Ŵ φ)ᵀ − α ‖φ‖ H2 V̂           (2.25)
    ///
    /// `err` is the filtered tracking error φ for which the closed loop reads
    /// φ̇ = −Kφ + f − f̂. Uses the cache of the last [`forward`](Self::forward)
    /// and the weights before this step on both right-hand sides.
    pub fn update(&mut self, err: Vector2<f64>, dt_s: f64) {
        let n_hid = self.cfg.hidden;
        let leak = self.cfg.e_mod * err.norm();

        // σ̂′ᵀ Ŵ φ with the pre-update Ŵ; the zero bias row of σ̂′ drops out.
        let mut back = [0.0; MLP_MAX_HIDDEN];
        for (j, b) in back.iter_mut().enumerate().take(n_hid) {
            let wj = &self.w[j + 1];
            *b = self.dsigma[j] * (wj[0] * err[0] + wj[1] * err[1]);
        }

        let kw = self.cfg.gain_w * dt_s;
        for l in 0..=n_hid {
            // Row l of σ̂ − σ̂′ V̂ᵀ x̄ (σ̂′ V̂ᵀ x̄ = σ̂′ z, zero in the bias row).
            let feature = if l == 0 {
                1.0
            } else {
                self.sigma[l] - self.dsigma[l - 1] * self.z[l - 1]
            };
            for k in 0..2 {
                self.w[l][k] += kw * (feature * err[k] - leak * self.w[l][k]);
            }
        }

        let kv = self.cfg.gain_v * dt_s;
        for (row, &xi) in self.v.iter_mut().zip(&self.xbar).take(self.n_in + 1) {
            for (vij, &bj) in row.iter_mut().zip(&back).take(n_hid) {
                *vij += kv * (xi * bj - leak * *vij);
            }
        }
    }

    /// Frobenius norm of Z = diag(Ŵ, V̂), i.e. √(‖Ŵ‖²_F + ‖V̂‖²_F) — the
    /// quantity bounded by the e-modification analysis.
    pub fn weight_norm(&self) -> f64 {
        let n_hid = self.cfg.hidden;
        let w2: f64 = self.w[..=n_hid].iter().flatten().map(|a| a * a).sum();
        let v2: f64 = self.v[..=self.n_in]
            .iter()
            .flat_map(|row| &row[..n_hid])
            .map(|a| a * a)
            .sum();
        (w2 + v2).sqrt()
    }

    /// Back to V̂(0) (same seed) and Ŵ(0) = 0; clears the cache.
    pub fn reset(&mut self) {
        *self = Self::initial(self.n_in, self.cfg);
    }

    /// Visits the adaptive state (the active parts of V̂ and Ŵ) in a fixed order, for saving
    /// and restoring it; the forward-pass cache is not state.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        for row in &mut self.v[..=self.n_in] {
            row[..self.cfg.hidden].iter_mut().for_each(&mut *f);
        }
        for row in &mut self.w[..=self.cfg.hidden] {
            row.iter_mut().for_each(&mut *f);
        }
    }

    /// Active rows of Ŵ, (N2+1)×2; row 0 is the hidden bias.
    pub fn output_weights(&self) -> &[[f64; 2]] {
        &self.w[..=self.cfg.hidden]
    }

    /// Active rows of V̂, N1+1 rows (row 0 is the input bias); only the first
    /// N2 columns of each row are active (the rest stay zero).
    pub fn hidden_weights(&self) -> &[[f64; MLP_MAX_HIDDEN]] {
        &self.v[..=self.n_in]
    }

    /// Cached augmented hidden output σ̂ = [1, σ(z_1) … σ(z_N2)] (length N2+1).
    pub fn hidden_activations(&self) -> &[f64] {
        &self.sigma[..=self.cfg.hidden]
    }

    /// Cached hidden pre-activations z = V̂ᵀ x̄ (length N2).
    pub fn hidden_preactivations(&self) -> &[f64] {
        &self.z[..self.cfg.hidden]
    }

    /// Cached diagonal of σ̂′, σ_j(1 − σ_j) (length N2). The full
    /// (N2+1)×N2 σ̂′ of (2.24)–(2.25) is a zero row on top of diag(this).
    pub fn sigma_jacobian_diag(&self) -> &[f64] {
        &self.dsigma[..self.cfg.hidden]
    }

    /// ∂f̂/∂x at the last forward input: row m holds [∂f̂_1/∂x_m, ∂f̂_2/∂x_m]
    /// for m < N1 (rows beyond N1 are zero). Uses the cached σ̂′ with the
    /// current weights, so call it between `forward` and `update`.
    pub fn input_jacobian(&self) -> [[f64; 2]; MLP_MAX_INPUTS] {
        let n_hid = self.cfg.hidden;
        let mut jac = [[0.0; 2]; MLP_MAX_INPUTS];
        for (m, row) in jac.iter_mut().enumerate().take(self.n_in) {
            for j in 0..n_hid {
                // ∂f̂_k/∂x_m = Σ_j Ŵ_{j+1,k} σ′_j V̂_{m+1,j}
                let a = self.dsigma[j] * self.v[m + 1][j];
                row[0] += self.w[j + 1][0] * a;
                row[1] += self.w[j + 1][1] * a;
            }
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> MlpConfig {
        MlpConfig {
            hidden: 6,
            gain_w: 2.0,
            gain_v: 1.5,
            e_mod: 0.3,
            init_v_scale: 1.5,
            seed: 11,
        }
    }

    /// Relative error with a small floor so tiny entries compare absolutely.
    fn rel_err(a: f64, b: f64) -> f64 {
        (a - b).abs() / a.abs().max(b.abs()).max(1e-3)
    }

    /// Net with random non-zero Ŵ so every path carries signal.
    fn random_net(n_in: usize) -> Mlp {
        let mut net = Mlp::new(n_in, &cfg()).unwrap();
        let mut rng = SplitMix64::new(99);
        for row in net.w.iter_mut().take(net.cfg.hidden + 1) {
            for a in row.iter_mut() {
                *a = rng.uniform(-1.0, 1.0);
            }
        }
        net
    }

    #[test]
    fn sigma_prime_matches_finite_differences() {
        let mut net = random_net(3);
        let x = [0.3, -0.7, 1.1];
        net.forward(&x);
        let analytic = net.sigma_jacobian_diag().to_vec();
        let h = 1e-5;
        for (j, &dj) in analytic.iter().enumerate() {
            // x̄_0 = 1, so nudging the bias weight shifts z_j by exactly ±h.
            let v0 = net.v[0][j];
            net.v[0][j] = v0 + h;
            net.forward(&x);
            let plus = net.hidden_activations().to_vec();
            net.v[0][j] = v0 - h;
            net.forward(&x);
            let minus = net.hidden_activations().to_vec();
            net.v[0][j] = v0;
            // Row 0 of σ̂′ (the hidden bias) must be zero.
            assert_eq!(plus[0], minus[0]);
            let fd = (plus[j + 1] - minus[j + 1]) / (2.0 * h);
            assert!(rel_err(fd, dj) < 1e-6, "unit {j}: fd {fd} vs {dj}");
            // Off-diagonal entries are zero.
            for l in (1..plus.len()).filter(|&l| l != j + 1) {
                assert_eq!(plus[l], minus[l]);
            }
        }
    }

    #[test]
    fn input_jacobian_matches_finite_differences() {
        let mut net = random_net(4);
        let x = [0.2, -0.4, 0.9, -1.3];
        net.forward(&x);
        let jac = net.input_jacobian();
        let h = 1e-5;
        for m in 0..4 {
            let mut xp = x;
            let mut xm = x;
            xp[m] += h;
            xm[m] -= h;
            let fd = (net.forward(&xp) - net.forward(&xm)) / (2.0 * h);
            for k in 0..2 {
                assert!(
                    rel_err(fd[k], jac[m][k]) < 1e-6,
                    "∂f{k}/∂x{m}: fd {} vs {}",
                    fd[k],
                    jac[m][k]
                );
            }
        }
        assert!(jac[4..].iter().all(|r| *r == [0.0, 0.0]));
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // index notation mirrors V̂_ij
    fn v_update_is_gradient_descent_on_squared_error() {
        // With α = 0, (2.25) with φ = g − f̂ is −H2 ∂(½‖g − f̂‖²)/∂V̂.
        let c = MlpConfig {
            e_mod: 0.0,
            ..cfg()
        };
        let mut net = Mlp::new(3, &c).unwrap();
        net.w = random_net(3).w;
        let x = [0.5, 0.1, -0.8];
        let g = Vector2::new(0.7, -0.2);
        let loss = |n: &mut Mlp| 0.5 * (g - n.forward(&x)).norm_squared();
        let h = 1e-6;
        let mut grad = [[0.0; MLP_MAX_HIDDEN]; V_ROWS];
        for i in 0..4 {
            for j in 0..c.hidden {
                let v0 = net.v[i][j];
                net.v[i][j] = v0 + h;
                let lp = loss(&mut net);
                net.v[i][j] = v0 - h;
                let lm = loss(&mut net);
                net.v[i][j] = v0;
                grad[i][j] = (lp - lm) / (2.0 * h);
            }
        }
        let v_before = net.v;
        let phi = g - net.forward(&x);
        let dt = 1e-3;
        net.update(phi, dt);
        for i in 0..4 {
            for j in 0..c.hidden {
                let step = (net.v[i][j] - v_before[i][j]) / (c.gain_v * dt);
                assert!(
                    rel_err(step, -grad[i][j]) < 1e-5,
                    "V[{i}][{j}]: {step} vs {}",
                    -grad[i][j]
                );
            }
        }
    }

    #[test]
    fn update_matches_closed_form_with_e_mod() {
        let mut net = random_net(2);
        let c = net.cfg;
        let x = [0.4, -0.9];
        net.forward(&x);
        let (w0, v0) = (net.w, net.v);
        let phi = Vector2::new(0.3, -0.5);
        let dt = 0.01;
        net.update(phi, dt);
        let nphi = phi.norm();
        let xbar = [1.0, x[0], x[1]];
        for j in 0..c.hidden {
            // Independent recomputation from the pre-update weights.
            let z: f64 = (0..3).map(|i| v0[i][j] * xbar[i]).sum();
            let s = 1.0 / (1.0 + (-z).exp());
            let ds = s * (1.0 - s);
            for k in 0..2 {
                let wdot = c.gain_w * ((s - ds * z) * phi[k] - c.e_mod * nphi * w0[j + 1][k]);
                let got = (net.w[j + 1][k] - w0[j + 1][k]) / dt;
                assert!(rel_err(got, wdot) < 1e-9, "W[{}][{k}]", j + 1);
            }
            let back = ds * (w0[j + 1][0] * phi[0] + w0[j + 1][1] * phi[1]);
            for i in 0..3 {
                let vdot = c.gain_v * (xbar[i] * back - c.e_mod * nphi * v0[i][j]);
                let got = (net.v[i][j] - v0[i][j]) / dt;
                assert!(rel_err(got, vdot) < 1e-9, "V[{i}][{j}]");
            }
        }
        for k in 0..2 {
            let wdot = c.gain_w * (phi[k] - c.e_mod * nphi * w0[0][k]);
            assert!(rel_err((net.w[0][k] - w0[0][k]) / dt, wdot) < 1e-9);
        }
    }

    #[test]
    fn zero_error_changes_nothing() {
        let mut net = random_net(3);
        net.forward(&[0.1, 0.2, 0.3]);
        let (w, v) = (net.w, net.v);
        net.update(Vector2::zeros(), 0.01);
        assert_eq!(net.w, w);
        assert_eq!(net.v, v);
    }

    fn target(x: &[f64]) -> Vector2<f64> {
        Vector2::new(
            (1.5 * x[0]).sin() + 0.5 * x[0] * x[1],
            (2.0 * x[1]).tanh() - 0.3 * x[0],
        )
    }

    fn mse(net: &mut Mlp, xs: &[[f64; 2]]) -> f64 {
        let s: f64 = xs
            .iter()
            .map(|x| (target(x) - net.forward(x)).norm_squared())
            .sum();
        s / (2 * xs.len()) as f64
    }

    #[test]
    fn learns_a_smooth_target_online() {
        let c = MlpConfig {
            hidden: 10,
            gain_w: 10.0,
            gain_v: 10.0,
            e_mod: 0.001,
            init_v_scale: 2.0,
            seed: 3,
        };
        let dt = 0.01;
        let mut net = Mlp::new(2, &c).unwrap();
        let mut rng = SplitMix64::new(1234);
        let mut draw = || [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let test_set: Vec<[f64; 2]> = (0..500).map(|_| draw()).collect();
        let before = mse(&mut net, &test_set);
        for _ in 0..5000 {
            let x = draw();
            let f = net.forward(&x);
            net.update(target(&x) - f, dt);
        }
        let after = mse(&mut net, &test_set);
        eprintln!(
            "MLP MSE {before:.4e} -> {after:.4e} (×{:.1})",
            before / after
        );
        assert!(after * 10.0 < before, "MSE {before} -> {after}");
    }

    #[test]
    fn deterministic_and_seeded() {
        let run = |seed| {
            let mut net = Mlp::new(3, &MlpConfig { seed, ..cfg() }).unwrap();
            let mut rng = SplitMix64::new(5);
            let mut out = Vec::new();
            for _ in 0..200 {
                let x = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.5];
                let f = net.forward(&x);
                net.update(Vector2::new(x[0] - f[0], x[1] * x[2] - f[1]), 0.01);
                out.extend([f[0].to_bits(), f[1].to_bits()]);
            }
            out.extend(net.w.iter().flatten().map(|a| a.to_bits()));
            out.extend(net.v.iter().flatten().map(|a| a.to_bits()));
            out
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }

    #[test]
    fn reset_and_weight_norm() {
        let mut net = Mlp::new(2, &cfg()).unwrap();
        let fresh_v = net.v;
        // Ŵ(0) = 0, so the norm is ‖V̂(0)‖_F over the active block.
        let v2: f64 = fresh_v[..3]
            .iter()
            .flat_map(|r| &r[..6])
            .map(|a| a * a)
            .sum();
        assert!((net.weight_norm() - v2.sqrt()).abs() < 1e-12);
        assert!(
            fresh_v[..3]
                .iter()
                .all(|r| r[6..].iter().all(|&a| a == 0.0))
        );
        for _ in 0..10 {
            net.forward(&[0.5, -0.5]);
            net.update(Vector2::new(1.0, 2.0), 0.05);
        }
        assert!(net.w.iter().any(|r| r[0] != 0.0));
        let w2: f64 = net.w.iter().flatten().map(|a| a * a).sum();
        let v2: f64 = net.v.iter().flatten().map(|a| a * a).sum();
        assert!((net.weight_norm() - (w2 + v2).sqrt()).abs() < 1e-12);
        net.reset();
        assert_eq!(net.v, fresh_v);
        assert_eq!(net.w, [[0.0; 2]; W_ROWS]);
        assert_eq!(net.forward(&[0.5, -0.5]), Vector2::zeros());
    }

    #[test]
    fn config_validation_names_field() {
        let field = |n, c: MlpConfig| Mlp::new(n, &c).unwrap_err().field().to_owned();
        assert_eq!(field(0, cfg()), "n_inputs");
        assert_eq!(field(MLP_MAX_INPUTS + 1, cfg()), "n_inputs");
        assert_eq!(field(2, MlpConfig { hidden: 0, ..cfg() }), "hidden");
        assert_eq!(
            field(
                2,
                MlpConfig {
                    hidden: 33,
                    ..cfg()
                }
            ),
            "hidden"
        );
        assert_eq!(
            field(
                2,
                MlpConfig {
                    gain_w: -1.0,
                    ..cfg()
                }
            ),
            "gain_w"
        );
        assert_eq!(
            field(
                2,
                MlpConfig {
                    gain_v: f64::NAN,
                    ..cfg()
                }
            ),
            "gain_v"
        );
        assert_eq!(
            field(
                2,
                MlpConfig {
                    e_mod: f64::INFINITY,
                    ..cfg()
                }
            ),
            "e_mod"
        );
        let c = MlpConfig {
            init_v_scale: -0.1,
            ..cfg()
        };
        assert_eq!(field(2, c), "init_v_scale");
        assert!(
            Mlp::new(
                MLP_MAX_INPUTS,
                &MlpConfig {
                    hidden: 32,
                    ..cfg()
                }
            )
            .is_ok()
        );
    }

    #[test]
    #[should_panic(expected = "wrong input length")]
    fn wrong_input_length_panics() {
        Mlp::new(3, &cfg()).unwrap().forward(&[1.0, 2.0]);
    }
}
