//! Gaussian wavelet network of Lin (2002), eqs (3.1)–(3.2), with Lin's
//! tuning laws for the output weights, dilations and translations.
//!
//! Call [`Gwn::forward`] with the current input, then [`Gwn::update`] with
//! the error s; the update reuses the activations and partial derivatives
//! cached by that forward pass.

use nalgebra::Vector2;

use super::{NetError, check_spans, grid_centre, grid_node_count};
use crate::rule::Rule;

/// Capacity for the number of wavelet nodes p.
pub const GWN_MAX_NODES: usize = 64;

/// Grid size and tuning gains of a [`Gwn`]. Gains are per second (the
/// update is integrated over `dt_s`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GwnConfig {
    /// Grid points per input; p = nodes_per_input^N ≤ [`GWN_MAX_NODES`].
    pub nodes_per_input: usize,
    /// Output-weight gain Γ_W (finite, ≥ 0).
    pub gain_w: f64,
    /// Dilation gain Γ_ξ (finite, ≥ 0; 0 freezes the dilations).
    pub gain_dilation: f64,
    /// Translation gain Γ_c (finite, ≥ 0; 0 freezes the centres).
    pub gain_translation: f64,
    /// e-modification gain ν (Narendra & Annaswamy 1987), as the other networks have: every
    /// adapted parameter leaks toward its initial value at ν‖s‖ (finite, ≥ 0; 0 disables), so
    /// the dilations and translations cannot drift where the input does not excite them.
    pub e_mod: f64,
    /// Floor on ξ_ij after each update (finite, > 0, and not above the
    /// initial dilations), so no node flattens out to zero.
    pub min_dilation: f64,
}

/// Gaussian wavelet network with N inputs and two outputs   (3.1)–(3.2):
///
/// f_k(x) = Σ_j w_jk ψ_j(x),  ψ_j(x) = Π_i φ(z_ij),  z_ij = ξ_ij (x_i − c_ij),
/// φ(z) = −z e^(−z²/2).
///
/// Initial centres lie on a regular grid over [−span_i, +span_i] (end points
/// included; a single node per input sits at 0), with ξ_ij(0) =
/// (nodes_per_input − 1) / span_i (see `initial_dilation`) and Ŵ(0) = 0.
///
/// φ is odd with φ(0) = 0, so node j is blind on every hyperplane
/// x_i = c_ij. With an odd number of nodes per input one centre sits at 0,
/// and with a single node per input the initial net is odd in every input;
/// neighbouring nodes and the adaptive centres make up for it.
#[derive(Debug, Clone)]
pub struct Gwn<const N: usize> {
    cfg: GwnConfig,
    span: [f64; N],
    nodes: usize,
    /// Ŵ: `w[j][k]` weighs ψ_j into output k.
    w: [[f64; 2]; GWN_MAX_NODES],
    /// ξ: `dil[j][i]` dilates input i of node j.
    dil: [[f64; N]; GWN_MAX_NODES],
    /// c: `ctr[j][i]` translates input i of node j.
    ctr: [[f64; N]; GWN_MAX_NODES],
    // Cache of the last forward pass.
    psi: [f64; GWN_MAX_NODES],
    dpsi_ddil: [[f64; N]; GWN_MAX_NODES],
    dpsi_dctr: [[f64; N]; GWN_MAX_NODES],
}

/// ξ(0) for `m` nodes per input over [−span, span]: the wavelet's peaks (|z| = 1) sit half a
/// grid spacing from its centre, so neighbouring wavelets meet where they are largest and a
/// product over inputs is not vanishingly small between the grid points ((m − 1)/span; 1/span
/// for a single node).
fn initial_dilation(m: usize, span: f64) -> f64 {
    (m.max(2) - 1) as f64 / span
}

/// Mother wavelet φ(z) = −z e^(−z²/2)   (3.2).
fn phi(z: f64) -> f64 {
    -z * (-0.5 * z * z).exp()
}

/// D(z) = dφ/dz = −(1 − z²) e^(−z²/2).
fn dphi(z: f64) -> f64 {
    -(1.0 - z * z) * (-0.5 * z * z).exp()
}

