//! Gaussian radial-basis-function network, eq (4.4), with the
//! e-modification tuning law used with (4.16).
//!
//! Call [`Rbf::forward`] with the current input, then [`Rbf::update`] with
//! the error s; the update reuses the activations cached by that forward.

use nalgebra::Vector2;

use super::{NetError, check_spans, grid_centre, grid_node_count};
use crate::rule::Rule;

/// Capacity for the number of Gaussian nodes (the optional bias node is extra).
pub const RBF_MAX_NODES: usize = 81;

/// Rows of Ŵ: optional bias + Gaussian nodes.
const W_ROWS: usize = RBF_MAX_NODES + 1;

/// Grid size and tuning gains of an [`Rbf`]. Gains are per second (the
/// update is integrated over `dt_s`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfConfig {
    /// Grid points per input; nodes_per_input^N ≤ [`RBF_MAX_NODES`].
    pub nodes_per_input: usize,
    /// Width b = width_factor · grid spacing (finite, > 0).
    pub width_factor: f64,
    /// Output-weight gain Γ_W (finite, ≥ 0).
    pub gain_w: f64,
    /// e-modification gain β (finite, ≥ 0; 0 disables).
    pub e_mod: f64,
    /// Adds a constant node σ_0 = 1 (row 0 of Ŵ).
    pub bias: bool,
}

/// Gaussian RBF network with N inputs and two outputs   (4.4):
///
/// f̂ = Ŵᵀ σ(x),  σ_j(x) = exp(−Σ_i (x_i − c_ij)² / (2 b_i²)),
///
/// plus σ_0 = 1 when `bias` is set. Centres are fixed on a regular grid over
/// [−span_i, +span_i] (end points included; a single node per input sits at
/// 0). The width b_i = width_factor · 2 span_i / (nodes_per_input − 1)
/// (or width_factor · span_i with one node) is per input, so unequal spans
/// stay well covered; with equal spans it is the scalar b_j of (4.4).
/// Ŵ(0) = 0.
#[derive(Debug, Clone)]
pub struct Rbf<const N: usize> {
    cfg: RbfConfig,
    /// Gaussian nodes (bias excluded).
    nodes: usize,
    /// Row of Ŵ / σ holding Gaussian 0: 1 with a bias node, else 0.
    off: usize,
    /// Ŵ: `w[l][k]` weighs σ_l into output k.
    w: [[f64; 2]; W_ROWS],
    ctr: [[f64; N]; RBF_MAX_NODES],
    width: [f64; N],
    // Cache of the last forward pass.
    x: [f64; N],
    sigma: [f64; W_ROWS],
}

impl<const N: usize> Rbf<N> {
    /// Network over inputs with half-ranges `input_span` (each finite, > 0).
    ///
    /// Errors name the offending field: `nodes_per_input`,
    /// `nodes_per_input^N` (too many nodes), `input_span`, `width_factor`,
    /// `gain_w`, `e_mod`, or `N (number of inputs)` when N = 0.
    pub fn new(cfg: &RbfConfig, input_span: &[f64; N]) -> Result<Self, NetError> {
        check_spans(input_span)?;
        let nodes = grid_node_count(cfg.nodes_per_input, N, RBF_MAX_NODES)?;
        Rule::Positive.check("width_factor", cfg.width_factor)?;
        Rule::NonNegative.check("gain_w", cfg.gain_w)?;
        Rule::NonNegative.check("e_mod", cfg.e_mod)?;
        let m = cfg.nodes_per_input;
        let mut ctr = [[0.0; N]; RBF_MAX_NODES];
        for (j, c) in ctr.iter_mut().enumerate().take(nodes) {
            *c = grid_centre(j, m, input_span);
        }
        let width = input_span.map(|s| {
            let spacing = if m == 1 { s } else { 2.0 * s / (m - 1) as f64 };
            cfg.width_factor * spacing
        });
        Ok(Self {
            cfg: *cfg,
            nodes,
            off: usize::from(cfg.bias),
            w: [[0.0; 2]; W_ROWS],
            ctr,
            width,
            x: [0.0; N],
            sigma: [0.0; W_ROWS],
        })
    }

    /// Number of Gaussian nodes (the bias node not counted).
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Configuration the network was built with.
    pub fn config(&self) -> &RbfConfig {
        &self.cfg
    }

    /// Output f̂ = Ŵᵀ σ(x)   (4.4). Caches x and σ for the next update.
    pub fn forward(&mut self, x: &[f64; N]) -> Vector2<f64> {
        self.x = *x;
        if self.cfg.bias {
            self.sigma[0] = 1.0;
        }
        for j in 0..self.nodes {
            let q: f64 = x
                .iter()
                .zip(&self.ctr[j])
                .zip(&self.width)
                .map(|((xi, ci), bi)| ((xi - ci) / bi).powi(2))
                .sum();
            self.sigma[j + self.off] = (-0.5 * q).exp();
        }
        let mut f = Vector2::zeros();
        for (wl, &sl) in self.w.iter().zip(&self.sigma).take(self.rows()) {
            f[0] += wl[0] * sl;
            f[1] += wl[1] * sl;
        }
        f
    }

    /// One explicit-Euler step of length `dt_s` (seconds) of
    ///
    /// Ŵ̇ = Γ_W (σ sᵀ − β ‖s‖ Ŵ)   (e-modification, used with (4.16)),
    ///
    /// with σ from the last [`forward`](Self::forward). `s` is the error for
    /// which the closed loop reads M ṡ = −Ks + f − f̂.
    pub fn update(&mut self, s: Vector2<f64>, dt_s: f64) {
        let kw = self.cfg.gain_w * dt_s;
        let leak = self.cfg.e_mod * s.norm();
        let rows = self.rows();
        for (wl, &sl) in self.w.iter_mut().zip(&self.sigma).take(rows) {
            for k in 0..2 {
                wl[k] += kw * (sl * s[k] - leak * wl[k]);
            }
        }
    }

    /// Frobenius norm of the output weights ‖Ŵ‖_F (bias row included).
    pub fn weight_norm(&self) -> f64 {
        let w2: f64 = self.w[..self.rows()].iter().flatten().map(|a| a * a).sum();
        w2.sqrt()
    }

    /// Back to Ŵ = 0 and clears the cache (centres and widths never move).
    pub fn reset(&mut self) {
        self.w = [[0.0; 2]; W_ROWS];
        self.x = [0.0; N];
        self.sigma = [0.0; W_ROWS];
    }

    /// Visits the adaptive state (Ŵ of the active rows) in a fixed order.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        self.w[..self.off + self.nodes]
            .iter_mut()
            .flatten()
            .for_each(&mut *f);
    }

    /// Active rows of Ŵ; row 0 is the bias node when `bias` is set.
    pub fn output_weights(&self) -> &[[f64; 2]] {
        &self.w[..self.rows()]
    }

    /// Node centres c_j (Gaussian nodes only).
    pub fn centres(&self) -> &[[f64; N]] {
        &self.ctr[..self.nodes]
    }

    /// Per-input widths b_i shared by all nodes, same units as x.
    pub fn widths(&self) -> &[f64; N] {
        &self.width
    }

    /// Cached σ of the last forward pass, bias first when enabled.
    pub fn activations(&self) -> &[f64] {
        &self.sigma[..self.rows()]
    }

    /// ∂f̂/∂x at the last forward input: row i holds [∂f̂_1/∂x_i, ∂f̂_2/∂x_i],
    /// with ∂σ_j/∂x_i = −σ_j (x_i − c_ij)/b_i². Uses the cached σ with the
    /// current Ŵ, so call it between `forward` and `update`.
    pub fn input_jacobian(&self) -> [[f64; 2]; N] {
        let mut jac = [[0.0; 2]; N];
        for j in 0..self.nodes {
            let (sj, wj) = (self.sigma[j + self.off], self.w[j + self.off]);
            for (i, row) in jac.iter_mut().enumerate() {
                let ds = -sj * (self.x[i] - self.ctr[j][i]) / (self.width[i] * self.width[i]);
                row[0] += wj[0] * ds;
                row[1] += wj[1] * ds;
            }
        }
        jac
    }

    fn rows(&self) -> usize {
        self.nodes + self.off
    }
}