impl<const N: usize> Gwn<N> {
    /// Network over inputs with half-ranges `input_span` (each finite, > 0).
    ///
    /// Errors name the offending field: `nodes_per_input`,
    /// `nodes_per_input^N` (too many nodes), `input_span`, `gain_w`,
    /// `gain_dilation`, `gain_translation`, `e_mod`, `min_dilation`, or
    /// `N (number of inputs)` when N = 0.
    pub fn new(cfg: &GwnConfig, input_span: &[f64; N]) -> Result<Self, NetError> {
        check_spans(input_span)?;
        let nodes = grid_node_count(cfg.nodes_per_input, N, GWN_MAX_NODES)?;
        Rule::NonNegative.check("gain_w", cfg.gain_w)?;
        Rule::NonNegative.check("gain_dilation", cfg.gain_dilation)?;
        Rule::NonNegative.check("gain_translation", cfg.gain_translation)?;
        Rule::NonNegative.check("e_mod", cfg.e_mod)?;
        Rule::Positive.check("min_dilation", cfg.min_dilation)?;
        let smallest_dil = input_span
            .iter()
            .map(|s| initial_dilation(cfg.nodes_per_input, *s))
            .fold(f64::INFINITY, f64::min);
        if cfg.min_dilation > smallest_dil {
            return Err(NetError::Bound {
                field: "min_dilation",
                value: cfg.min_dilation,
                requirement: "<= the initial dilations (nodes_per_input − 1) / input_span",
            });
        }
        Ok(Self::initial(*cfg, *input_span, nodes))
    }

    /// Fresh network from an already validated configuration.
    fn initial(cfg: GwnConfig, span: [f64; N], nodes: usize) -> Self {
        let m = cfg.nodes_per_input;
        let mut dil = [[0.0; N]; GWN_MAX_NODES];
        let mut ctr = [[0.0; N]; GWN_MAX_NODES];
        for j in 0..nodes {
            ctr[j] = grid_centre(j, m, &span);
            for (d, s) in dil[j].iter_mut().zip(&span) {
                *d = initial_dilation(m, *s);
            }
        }
        Self {
            cfg,
            span,
            nodes,
            w: [[0.0; 2]; GWN_MAX_NODES],
            dil,
            ctr,
            psi: [0.0; GWN_MAX_NODES],
            dpsi_ddil: [[0.0; N]; GWN_MAX_NODES],
            dpsi_dctr: [[0.0; N]; GWN_MAX_NODES],
        }
    }

    /// Number of wavelet nodes p.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Configuration the network was built with.
    pub fn config(&self) -> &GwnConfig {
        &self.cfg
    }

    /// Output f̂(x) = Ŵᵀ ψ(x)   (3.1).
    ///
    /// Caches ψ̂ and its partials ∂ψ_j/∂ξ_ij = D(z_ij)(x_i − c_ij) Π_{k≠i} φ(z_kj)
    /// and ∂ψ_j/∂c_ij = −D(z_ij) ξ_ij Π_{k≠i} φ(z_kj) for the next update.
    pub fn forward(&mut self, x: &[f64; N]) -> Vector2<f64> {
        let mut f = Vector2::zeros();
        for j in 0..self.nodes {
            let mut ph = [0.0; N];
            let mut dph = [0.0; N];
            for i in 0..N {
                let z = self.dil[j][i] * (x[i] - self.ctr[j][i]);
                ph[i] = phi(z);
                dph[i] = dphi(z);
            }
            // Π_{k≠i} φ(z_kj) from prefix and suffix products: φ can be
            // exactly zero, so dividing ψ_j by φ(z_ij) is not an option.
            let mut others = [1.0; N];
            let mut acc = 1.0;
            for i in 0..N {
                others[i] = acc;
                acc *= ph[i];
            }
            let psi = acc;
            acc = 1.0;
            for i in (0..N).rev() {
                others[i] *= acc;
                acc *= ph[i];
            }
            for i in 0..N {
                self.dpsi_ddil[j][i] = dph[i] * (x[i] - self.ctr[j][i]) * others[i];
                self.dpsi_dctr[j][i] = -dph[i] * self.dil[j][i] * others[i];
            }
            self.psi[j] = psi;
            f[0] += self.w[j][0] * psi;
            f[1] += self.w[j][1] * psi;
        }
        f
    }