#[cfg(test)]
mod tests {
    use super::super::rng::SplitMix64;
    use super::*;

    fn cfg() -> RbfConfig {
        RbfConfig {
            nodes_per_input: 3,
            width_factor: 0.8,
            gain_w: 5.0,
            e_mod: 0.2,
            bias: true,
        }
    }

    fn rel_err(a: f64, b: f64) -> f64 {
        (a - b).abs() / a.abs().max(b.abs()).max(1e-3)
    }

    fn random_net() -> Rbf<3> {
        let mut net = Rbf::<3>::new(&cfg(), &[1.0, 2.0, 0.5]).unwrap();
        let mut rng = SplitMix64::new(8);
        let rows = net.rows();
        for row in net.w.iter_mut().take(rows) {
            *row = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        }
        net
    }

    #[test]
    fn input_jacobian_matches_finite_differences() {
        let mut net = random_net();
        for x in [[0.3, -0.8, 0.1], [-0.9, 1.7, -0.45]] {
            net.forward(&x);
            let jac = net.input_jacobian();
            let h = 1e-6;
            for i in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[i] += h;
                xm[i] -= h;
                let fd = (net.forward(&xp) - net.forward(&xm)) / (2.0 * h);
                for k in 0..2 {
                    assert!(rel_err(fd[k], jac[i][k]) < 1e-6, "∂f{k}/∂x{i}");
                }
            }
        }
    }

    #[test]
    fn grid_widths_and_bias() {
        let net = Rbf::<2>::new(&cfg(), &[1.0, 2.0]).unwrap();
        assert_eq!(net.nodes(), 9);
        assert_eq!(net.centres()[0], [-1.0, -2.0]);
        assert_eq!(net.centres()[4], [0.0, 0.0]);
        assert_eq!(net.centres()[8], [1.0, 2.0]);
        assert_eq!(net.widths(), &[0.8, 1.6]);
        let mut net = net;
        net.forward(&[0.0, 0.0]);
        let a = net.activations();
        assert_eq!(a.len(), 10);
        assert_eq!((a[0], a[5]), (1.0, 1.0));
        let c = RbfConfig {
            nodes_per_input: 1,
            bias: false,
            ..cfg()
        };
        let mut one = Rbf::<2>::new(&c, &[1.0, 2.0]).unwrap();
        assert_eq!(one.centres(), &[[0.0, 0.0]]);
        assert_eq!(one.widths(), &[0.8, 1.6]);
        one.forward(&[0.8, 0.0]);
        assert!((one.activations()[0] - (-0.5f64).exp()).abs() < 1e-15);
        // The main crate's size: N = 4 allows 3 nodes per input.
        assert_eq!(Rbf::<4>::new(&cfg(), &[1.0; 4]).unwrap().nodes(), 81);
    }

    #[test]
    fn update_matches_closed_form_with_e_mod() {
        let mut net = random_net();
        net.forward(&[0.2, -0.3, 0.1]);
        let (w0, sig) = (net.w, net.sigma);
        let s = Vector2::new(-0.6, 0.25);
        let dt = 0.01;
        net.update(s, dt);
        let c = net.cfg;
        for l in 0..net.rows() {
            for k in 0..2 {
                let want = c.gain_w * (sig[l] * s[k] - c.e_mod * s.norm() * w0[l][k]);
                assert!(rel_err((net.w[l][k] - w0[l][k]) / dt, want) < 1e-9);
            }
        }
        // Rows past the active ones stay untouched.
        assert!(net.w[net.rows()..].iter().all(|r| *r == [0.0, 0.0]));
    }

    #[test]
    fn zero_error_changes_nothing() {
        let mut net = random_net();
        net.forward(&[0.1, 0.2, 0.3]);
        let w = net.w;
        net.update(Vector2::zeros(), 0.01);
        assert_eq!(net.w, w);
    }

    fn target(x: &[f64; 2]) -> Vector2<f64> {
        Vector2::new(
            (1.5 * x[0]).sin() + 0.5 * x[0] * x[1],
            (2.0 * x[1]).tanh() - 0.3 * x[0],
        )
    }

    fn mse<const M: usize>(net: &mut Rbf<2>, xs: &[[f64; 2]; M]) -> f64 {
        let s: f64 = xs
            .iter()
            .map(|x| (target(x) - net.forward(x)).norm_squared())
            .sum();
        s / (2 * M) as f64
    }

    #[test]
    fn learns_a_smooth_target_online() {
        let c = RbfConfig {
            nodes_per_input: 7,
            width_factor: 1.0,
            gain_w: 20.0,
            e_mod: 0.001,
            bias: true,
        };
        let dt = 0.01;
        let mut net = Rbf::<2>::new(&c, &[1.0, 1.0]).unwrap();
        let mut rng = SplitMix64::new(1234);
        let mut draw = || [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let test_set: [[f64; 2]; 500] = std::array::from_fn(|_| draw());
        let before = mse(&mut net, &test_set);
        for _ in 0..5000 {
            let x = draw();
            let f = net.forward(&x);
            net.update(target(&x) - f, dt);
        }
        let after = mse(&mut net, &test_set);
        eprintln!(
            "RBF MSE {before:.4e} -> {after:.4e} (×{:.1})",
            before / after
        );
        assert!(after * 10.0 < before, "MSE {before} -> {after}");
    }

    #[test]
    fn deterministic() {
        let run = || {
            let mut net = Rbf::<3>::new(&cfg(), &[1.0, 2.0, 0.5]).unwrap();
            let mut rng = SplitMix64::new(5);
            let mut out = Vec::new();
            for _ in 0..200 {
                let x = [rng.uniform(-1.0, 1.0), rng.uniform(-2.0, 2.0), 0.2];
                let f = net.forward(&x);
                net.update(Vector2::new(x[0] - f[0], x[1] * x[2] - f[1]), 0.01);
                out.extend([f[0].to_bits(), f[1].to_bits()]);
            }
            out.extend(net.w.iter().flatten().map(|a| a.to_bits()));
            out
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn reset_and_weight_norm() {
        let mut net = random_net();
        let w2: f64 = net.w.iter().flatten().map(|a| a * a).sum();
        assert!(w2 > 0.0);
        assert!((net.weight_norm() - w2.sqrt()).abs() < 1e-12);
        net.reset();
        assert_eq!(net.weight_norm(), 0.0);
        assert_eq!(net.forward(&[0.1, 0.2, 0.3]), Vector2::zeros());
    }

    #[test]
    fn config_validation_names_field() {
        let field =
            |c: RbfConfig, span: &[f64; 4]| Rbf::<4>::new(&c, span).unwrap_err().field().to_owned();
        let ok = [1.0; 4];
        assert_eq!(
            field(
                RbfConfig {
                    nodes_per_input: 0,
                    ..cfg()
                },
                &ok
            ),
            "nodes_per_input"
        );
        assert_eq!(
            field(
                RbfConfig {
                    nodes_per_input: 4,
                    ..cfg()
                },
                &ok
            ),
            "nodes_per_input^N"
        );
        assert_eq!(
            field(
                RbfConfig {
                    width_factor: 0.0,
                    ..cfg()
                },
                &ok
            ),
            "width_factor"
        );
        assert_eq!(
            field(
                RbfConfig {
                    gain_w: -2.0,
                    ..cfg()
                },
                &ok
            ),
            "gain_w"
        );
        assert_eq!(
            field(
                RbfConfig {
                    e_mod: f64::NAN,
                    ..cfg()
                },
                &ok
            ),
            "e_mod"
        );
        assert_eq!(field(cfg(), &[1.0, -1.0, 1.0, 1.0]), "input_span");
        let e = Rbf::<0>::new(&cfg(), &[]).unwrap_err();
        assert_eq!(e.field(), "N (number of inputs)");
    }
}