    /// One explicit-Euler step of length `dt_s` (seconds) of Lin's tuning laws
    /// (first-order Taylor expansion of ψ about the estimates) with e-modification:
    ///
    /// Ŵ̇ = Γ_W (ψ̂ sᵀ − ν‖s‖Ŵ),
    /// ξ̂̇_ij = Γ_ξ ((∂ψ_j/∂ξ_ij) (Ŵ s)_j − ν‖s‖(ξ̂_ij − ξ_ij(0))),
    /// ĉ̇_ij = Γ_c ((∂ψ_j/∂c_ij) (Ŵ s)_j − ν‖s‖(ĉ_ij − c_ij(0))),
    ///
    /// with (Ŵ s)_j = Σ_k w_jk s_k from the pre-update Ŵ; afterwards
    /// ξ_ij ≥ `min_dilation` is enforced (dilations start positive and so can
    /// never cross the degenerate ξ = 0). `s` is the error for
    /// which the closed loop reads M ṡ = −Ks + f − f̂. Uses the cache of the
    /// last [`forward`](Self::forward).
    pub fn update(&mut self, s: Vector2<f64>, dt_s: f64) {
        let kw = self.cfg.gain_w * dt_s;
        let kxi = self.cfg.gain_dilation * dt_s;
        let kc = self.cfg.gain_translation * dt_s;
        let leak = self.cfg.e_mod * s.norm();
        let (m, floor) = (self.cfg.nodes_per_input, self.cfg.min_dilation);
        for j in 0..self.nodes {
            let ws = self.w[j][0] * s[0] + self.w[j][1] * s[1];
            for k in 0..2 {
                self.w[j][k] += kw * (self.psi[j] * s[k] - leak * self.w[j][k]);
            }
            let c0 = grid_centre(j, m, &self.span);
            for (i, c0i) in c0.iter().enumerate() {
                let d0 = initial_dilation(m, self.span[i]);
                // ξ starts positive; flooring keeps it off the degenerate ξ = 0.
                let d = self.dil[j][i]
                    + kxi * (self.dpsi_ddil[j][i] * ws - leak * (self.dil[j][i] - d0));
                self.dil[j][i] = d.max(floor);
                self.ctr[j][i] += kc * (self.dpsi_dctr[j][i] * ws - leak * (self.ctr[j][i] - c0i));
            }
        }
    }

    /// Whether some dilation sits on its floor `min_dilation` (a projection bound of the
    /// tuning law: it binds when ξ would fall below it).
    pub fn dilations_at_floor(&self) -> bool {
        let floor = self.cfg.min_dilation;
        self.dil[..self.nodes].iter().flatten().any(|&d| d <= floor)
    }

    /// Frobenius norm of the output weights ‖Ŵ‖_F.
    pub fn weight_norm(&self) -> f64 {
        let w2: f64 = self.w[..self.nodes].iter().flatten().map(|a| a * a).sum();
        w2.sqrt()
    }

    /// Back to the initial grid, dilations and Ŵ = 0; clears the cache.
    pub fn reset(&mut self) {
        *self = Self::initial(self.cfg, self.span, self.nodes);
    }

    /// Visits the adaptive state (Ŵ, ξ, c of the active nodes) in a fixed order.
    pub fn visit_state(&mut self, f: &mut dyn FnMut(&mut f64)) {
        let n = self.nodes;
        self.w[..n].iter_mut().flatten().for_each(&mut *f);
        self.dil[..n].iter_mut().flatten().for_each(&mut *f);
        self.ctr[..n].iter_mut().flatten().for_each(&mut *f);
    }

    /// Active rows of Ŵ, p×2.
    pub fn output_weights(&self) -> &[[f64; 2]] {
        &self.w[..self.nodes]
    }

    /// Current dilations ξ, one row of N per node.
    pub fn dilations(&self) -> &[[f64; N]] {
        &self.dil[..self.nodes]
    }

    /// Current translations (centres) c, one row of N per node.
    pub fn translations(&self) -> &[[f64; N]] {
        &self.ctr[..self.nodes]
    }

    /// Cached node outputs ψ̂_j of the last forward pass (length p).
    pub fn activations(&self) -> &[f64] {
        &self.psi[..self.nodes]
    }

    /// Cached ∂ψ_j/∂ξ_ij of the last forward pass, row j, column i.
    pub fn dpsi_ddilation(&self) -> &[[f64; N]] {
        &self.dpsi_ddil[..self.nodes]
    }

    /// Cached ∂ψ_j/∂c_ij of the last forward pass, row j, column i.
    pub fn dpsi_dtranslation(&self) -> &[[f64; N]] {
        &self.dpsi_dctr[..self.nodes]
    }
}

#[cfg(test)]
mod tests {
    use super::super::rng::SplitMix64;
    use super::*;

    fn cfg() -> GwnConfig {
        GwnConfig {
            nodes_per_input: 2,
            gain_w: 5.0,
            gain_dilation: 1.0,
            gain_translation: 1.0,
            e_mod: 0.0,
            min_dilation: 0.1,
        }
    }

    fn rel_err(a: f64, b: f64) -> f64 {
        (a - b).abs() / a.abs().max(b.abs()).max(1e-3)
    }

    /// Net with jittered centres/dilations and random Ŵ, so no symmetry
    /// hides an error.
    fn jittered() -> Gwn<3> {
        let mut net = Gwn::<3>::new(&cfg(), &[1.0, 2.0, 0.5]).unwrap();
        let mut rng = SplitMix64::new(21);
        for j in 0..net.nodes {
            for i in 0..3 {
                net.dil[j][i] *= rng.uniform(0.7, 1.3);
                net.ctr[j][i] += rng.uniform(-0.2, 0.2);
            }
            net.w[j] = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        }
        net
    }

    fn check_partials(net: &mut Gwn<3>, x: &[f64; 3]) {
        net.forward(x);
        let (dxi, dc) = (net.dpsi_ddil, net.dpsi_dctr);
        let h = 1e-6;
        for j in 0..net.nodes {
            for i in 0..3 {
                let psi_at = |n: &mut Gwn<3>| {
                    n.forward(x);
                    n.psi[j]
                };
                let d0 = net.dil[j][i];
                net.dil[j][i] = d0 + h;
                let p = psi_at(net);
                net.dil[j][i] = d0 - h;
                let m = psi_at(net);
                net.dil[j][i] = d0;
                let fd = (p - m) / (2.0 * h);
                assert!(
                    rel_err(fd, dxi[j][i]) < 1e-6,
                    "dξ[{j}][{i}]: {fd} vs {}",
                    dxi[j][i]
                );

                let c0 = net.ctr[j][i];
                net.ctr[j][i] = c0 + h;
                let p = psi_at(net);
                net.ctr[j][i] = c0 - h;
                let m = psi_at(net);
                net.ctr[j][i] = c0;
                let fd = (p - m) / (2.0 * h);
                assert!(
                    rel_err(fd, dc[j][i]) < 1e-6,
                    "dc[{j}][{i}]: {fd} vs {}",
                    dc[j][i]
                );
            }
        }
    }

    #[test]
    fn partials_match_finite_differences() {
        let mut net = jittered();
        check_partials(&mut net, &[0.3, -0.8, 0.1]);
        check_partials(&mut net, &[-0.9, 1.7, -0.4]);
    }

    #[test]
    fn partials_survive_a_zero_factor() {
        // x_1 = c_01 makes φ(z_01) = 0 exactly: a division-based Π_{k≠i}
        // would give NaN here, while ∂ψ_0/∂c_01 is genuinely non-zero.
        let mut net = jittered();
        let x = [0.3, net.ctr[0][1], 0.1];
        net.forward(&x);
        assert_eq!(net.psi[0], 0.0);
        assert!(net.dpsi_dctr[0][1].abs() > 1e-3);
        check_partials(&mut net, &x);
    }

    #[test]
    fn update_matches_closed_form() {
        let c = GwnConfig {
            e_mod: 0.2,
            ..cfg()
        };
        let mut net = jittered();
        net.cfg = c;
        let x = [0.2, 0.5, -0.3];
        net.forward(&x);
        let (w0, dil0, ctr0) = (net.w, net.dil, net.ctr);
        let (psi, dxi, dc) = (net.psi, net.dpsi_ddil, net.dpsi_dctr);
        let s = Vector2::new(0.4, -0.7);
        let dt = 1e-3;
        net.update(s, dt);
        let leak = c.e_mod * s.norm();
        for j in 0..net.nodes {
            let ws = w0[j][0] * s[0] + w0[j][1] * s[1];
            for k in 0..2 {
                let want = c.gain_w * (psi[j] * s[k] - leak * w0[j][k]);
                assert!(rel_err((net.w[j][k] - w0[j][k]) / dt, want) < 1e-9);
            }
            let c0 = grid_centre(j, c.nodes_per_input, &net.span);
            for i in 0..3 {
                let d0 = initial_dilation(c.nodes_per_input, net.span[i]);
                let want = c.gain_dilation * (dxi[j][i] * ws - leak * (dil0[j][i] - d0));
                assert!(rel_err((net.dil[j][i] - dil0[j][i]) / dt, want) < 1e-9);
                let want = c.gain_translation * (dc[j][i] * ws - leak * (ctr0[j][i] - c0[i]));
                assert!(rel_err((net.ctr[j][i] - ctr0[j][i]) / dt, want) < 1e-9);
            }
        }
    }

    #[test]
    fn laws_descend_the_squared_error() {
        // With s = g − f̂ each law is gradient descent on ½‖s‖² wrt its own
        // parameters, so a small step must lower the loss at that input.
        let net = jittered();
        let x = [0.35, -0.6, 0.2];
        let g = Vector2::new(1.0, -0.5);
        for (gw, gxi, gc) in [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)] {
            let mut n = net.clone();
            n.cfg = GwnConfig {
                gain_w: gw,
                gain_dilation: gxi,
                gain_translation: gc,
                ..cfg()
            };
            let before = (g - n.forward(&x)).norm_squared();
            let f = n.forward(&x);
            n.update(g - f, 1e-2);
            let after = (g - n.forward(&x)).norm_squared();
            assert!(after < before, "gains {gw} {gxi} {gc}: {before} -> {after}");
        }
    }

    #[test]
    fn dilation_floor_holds() {
        let mut net = jittered();
        net.cfg.min_dilation = 0.5;
        net.dil[0][0] = 0.55;
        net.dil[1][0] = 0.55;
        net.forward(&[0.3, 0.3, 0.3]);
        // A large step through zero, and a small one staying above the floor.
        net.dpsi_ddil[0][0] = -1.0;
        net.dpsi_ddil[1][0] = -0.01;
        net.w[0] = [1.0, 0.0];
        net.w[1] = [1.0, 0.0];
        net.update(Vector2::new(1.0, 0.0), 1.0);
        assert_eq!(net.dil[0][0], 0.5);
        assert!((net.dil[1][0] - 0.54).abs() < 1e-12);
    }

    #[test]
    fn zero_error_changes_nothing() {
        let mut net = jittered();
        net.forward(&[0.1, 0.2, 0.3]);
        let (w, d, c) = (net.w, net.dil, net.ctr);
        net.update(Vector2::zeros(), 0.01);
        assert_eq!((net.w, net.dil, net.ctr), (w, d, c));
        // e-modification scales with ‖s‖: at s = 0 it does nothing either.
        net.cfg.e_mod = 0.5;
        net.update(Vector2::zeros(), 0.01);
        assert_eq!((net.w, net.dil, net.ctr), (w, d, c));
    }

    #[test]
    fn initial_grid() {
        let net = Gwn::<2>::new(&cfg(), &[1.0, 2.0]).unwrap();
        assert_eq!(net.nodes(), 4);
        assert_eq!(
            net.translations(),
            &[[-1.0, -2.0], [1.0, -2.0], [-1.0, 2.0], [1.0, 2.0]]
        );
        // (m − 1)/span: peaks half a grid spacing from each centre.
        assert!(net.dilations().iter().all(|d| *d == [1.0, 0.5]));
        let one = Gwn::<2>::new(
            &GwnConfig {
                nodes_per_input: 1,
                ..cfg()
            },
            &[1.0, 4.0],
        )
        .unwrap();
        assert_eq!(one.translations(), &[[0.0, 0.0]]);
        assert_eq!(one.dilations(), &[[1.0, 0.25]]);
        assert_eq!(one.weight_norm(), 0.0);
        // The main crate's size: N = 4 allows 2 nodes per input.
        assert_eq!(Gwn::<4>::new(&cfg(), &[1.0; 4]).unwrap().nodes(), 16);
    }

    fn target(x: &[f64; 2]) -> Vector2<f64> {
        Vector2::new(
            (1.5 * x[0]).sin() + 0.5 * x[0] * x[1],
            (2.0 * x[1]).tanh() - 0.3 * x[0],
        )
    }

    fn mse<const M: usize>(net: &mut Gwn<2>, xs: &[[f64; 2]; M]) -> f64 {
        let s: f64 = xs
            .iter()
            .map(|x| (target(x) - net.forward(x)).norm_squared())
            .sum();
        s / (2 * M) as f64
    }

    #[test]
    fn learns_a_smooth_target_online() {
        let c = GwnConfig {
            nodes_per_input: 4,
            gain_w: 20.0,
            gain_dilation: 10.0,
            gain_translation: 10.0,
            e_mod: 0.001,
            min_dilation: 0.2,
        };
        let dt = 0.01;
        let mut net = Gwn::<2>::new(&c, &[1.0, 1.0]).unwrap();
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
            "GWN MSE {before:.4e} -> {after:.4e} (×{:.1})",
            before / after
        );
        assert!(after * 10.0 < before, "MSE {before} -> {after}");
    }

    #[test]
    fn deterministic() {
        let run = || {
            let mut net = jittered();
            let mut rng = SplitMix64::new(5);
            let mut out = Vec::new();
            for _ in 0..200 {
                let x = [rng.uniform(-1.0, 1.0), rng.uniform(-2.0, 2.0), 0.2];
                let f = net.forward(&x);
                net.update(Vector2::new(x[0] - f[0], x[1] * x[2] - f[1]), 0.01);
                out.extend([f[0].to_bits(), f[1].to_bits()]);
            }
            let params = net.w.iter().flatten().chain(net.dil.iter().flatten());
            out.extend(params.chain(net.ctr.iter().flatten()).map(|a| a.to_bits()));
            out
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn reset_restores_initial_state() {
        let fresh = Gwn::<3>::new(&cfg(), &[1.0, 2.0, 0.5]).unwrap();
        let mut net = fresh.clone();
        for t in 0..50 {
            let x = [0.1 * t as f64 - 2.0, 0.5, -0.2];
            net.forward(&x);
            net.update(Vector2::new(1.0, -1.0), 0.01);
        }
        assert!(net.weight_norm() > 0.0);
        assert_ne!(net.ctr, fresh.ctr);
        net.reset();
        assert_eq!((net.w, net.dil, net.ctr), (fresh.w, fresh.dil, fresh.ctr));
        assert_eq!(net.weight_norm(), 0.0);
    }

    #[test]
    fn weight_norm_is_frobenius() {
        let net = jittered();
        let w2: f64 = net.w.iter().flatten().map(|a| a * a).sum();
        assert!((net.weight_norm() - w2.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn config_validation_names_field() {
        let field =
            |c: GwnConfig, span: &[f64; 4]| Gwn::<4>::new(&c, span).unwrap_err().field().to_owned();
        let ok = [1.0; 4];
        assert_eq!(
            field(
                GwnConfig {
                    nodes_per_input: 0,
                    ..cfg()
                },
                &ok
            ),
            "nodes_per_input"
        );
        assert_eq!(
            field(
                GwnConfig {
                    nodes_per_input: 3,
                    ..cfg()
                },
                &ok
            ),
            "nodes_per_input^N"
        );
        assert_eq!(
            field(
                GwnConfig {
                    gain_w: -1.0,
                    ..cfg()
                },
                &ok
            ),
            "gain_w"
        );
        assert_eq!(
            field(
                GwnConfig {
                    gain_dilation: f64::NAN,
                    ..cfg()
                },
                &ok
            ),
            "gain_dilation"
        );
        let c = GwnConfig {
            gain_translation: f64::INFINITY,
            ..cfg()
        };
        assert_eq!(field(c, &ok), "gain_translation");
        assert_eq!(
            field(
                GwnConfig {
                    e_mod: -0.1,
                    ..cfg()
                },
                &ok
            ),
            "e_mod"
        );
        assert_eq!(
            field(
                GwnConfig {
                    min_dilation: 0.0,
                    ..cfg()
                },
                &ok
            ),
            "min_dilation"
        );
        // Above the initial dilation 2/1 would move every node at once.
        assert_eq!(
            field(
                GwnConfig {
                    min_dilation: 2.5,
                    ..cfg()
                },
                &ok
            ),
            "min_dilation"
        );
        assert_eq!(field(cfg(), &[1.0, 0.0, 1.0, 1.0]), "input_span");
        assert_eq!(field(cfg(), &[1.0, 1.0, f64::NAN, 1.0]), "input_span");
        let e = Gwn::<0>::new(&cfg(), &[]).unwrap_err();
        assert_eq!(e.field(), "N (number of inputs)");
        assert!(
            Gwn::<1>::new(
                &GwnConfig {
                    nodes_per_input: 64,
                    ..cfg()
                },
                &[1.0]
            )
            .is_ok()
        );
    }
}
