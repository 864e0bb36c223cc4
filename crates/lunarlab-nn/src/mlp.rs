//! A small fully connected network with ReLU, manual backprop, on `sgemm`.
//!
//! Parameters live in one flat `Vec<f32>` (for each layer: the weight matrix,
//! `fan_in x fan_out` row-major, then the bias, then, with layer
//! normalisation on a hidden layer, its `gamma` and `beta`), so Adam, the
//! soft update and checkpoints are single loops over one slice. Forward and
//! backward write into a [`Workspace`] allocated once for the largest batch
//! used, so an update allocates nothing.
//!
//! Layer `l` computes `A_l = relu(A_{l-1} W_l + b_l)` (no ReLU on the last
//! layer); backward is the textbook chain rule:
//! `dW_l = A_{l-1}^T dZ_l`, `db_l = sum_rows dZ_l`,
//! `dZ_{l-1} = (dZ_l W_l^T) * [A_{l-1} > 0]`.
//!
//! With layer normalisation (RLPD, Ball et al. 2023) each hidden layer
//! computes `A_l = relu(gamma_l * Y_l + beta_l)` on `Z_l = A_{l-1} W_l + b_l`,
//! `Y_l = (Z_l - mean) / sqrt(var + 1e-5)` per row over the layer's units
//! (population variance, as PyTorch's `nn.LayerNorm`); backward turns the
//! gated delta into dL/dZ_l through the normalisation before `dW_l` and
//! `db_l`. The normalisation is scalar code shared by every kernel path
//! ([`norm_relu`], [`norm_backward`]), so every path keeps the same bits.

use std::sync::Mutex;

use lunarlab_pool::SpinPool;
use lunarlab_rng::Generator;

use crate::gemm::{few_rows, relu, row_cut, BLayout, Epilogue, Gemm};
use crate::{KernelPath, NnError};

/// Where one layer's weights and bias sit in the flat parameter vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Layer {
    fan_in: usize,
    fan_out: usize,
    /// Offset of `W` (`fan_in * fan_out` values, row `i` = input `i`).
    w: usize,
    /// Offset of `b` (`fan_out` values).
    b: usize,
    /// Offset of the layer normalisation's `gamma` (`fan_out` values, then
    /// `beta`'s `fan_out`), on hidden layers of a layer-normalised network.
    ln: Option<usize>,
}

/// A fully connected ReLU network: `sizes[0]` inputs, `sizes[last]` outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    layers: Vec<Layer>,
    layer_norm: bool,
    params: Vec<f32>,
}

/// Preallocated activations and deltas for batches up to `capacity` rows.
#[derive(Debug, Clone)]
pub struct Workspace {
    capacity: usize,
    batch: usize,
    /// `acts[0]` is the input, `acts[l]` the output of layer `l`.
    acts: Vec<Vec<f32>>,
    /// `deltas[l]` is dL/dZ for layer `l + 1`'s pre-activation.
    deltas: Vec<Vec<f32>>,
    /// `normed[l]` is layer `l + 1`'s normalised `Y` (hidden layers of a
    /// layer-normalised network; empty until one runs on these buffers).
    normed: Vec<Vec<f32>>,
    /// `inv_std[l]` is layer `l + 1`'s `1 / sqrt(var + 1e-5)`, one per row.
    inv_std: Vec<Vec<f32>>,
}

impl Workspace {
    /// Buffers for a network of the given layer sizes and batches up to `capacity`.
    pub fn new(sizes: &[usize], capacity: usize) -> Workspace {
        Workspace {
            capacity,
            batch: 0,
            acts: sizes.iter().map(|&n| vec![0.0; n * capacity]).collect(),
            deltas: sizes[1..]
                .iter()
                .map(|&n| vec![0.0; n * capacity])
                .collect(),
            normed: Vec::new(),
            inv_std: Vec::new(),
        }
    }

    /// Allocates the normalisation buffers of `net`'s hidden layers, once.
    fn make_room_for_norms(&mut self, net: &Mlp) {
        if !net.layer_norm || !self.normed.is_empty() {
            return;
        }
        let hidden = &net.sizes[1..net.sizes.len() - 1];
        self.normed = hidden
            .iter()
            .map(|&n| vec![0.0; n * self.capacity])
            .collect();
        self.inv_std = hidden.iter().map(|_| vec![0.0; self.capacity]).collect();
    }

    /// The largest batch these buffers hold.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Sets up a forward pass of `net` on `batch` rows of `input` split into
    /// `shares` parts (the input copied into each part's first layer), for
    /// [`Mlp::forward_part`] to run one part per thread: how a caller runs
    /// several forward passes in the same shares. Afterwards
    /// [`Workspace::output`] and [`Mlp::backward`] see the whole batch.
    pub fn rows_for(
        &mut self,
        net: &Mlp,
        input: &[f32],
        batch: usize,
        shares: usize,
    ) -> Vec<RowsPart<'_>> {
        assert!(
            batch <= self.capacity,
            "batch {batch} exceeds workspace capacity {}",
            self.capacity
        );
        assert_eq!(input.len(), batch * net.inputs(), "input length");
        self.make_room_for_norms(net);
        self.batch = batch;
        self.acts[0][..input.len()].copy_from_slice(input);
        // Tiny batches (acting) stay on one share: splitting costs more.
        let shares = if batch <= SMALL_M { 1 } else { shares.max(1) };
        let mut parts: Vec<RowsPart> = (0..shares)
            .map(|s| RowsPart {
                rows: row_cut(batch, s + 1, shares) - row_cut(batch, s, shares),
                acts: Vec::with_capacity(self.acts.len()),
                normed: Vec::new(),
                inv_std: Vec::new(),
            })
            .collect();
        for (buf, &width) in self.acts.iter_mut().zip(net.sizes()) {
            for (part, (_, values)) in parts.iter_mut().zip(split_rows(buf, width, batch, shares)) {
                part.acts.push(values);
            }
        }
        if net.layer_norm {
            let hidden = &net.sizes[1..];
            for ((normed, inv_std), &width) in
                self.normed.iter_mut().zip(&mut self.inv_std).zip(hidden)
            {
                let normed = split_rows(normed, width, batch, shares);
                let inv_std = split_rows(inv_std, 1, batch, shares);
                for (part, ((_, y), (_, s))) in
                    parts.iter_mut().zip(normed.into_iter().zip(inv_std))
                {
                    part.normed.push(y);
                    part.inv_std.push(s);
                }
            }
        }
        parts
    }

    /// The network output of the last forward pass, `batch x outputs` row-major.
    pub fn output(&self) -> &[f32] {
        let last = self.acts.last().expect("a network has layers");
        &last[..self.batch * (last.len() / self.capacity)]
    }
}

impl Mlp {
    /// A network with PyTorch's `nn.Linear` initialisation: every weight and
    /// bias drawn from `U(-1/sqrt(fan_in), 1/sqrt(fan_in))`.
    pub fn new(sizes: &[usize], rng: &mut Generator) -> Result<Mlp, NnError> {
        Mlp::with_layer_norm(sizes, false, rng)
    }

    /// [`Mlp::new`], with layer normalisation in the hidden layers when
    /// `layer_norm` is set (`gamma` 1, `beta` 0, as PyTorch's
    /// `nn.LayerNorm`): the same random draws, so the same weights.
    pub fn with_layer_norm(
        sizes: &[usize],
        layer_norm: bool,
        rng: &mut Generator,
    ) -> Result<Mlp, NnError> {
        let mut mlp = Mlp::zeros_with_layer_norm(sizes, layer_norm)?;
        for layer in mlp.layers.clone() {
            let bound = 1.0 / (layer.fan_in as f64).sqrt();
            let end = layer.b + layer.fan_out;
            for p in &mut mlp.params[layer.w..end] {
                *p = rng.uniform(-bound, bound) as f32;
            }
            if let Some(ln) = layer.ln {
                mlp.params[ln..ln + layer.fan_out].fill(1.0);
            }
        }
        Ok(mlp)
    }

    /// A network of the given shape with every parameter zero.
    pub fn zeros(sizes: &[usize]) -> Result<Mlp, NnError> {
        Mlp::zeros_with_layer_norm(sizes, false)
    }

    /// [`Mlp::zeros`], with layer normalisation in the hidden layers when
    /// `layer_norm` is set (its `gamma` and `beta` zero too).
    pub fn zeros_with_layer_norm(sizes: &[usize], layer_norm: bool) -> Result<Mlp, NnError> {
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(NnError::Shape(format!(
                "a network needs at least an input and an output size, all positive; got {sizes:?}"
            )));
        }
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        let mut offset = 0;
        for (l, pair) in sizes.windows(2).enumerate() {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let normed = layer_norm && l + 2 < sizes.len();
            let end = offset + fan_in * fan_out + fan_out;
            layers.push(Layer {
                fan_in,
                fan_out,
                w: offset,
                b: offset + fan_in * fan_out,
                ln: normed.then_some(end),
            });
            offset = if normed { end + 2 * fan_out } else { end };
        }
        Ok(Mlp {
            sizes: sizes.to_vec(),
            layers,
            layer_norm,
            params: vec![0.0; offset],
        })
    }

    /// Whether the hidden layers are layer-normalised.
    pub fn layer_norm(&self) -> bool {
        self.layer_norm
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.sizes[0]
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        *self.sizes.last().expect("at least two sizes")
    }

    /// All parameters, flat (layer by layer: weights row-major, then bias,
    /// then a normalised layer's `gamma` and `beta`).
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, mutable.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Where the last `layers` layers' parameters start in [`Mlp::params`]
    /// (they run to its end).
    pub fn last_layers_offset(&self, layers: usize) -> usize {
        let first = self.layers.len().saturating_sub(layers);
        self.layers.get(first).map_or(self.params.len(), |l| l.w)
    }

    /// Multiply-adds of one forward pass per input row.
    pub fn macs_per_row(&self) -> usize {
        self.layers.iter().map(|l| l.fan_in * l.fan_out).sum()
    }

    /// `(name, shape, values)` of each tensor: `layers.{i}.weight` with shape
    /// `[fan_in, fan_out]` (the transpose of PyTorch's `nn.Linear.weight`)
    /// and `layers.{i}.bias` with shape `[fan_out]`; on a normalised
    /// layer then `layers.{i}.ln.weight` (`gamma`) and `layers.{i}.ln.bias`
    /// (`beta`), both `[fan_out]`. In [`Mlp::params`] order.
    pub fn tensors(&self) -> Vec<(String, Vec<usize>, &[f32])> {
        let mut out = Vec::with_capacity(4 * self.layers.len());
        for (i, l) in self.layers.iter().enumerate() {
            out.push((
                format!("layers.{i}.weight"),
                vec![l.fan_in, l.fan_out],
                &self.params[l.w..l.b],
            ));
            out.push((
                format!("layers.{i}.bias"),
                vec![l.fan_out],
                &self.params[l.b..l.b + l.fan_out],
            ));
            if let Some(ln) = l.ln {
                let n = l.fan_out;
                for (what, at) in [("weight", ln), ("bias", ln + n)] {
                    out.push((
                        format!("layers.{i}.ln.{what}"),
                        vec![n],
                        &self.params[at..at + n],
                    ));
                }
            }
        }
        out
    }

    /// Forward pass on `batch` rows of `input` (row-major); the result is
    /// [`Workspace::output`]. Keeps every activation for [`Mlp::backward`].
    pub fn forward<'w>(&self, input: &[f32], batch: usize, ws: &'w mut Workspace) -> &'w [f32] {
        self.forward_on(input, batch, ws, None)
    }

    /// [`Mlp::forward`] with the rows split across `pool`'s threads, each
    /// thread taking the same rows at every layer (so its activations stay
    /// in its own cache for the backward pass); the same bits.
    pub fn forward_on<'w>(
        &self,
        input: &[f32],
        batch: usize,
        ws: &'w mut Workspace,
        pool: Option<&SpinPool>,
    ) -> &'w [f32] {
        let mut parts = ws.rows_for(self, input, batch, pool.map_or(1, SpinPool::shares));
        match pool {
            Some(pool) if parts.len() > 1 => {
                let parts: Vec<Mutex<RowsPart>> = parts.into_iter().map(Mutex::new).collect();
                crate::denormal::run_shares(pool, &|share| {
                    if let Some(part) = parts.get(share) {
                        self.forward_part(&mut part.lock().unwrap_or_else(|e| e.into_inner()));
                    }
                });
            }
            _ => parts.iter_mut().for_each(|part| self.forward_part(part)),
        }
        ws.output()
    }

    /// The forward pass for one share of rows (see [`Workspace::rows_for`]).
    pub fn forward_part(&self, part: &mut RowsPart) {
        let rows = part.rows;
        if rows == 0 {
            return;
        }
        let last = self.layers.len() - 1;
        for (l, layer) in self.layers.iter().enumerate() {
            let (before, after) = part.acts.split_at_mut(l + 1);
            let a = &before[l][..];
            let z = &mut after[0][..];
            let w = &self.params[layer.w..layer.b];
            let b = &self.params[layer.b..layer.b + layer.fan_out];
            // A normalised layer's ReLU follows its normalisation.
            let epilogue = if l == last || layer.ln.is_some() {
                Epilogue::Bias(b)
            } else {
                Epilogue::BiasRelu(b)
            };
            if rows <= SMALL_M {
                few_rows(a, w, layer.fan_in, z, epilogue);
            } else {
                Gemm {
                    m: rows,
                    k: layer.fan_in,
                    n: layer.fan_out,
                    a,
                    rsa: layer.fan_in,
                    csa: 1,
                    b: w,
                    b_layout: BLayout::Rows,
                    epilogue,
                }
                .run(z);
            }
            if let Some(ln) = layer.ln {
                let n = layer.fan_out;
                let (gamma, beta) = self.params[ln..ln + 2 * n].split_at(n);
                let (normed, inv_std) = (&mut part.normed[l][..], &mut part.inv_std[l][..]);
                norm_relu(z, n, (gamma, beta), normed, inv_std);
            }
        }
    }

    /// Backward pass for the last [`Mlp::forward`] in `ws`: given dL/d(output)
    /// (`batch x outputs`), writes dL/d(params) into `grads` (overwriting it).
    pub fn backward(&self, d_output: &[f32], ws: &mut Workspace, grads: &mut [f32]) {
        self.backward_on(d_output, ws, grads, None);
    }

    /// [`Mlp::backward`] on `pool`'s threads: at each layer one thread
    /// computes the weight and bias gradients while another propagates the
    /// delta to the layer below (the first layer's weight gradient is split
    /// across them); a normalised layer's normalisation runs first, on this
    /// thread. The same bits.
    pub fn backward_on(
        &self,
        d_output: &[f32],
        ws: &mut Workspace,
        grads: &mut [f32],
        pool: Option<&SpinPool>,
    ) {
        assert_eq!(d_output.len(), ws.batch * self.outputs(), "d_output length");
        assert_eq!(grads.len(), self.params.len(), "grads length");
        let last = self.layers.len() - 1;
        ws.deltas[last][..d_output.len()].copy_from_slice(d_output);
        for l in (0..self.layers.len()).rev() {
            if let Some(ln) = self.layers[l].ln {
                // On this thread, rows in order: the same bits on any pool.
                let (n, batch) = (self.layers[l].fan_out, ws.batch);
                let (d_gamma, d_beta) = grads[ln..ln + 2 * n].split_at_mut(n);
                norm_backward(
                    &mut ws.deltas[l][..batch * n],
                    n,
                    &self.params[ln..ln + n],
                    (&ws.normed[l][..batch * n], &ws.inv_std[l][..batch]),
                    (d_gamma, d_beta),
                );
            }
            let step = self.layer_backward(l, ws, grads);
            match pool.filter(|p| p.shares() > 1) {
                Some(pool) => step.run_on(pool),
                None => step.run(),
            }
        }
    }

    /// The gradient of the last [`Mlp::forward`]'s loss with respect to its
    /// input: given dL/d(output) (`batch x outputs`), writes dL/d(input)
    /// (`batch x inputs`) into `d_input`, without the parameters'
    /// gradients. How an actor learns through a critic: the critic's
    /// gradient with respect to the action it was given. Rows are split
    /// across `pool`'s shares at every layer, each row computed by one
    /// share with the same operations, so the bits are the same on any pool.
    pub fn backward_input_on(
        &self,
        d_output: &[f32],
        ws: &mut Workspace,
        d_input: &mut [f32],
        pool: Option<&SpinPool>,
    ) {
        let batch = ws.batch;
        assert_eq!(d_output.len(), batch * self.outputs(), "d_output length");
        assert_eq!(d_input.len(), batch * self.inputs(), "d_input length");
        let last = self.layers.len() - 1;
        ws.deltas[last][..d_output.len()].copy_from_slice(d_output);
        for l in (0..self.layers.len()).rev() {
            let layer = self.layers[l];
            if let Some(ln) = layer.ln {
                // The parameters' share of the normalisation's gradient is
                // not wanted here: it goes to a scratch buffer.
                let n = layer.fan_out;
                let mut scratch = vec![0.0; 2 * n];
                let (d_gamma, d_beta) = scratch.split_at_mut(n);
                norm_backward(
                    &mut ws.deltas[l][..batch * n],
                    n,
                    &self.params[ln..ln + n],
                    (&ws.normed[l][..batch * n], &ws.inv_std[l][..batch]),
                    (d_gamma, d_beta),
                );
            }
            let (lower, upper) = ws.deltas.split_at_mut(l);
            let dz = &upper[0][..batch * layer.fan_out];
            let a_prev = &ws.acts[l][..batch * layer.fan_in];
            let out: &mut [f32] = match l {
                0 => d_input,
                _ => &mut lower[l - 1][..batch * layer.fan_in],
            };
            // Below the first layer is the input itself, not a ReLU.
            let gate = (l > 0).then_some(a_prev);
            run_rows(self.input_product(layer, dz, gate), layer.fan_in, out, pool);
        }
    }

    /// `dZ W^T` of `layer` (the delta it passes to its input), masked by
    /// `gate`'s ReLU (the layer's input) unless that input is the network's.
    fn input_product<'a>(
        &'a self,
        layer: Layer,
        dz: &'a [f32],
        gate: Option<&'a [f32]>,
    ) -> Gemm<'a> {
        Gemm {
            m: dz.len() / layer.fan_out,
            k: layer.fan_out,
            n: layer.fan_in,
            a: dz,
            rsa: layer.fan_out,
            csa: 1,
            b: &self.params[layer.w..layer.b],
            b_layout: BLayout::Transposed,
            epilogue: gate.map_or(Epilogue::None, Epilogue::Gate),
        }
    }

    /// Layer `l`'s step of the backward pass: its two products over the
    /// deltas of the layer above, and the slices they write.
    fn layer_backward<'a>(
        &'a self,
        l: usize,
        ws: &'a mut Workspace,
        grads: &'a mut [f32],
    ) -> LayerBackward<'a> {
        let batch = ws.batch;
        let layer = self.layers[l];
        let (lower, upper) = ws.deltas.split_at_mut(l);
        let dz = &upper[0][..batch * layer.fan_out];
        let a_prev = &ws.acts[l][..batch * layer.fan_in];
        let (gw, gb) = grads[layer.w..layer.b + layer.fan_out].split_at_mut(layer.b - layer.w);
        let weights = Gemm {
            m: layer.fan_in,
            k: batch,
            n: layer.fan_out,
            a: a_prev,
            rsa: 1,
            csa: layer.fan_in,
            b: dz,
            b_layout: BLayout::Rows,
            epilogue: Epilogue::None,
        };
        let inputs = (l > 0).then(|| self.input_product(layer, dz, Some(a_prev)));
        let dz_prev = match l {
            0 => None,
            _ => Some(&mut lower[l - 1][..batch * layer.fan_in]),
        };
        LayerBackward {
            layer,
            batch,
            a_prev,
            dz,
            weights,
            inputs,
            gw,
            gb,
            dz_prev,
        }
    }

    /// Copies another network's parameters; errors if the shapes differ.
    pub fn copy_from(&mut self, other: &Mlp) -> Result<(), NnError> {
        if self.sizes != other.sizes {
            return Err(NnError::Shape(format!(
                "cannot copy a {:?} network into a {:?} one",
                other.sizes, self.sizes
            )));
        }
        if self.layer_norm != other.layer_norm {
            return Err(NnError::Shape(format!(
                "cannot copy a network with layer_norm {} into one with layer_norm {}",
                other.layer_norm, self.layer_norm
            )));
        }
        self.params.copy_from_slice(&other.params);
        Ok(())
    }
}

/// One layer's share of [`Mlp::backward_on`], built by
/// [`Mlp::layer_backward`]: kept as one value so the one-thread and the
/// pooled paths run exactly the same products on the same slices.
struct LayerBackward<'a> {
    layer: Layer,
    batch: usize,
    /// The layer's input from the forward pass, `A_{l-1}`.
    a_prev: &'a [f32],
    /// dL/dZ of this layer.
    dz: &'a [f32],
    /// `dW = A_{l-1}^T dZ`, into `gw`.
    weights: Gemm<'a>,
    /// `dZ_{l-1} = (dZ W^T) * [A_{l-1} > 0]`, into `dz_prev`; none at the
    /// first layer, whose input is the observation.
    inputs: Option<Gemm<'a>>,
    gw: &'a mut [f32],
    gb: &'a mut [f32],
    dz_prev: Option<&'a mut [f32]>,
}

impl LayerBackward<'_> {
    /// The weight gradient, the bias gradient, then the delta below, on
    /// this thread.
    fn run(self) {
        self.weights.run(self.gw);
        bias_grad(self.gb, self.dz, self.layer.fan_out);
        if let (Some(inputs), Some(dz_prev)) = (self.inputs, self.dz_prev) {
            inputs.run(dz_prev);
        }
    }

    /// The same products split across `pool`'s shares: share `s` computes
    /// rows `I_s` of dW (all of the batch, in order) and rows `R_s` of
    /// dZ_prev (its own rows of the forward pass); share 0 also the bias
    /// gradient. Every output element is computed by one share with the
    /// same operations as in [`LayerBackward::run`], so the bits match.
    fn run_on(self, pool: &SpinPool) {
        let LayerBackward {
            layer,
            batch,
            a_prev,
            dz,
            weights,
            inputs,
            gw,
            gb,
            dz_prev,
        } = self;
        let shares = pool.shares();
        let weight_rows = split_rows(gw, layer.fan_out, layer.fan_in, shares);
        let input_rows = match dz_prev {
            Some(dz_prev) => split_rows(dz_prev, layer.fan_in, batch, shares)
                .into_iter()
                .map(Some)
                .collect(),
            None => (0..shares).map(|_| None).collect::<Vec<_>>(),
        };
        let mut gb = Some(gb);
        let work: Vec<Mutex<_>> = weight_rows
            .into_iter()
            .zip(input_rows)
            .enumerate()
            .map(|(s, (w, i))| Mutex::new((w, i, if s == 0 { gb.take() } else { None })))
            .collect();
        crate::denormal::run_shares(pool, &|share| {
            let Some(work) = work.get(share) else { return };
            let mut work = work.lock().unwrap_or_else(|e| e.into_inner());
            let ((w_rows, gw_part), input_part, gb) = &mut *work;
            if w_rows.start < w_rows.end {
                Gemm {
                    m: w_rows.len(),
                    a: &a_prev[w_rows.start..],
                    ..weights
                }
                .run(gw_part);
            }
            if let Some(gb) = gb {
                bias_grad(gb, dz, layer.fan_out);
            }
            if let (Some(inputs), Some((rows, dz_part))) = (inputs, input_part) {
                if rows.start < rows.end {
                    let gate = &a_prev[rows.start * layer.fan_in..rows.end * layer.fan_in];
                    Gemm {
                        m: rows.len(),
                        a: &dz[rows.start * layer.fan_out..rows.end * layer.fan_out],
                        epilogue: Epilogue::Gate(gate),
                        ..inputs
                    }
                    .run(dz_part);
                }
            }
        });
    }
}

/// `product` (`m` rows of `width` values into `out`) with its rows split
/// across `pool`'s shares at [`row_cut`]: each row is computed by one share
/// with the operations one thread would use.
fn run_rows(product: Gemm, width: usize, out: &mut [f32], pool: Option<&SpinPool>) {
    let Some(pool) = pool.filter(|p| p.shares() > 1) else {
        product.run(out);
        return;
    };
    let parts: Vec<Mutex<_>> = split_rows(out, width, product.m, pool.shares())
        .into_iter()
        .map(Mutex::new)
        .collect();
    crate::denormal::run_shares(pool, &|share| {
        let Some(part) = parts.get(share) else { return };
        let mut part = part.lock().unwrap_or_else(|e| e.into_inner());
        let (rows, out) = &mut *part;
        if rows.start < rows.end {
            let epilogue = match product.epilogue {
                Epilogue::Gate(g) => Epilogue::Gate(&g[rows.start * width..rows.end * width]),
                other => other,
            };
            Gemm {
                m: rows.len(),
                a: &product.a[rows.start * product.rsa..],
                epilogue,
                ..product
            }
            .run(out);
        }
    });
}

/// Up to this many rows, the forward pass skips [`Gemm`] (whose packing of
/// `B` costs more than the product itself at batch 1).
const SMALL_M: usize = 4;

/// `buf`'s first `rows` rows of `width` values, split into one part per
/// share at [`row_cut`]: `(rows of the part, its values)`.
fn split_rows(
    buf: &mut [f32],
    width: usize,
    rows: usize,
    shares: usize,
) -> Vec<(std::ops::Range<usize>, &mut [f32])> {
    let mut rest = &mut buf[..rows * width];
    (0..shares)
        .map(|s| {
            let (r0, r1) = (row_cut(rows, s, shares), row_cut(rows, s + 1, shares));
            let (part, tail) = std::mem::take(&mut rest).split_at_mut((r1 - r0) * width);
            rest = tail;
            (r0..r1, part)
        })
        .collect()
}

/// One share's rows of every layer of a [`Workspace`], for a forward pass
/// (made by [`Workspace::rows_for`], run by [`Mlp::forward_part`]):
/// `acts[0]` holds the input rows, `acts[l]` layer `l`'s output rows.
pub struct RowsPart<'w> {
    rows: usize,
    acts: Vec<&'w mut [f32]>,
    /// The rows of [`Workspace`]'s `normed` and `inv_std` (empty without
    /// layer normalisation).
    normed: Vec<&'w mut [f32]>,
    inv_std: Vec<&'w mut [f32]>,
}

/// The `1e-5` under the square root of layer normalisation (PyTorch's).
const LN_EPS: f32 = 1e-5;

/// Layer normalisation then ReLU, row by row on `z` (`n` wide), in place:
/// `z <- relu(gamma * y + beta)` with `y = (z - mean) * inv_std`,
/// `inv_std = 1 / sqrt(var + 1e-5)` (population variance); keeps `y` in
/// `normed` and `inv_std` per row for [`norm_backward`].
fn norm_relu(
    z: &mut [f32],
    n: usize,
    (gamma, beta): (&[f32], &[f32]),
    normed: &mut [f32],
    inv_std: &mut [f32],
) {
    let count = n as f32;
    let rows = z.chunks_exact_mut(n).zip(normed.chunks_exact_mut(n));
    for ((row, y), s) in rows.zip(inv_std.iter_mut()) {
        let mean = lane_sum(row) / count;
        y.iter_mut()
            .zip(row.iter())
            .for_each(|(y, &v)| *y = v - mean);
        *s = 1.0 / (lane_dot(y, y) / count + LN_EPS).sqrt();
        for (j, (v, y)) in row.iter_mut().zip(y.iter_mut()).enumerate() {
            *y *= *s;
            *v = relu(gamma[j] * *y + beta[j]);
        }
    }
}

/// The backward pass of layer normalisation over a batch: `d` (`n` wide)
/// holds dL/d(gamma y + beta) and becomes dL/dz,
/// `inv_std * (dy - mean(dy) - y * mean(dy * y))` with `dy = d * gamma`;
/// `d_gamma = sum_rows d * y` and `d_beta = sum_rows d`, the first row
/// copied and the others added in order (as the bias gradient).
fn norm_backward(
    d: &mut [f32],
    n: usize,
    gamma: &[f32],
    (normed, inv_std): (&[f32], &[f32]),
    (d_gamma, d_beta): (&mut [f32], &mut [f32]),
) {
    let count = n as f32;
    let rows = d.chunks_exact_mut(n).zip(normed.chunks_exact(n));
    for (r, ((d, y), &s)) in rows.zip(inv_std).enumerate() {
        let grads = d_gamma.iter_mut().zip(d_beta.iter_mut());
        if r == 0 {
            for ((g, b), (&d, &y)) in grads.zip(d.iter().zip(y)) {
                (*g, *b) = (d * y, d);
            }
        } else {
            for ((g, b), (&d, &y)) in grads.zip(d.iter().zip(y)) {
                (*g, *b) = (*g + d * y, *b + d);
            }
        }
        d.iter_mut().zip(gamma).for_each(|(d, &g)| *d *= g);
        let (mean, mean_y) = (lane_sum(d) / count, lane_dot(d, y) / count);
        for (d, &y) in d.iter_mut().zip(y) {
            *d = s * (*d - mean - y * mean_y);
        }
    }
}

/// Partial sums of [`lane_sum`] and [`lane_dot`].
const LANES: usize = 8;

/// `sum_j a[j]`: element `j` added into partial sum `j % 8`, in order, the
/// partial sums then added pairwise. A fixed order (the same bits on every
/// path and thread) with short dependency chains.
fn lane_sum(a: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let chunks = a.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        acc.iter_mut().zip(c).for_each(|(s, &x)| *s += x);
    }
    acc.iter_mut().zip(rest).for_each(|(s, &x)| *s += x);
    fold_lanes(acc)
}

/// `sum_j a[j] * b[j]`, in the order of [`lane_sum`].
fn lane_dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    for (l, (&x, &y)) in ra.iter().zip(rb).enumerate() {
        acc[l] += x * y;
    }
    fold_lanes(acc)
}

/// The partial sums added pairwise: `((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7))`.
fn fold_lanes(a: [f32; LANES]) -> f32 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `db = ` the column sums of `dz` (`fan_out` wide), row by row in order.
fn bias_grad(db: &mut [f32], dz: &[f32], fan_out: usize) {
    db.copy_from_slice(&dz[..fan_out]);
    for row in dz.chunks_exact(fan_out).skip(1) {
        add_assign(db, row);
    }
}

/// `acc += row`, element by element (16 lanes wide on AVX-512, 8 on AVX2).
fn add_assign(acc: &mut [f32], row: &[f32]) {
    add_assign_on(KernelPath::selected(), acc, row);
}

/// [`add_assign`] on `path`, which this CPU must support.
fn add_assign_on(path: KernelPath, acc: &mut [f32], row: &[f32]) {
    assert!(path.supported(), "the {path} kernels on a CPU without them");
    match path {
        // SAFETY: `path.supported()` (asserted above) detected AVX-512F at
        // run time; the kernel takes slices.
        #[cfg(target_arch = "x86_64")]
        KernelPath::Avx512 => unsafe { add_assign_avx512(acc, row) },
        // SAFETY: `path.supported()` detected AVX2 and FMA at run time.
        #[cfg(target_arch = "x86_64")]
        KernelPath::Avx2 => unsafe { add_assign_avx2(acc, row) },
        _ => add_assign_portable(acc, row),
    }
}

/// [`add_assign_portable`] compiled for AVX2, 8 lanes wide.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn add_assign_avx2(acc: &mut [f32], row: &[f32]) {
    add_assign_portable(acc, row);
}

/// [`add_assign_portable`] compiled for AVX-512F, 16 lanes wide.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn add_assign_avx512(acc: &mut [f32], row: &[f32]) {
    add_assign_portable(acc, row);
}

/// The sum one element at a time; inlined into the wrappers above.
#[inline(always)]
fn add_assign_portable(acc: &mut [f32], row: &[f32]) {
    acc.iter_mut().zip(row).for_each(|(g, &d)| *g += d);
}

/// The largest relative error `|numeric - analytic| / (1 + |numeric|)`
/// between `grads` and central finite differences (step 1e-2) of `loss`
/// around `net`'s parameters: the check every backward pass is tested by.
pub fn worst_gradient_error(net: &Mlp, grads: &[f32], mut loss: impl FnMut(&Mlp) -> f64) -> f64 {
    let h = 1e-2f32;
    let mut worst = 0.0f64;
    for (i, &analytic) in grads.iter().enumerate() {
        let mut plus = net.clone();
        plus.params_mut()[i] += h;
        let mut minus = net.clone();
        minus.params_mut()[i] -= h;
        let numeric = (loss(&plus) - loss(&minus)) / (2.0 * f64::from(h));
        worst = worst.max((numeric - f64::from(analytic)).abs() / (1.0 + numeric.abs()));
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::testing::{bits, values, LENGTHS};

    fn loss(net: &Mlp, x: &[f32], batch: usize, g: &[f32], ws: &mut Workspace) -> f64 {
        // L = sum_i g_i * out_i + 0.5 * sum out_i^2: exercises every output.
        let out = net.forward(x, batch, ws);
        out.iter()
            .zip(g)
            .map(|(&o, &gi)| gi as f64 * o as f64 + 0.5 * (o as f64).powi(2))
            .sum()
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let sizes = [5, 7, 6, 3];
        let mut rng = Generator::from_seed(3);
        let net = Mlp::new(&sizes, &mut rng).unwrap();
        assert_gradient_matches_finite_differences(&net, &mut rng);
    }

    /// Backprop of the test loss on a random batch of 4 rows against
    /// finite differences, for a network of 5 inputs and 3 outputs.
    fn assert_gradient_matches_finite_differences(net: &Mlp, rng: &mut Generator) {
        let batch = 4;
        let x: Vec<f32> = (0..batch * 5)
            .map(|_| rng.uniform(-2.0, 2.0) as f32)
            .collect();
        let g: Vec<f32> = (0..batch * 3)
            .map(|_| rng.uniform(-1.0, 1.0) as f32)
            .collect();
        let mut ws = Workspace::new(net.sizes(), batch);
        let out = net.forward(&x, batch, &mut ws).to_vec();
        let d_out: Vec<f32> = out.iter().zip(&g).map(|(&o, &gi)| gi + o).collect();
        let mut grads = vec![0.0; net.params().len()];
        net.backward(&d_out, &mut ws, &mut grads);

        let worst = worst_gradient_error(net, &grads, |n| loss(n, &x, batch, &g, &mut ws));
        assert!(worst < 2e-3, "worst relative gradient error {worst}");
    }

    /// A layer-normalised network with `gamma` and `beta` moved off 1 and 0.
    fn normed_net(sizes: &[usize], rng: &mut Generator) -> Mlp {
        let mut net = Mlp::with_layer_norm(sizes, true, rng).unwrap();
        for l in net.layers.clone() {
            if let Some(ln) = l.ln {
                for (k, p) in net.params[ln..ln + 2 * l.fan_out].iter_mut().enumerate() {
                    *p += rng.uniform(-0.5, 0.5) as f32 * if k < l.fan_out { 1.0 } else { 0.5 };
                }
            }
        }
        net
    }

    #[test]
    fn layer_norm_gradient_matches_finite_differences() {
        let sizes = [5, 7, 6, 3];
        let mut rng = Generator::from_seed(3);
        let net = normed_net(&sizes, &mut rng);
        assert_eq!(
            net.params().len(),
            5 * 7 + 7 * 3 + 7 * 6 + 6 * 3 + 6 * 3 + 3
        );
        assert_gradient_matches_finite_differences(&net, &mut rng);
    }

    #[test]
    fn layer_norm_forward_matches_naive_loops() {
        let sizes = [3, 4, 2];
        let mut rng = Generator::from_seed(9);
        let net = normed_net(&sizes, &mut rng);
        let x = [0.5f32, -1.0, 2.0, 1.5, 0.25, -0.75];
        let mut ws = Workspace::new(&sizes, 2);
        let out = net.forward(&x, 2, &mut ws).to_vec();
        let p: Vec<f64> = net.params().iter().map(|&v| f64::from(v)).collect();
        let (gamma, beta, w2, b2) = (16, 20, 24, 32);
        for r in 0..2 {
            let z: Vec<f64> = (0..4)
                .map(|j| {
                    p[12 + j]
                        + (0..3)
                            .map(|i| f64::from(x[r * 3 + i]) * p[i * 4 + j])
                            .sum::<f64>()
                })
                .collect();
            let mean = z.iter().sum::<f64>() / 4.0;
            let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 4.0;
            let h: Vec<f64> = (0..4)
                .map(|j| {
                    (p[gamma + j] * (z[j] - mean) / (var + 1e-5).sqrt() + p[beta + j]).max(0.0)
                })
                .collect();
            for k in 0..2 {
                let q = p[b2 + k] + (0..4).map(|j| h[j] * p[w2 + j * 2 + k]).sum::<f64>();
                assert!(
                    (q - f64::from(out[r * 2 + k])).abs() < 1e-5,
                    "{q} vs {}",
                    out[r * 2 + k]
                );
            }
        }
    }

    /// The products under layer normalisation on every path this CPU runs,
    /// then the normalisation (forward and backward), against the portable
    /// path, whole and in two row ranges (as on two threads).
    #[test]
    fn layer_norm_every_path_same_bits() {
        let mut rng = Generator::from_seed(21);
        for (m, k, n) in [
            (64, 8, 256),
            (64, 256, 128),
            (37, 128, 64),
            (1024, 64, 33),
            (3, 7, 9),
        ] {
            let a = values(&mut rng, m * k);
            let w = values(&mut rng, k * n);
            let (bias, gamma, beta) = (
                values(&mut rng, n),
                values(&mut rng, n),
                values(&mut rng, n),
            );
            let d_above = values(&mut rng, m * n);
            let run = |path: KernelPath, rows: std::ops::Range<usize>| {
                let m = rows.len();
                let mut z = vec![f32::NAN; m * n];
                Gemm {
                    m,
                    k,
                    n,
                    a: &a[rows.start * k..],
                    rsa: k,
                    csa: 1,
                    b: &w,
                    b_layout: BLayout::Rows,
                    epilogue: Epilogue::Bias(&bias),
                }
                .run_on(path, &mut z);
                let (mut y, mut s) = (vec![f32::NAN; m * n], vec![f32::NAN; m]);
                norm_relu(&mut z, n, (&gamma, &beta), &mut y, &mut s);
                let mut d = d_above[rows.start * n..rows.end * n].to_vec();
                let (mut dg, mut db) = (vec![f32::NAN; n], vec![f32::NAN; n]);
                norm_backward(&mut d, n, &gamma, (&y, &s), (&mut dg, &mut db));
                [z, y, s, d, dg, db]
            };
            let want = run(KernelPath::Portable, 0..m);
            let cut = row_cut(m, 1, 2);
            for path in KernelPath::available() {
                let got = run(path, 0..m);
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(bits(g), bits(w), "{path}: m={m} k={k} n={n}");
                }
                if cut == 0 || cut == m {
                    continue;
                }
                let (top, bottom) = (run(path, 0..cut), run(path, cut..m));
                for part in 0..4 {
                    let joined = [&top[part][..], &bottom[part][..]].concat();
                    assert_eq!(
                        bits(&joined),
                        bits(&want[part]),
                        "{path}: m={m} in two row ranges"
                    );
                }
            }
        }
    }

    #[test]
    fn layer_norm_tensors_follow_the_parameters() {
        let net = Mlp::zeros_with_layer_norm(&[8, 6, 5, 4], true).unwrap();
        let names: Vec<(String, Vec<usize>)> =
            net.tensors().into_iter().map(|(n, s, _)| (n, s)).collect();
        let want = [
            ("layers.0.weight", vec![8, 6]),
            ("layers.0.bias", vec![6]),
            ("layers.0.ln.weight", vec![6]),
            ("layers.0.ln.bias", vec![6]),
            ("layers.1.weight", vec![6, 5]),
            ("layers.1.bias", vec![5]),
            ("layers.1.ln.weight", vec![5]),
            ("layers.1.ln.bias", vec![5]),
            ("layers.2.weight", vec![5, 4]),
            ("layers.2.bias", vec![4]),
        ];
        assert_eq!(names, want.map(|(n, s)| (n.to_string(), s)));
        let total: usize = net.tensors().iter().map(|(_, _, v)| v.len()).sum();
        assert_eq!(total, net.params().len());
        let mut rng = Generator::from_seed(1);
        let plain = Mlp::new(&[8, 6, 5, 4], &mut rng).unwrap();
        let mut rng = Generator::from_seed(1);
        let normed = Mlp::with_layer_norm(&[8, 6, 5, 4], true, &mut rng).unwrap();
        for ((_, _, p), (name, _, q)) in plain
            .tensors()
            .iter()
            .zip(normed.tensors().iter().filter(|t| !t.0.contains(".ln.")))
        {
            assert_eq!(
                p, q,
                "{name}: the same draws as without layer normalisation"
            );
        }
        assert!(normed.tensors()[2].2.iter().all(|&g| g == 1.0));
        assert!(normed.tensors()[3].2.iter().all(|&b| b == 0.0));
    }

    #[test]
    fn forward_matches_naive_loops() {
        let sizes = [3, 4, 2];
        let mut rng = Generator::from_seed(9);
        let net = Mlp::new(&sizes, &mut rng).unwrap();
        let x = [0.5f32, -1.0, 2.0, 1.5, 0.25, -0.75];
        let mut ws = Workspace::new(&sizes, 2);
        let out = net.forward(&x, 2, &mut ws).to_vec();
        let p = net.params();
        for r in 0..2 {
            let mut h = [0.0f32; 4];
            for (j, hj) in h.iter_mut().enumerate() {
                let mut z = p[12 + j];
                for i in 0..3 {
                    z += x[r * 3 + i] * p[i * 4 + j];
                }
                *hj = z.max(0.0);
            }
            for k in 0..2 {
                let mut z = p[16 + 8 + k];
                for (j, hj) in h.iter().enumerate() {
                    z += hj * p[16 + j * 2 + k];
                }
                assert!((z - out[r * 2 + k]).abs() < 1e-5);
            }
        }
    }

    /// The bias gradient's sums on every path this CPU runs against the
    /// portable implementation.
    #[test]
    fn add_assign_every_path_same_bits() {
        let mut rng = Generator::from_seed(13);
        for n in LENGTHS {
            let row = values(&mut rng, n);
            let acc0 = values(&mut rng, n);
            let mut want = acc0.clone();
            add_assign_portable(&mut want, &row);
            for path in KernelPath::available() {
                let mut got = acc0.clone();
                add_assign_on(path, &mut got, &row);
                assert_eq!(bits(&got), bits(&want), "{path}: n={n}");
            }
        }
    }

    /// The gradient with respect to the input (how an actor learns
    /// through a critic) against central differences, with and without
    /// layer normalisation, and the same bits on a pool of two threads.
    #[test]
    fn input_gradient_matches_finite_differences_and_any_pool() {
        let mut rng = Generator::from_seed(11);
        let batch = 160;
        let plain = Mlp::new(&[5, 24, 16, 3], &mut rng).unwrap();
        let normed = normed_net(&[5, 24, 16, 3], &mut rng);
        let pool = SpinPool::new("test", 1);
        for net in [plain, normed] {
            let x: Vec<f32> = (0..batch * 5)
                .map(|_| rng.uniform(-2.0, 2.0) as f32)
                .collect();
            let g: Vec<f32> = (0..batch * 3)
                .map(|_| rng.uniform(-1.0, 1.0) as f32)
                .collect();
            let mut ws = Workspace::new(net.sizes(), batch);
            let mut d_input = vec![0.0; batch * 5];
            net.forward(&x, batch, &mut ws);
            net.backward_input_on(&g, &mut ws, &mut d_input, None);
            let mut pooled = vec![0.0; batch * 5];
            net.forward_on(&x, batch, &mut ws, Some(&pool));
            net.backward_input_on(&g, &mut ws, &mut pooled, Some(&pool));
            assert_eq!(bits(&d_input), bits(&pooled), "two threads, other bits");
            // L = sum g * out; its derivative in a few inputs of rows 0 and 7.
            let loss = |x: &[f32], ws: &mut Workspace| -> f64 {
                let out = net.forward(x, batch, ws);
                out.iter()
                    .zip(&g)
                    .map(|(&o, &gi)| f64::from(o) * f64::from(gi))
                    .sum()
            };
            for k in [0, 3, 7 * 5 + 1, 7 * 5 + 4] {
                let h = 1e-2f32;
                let (mut plus, mut minus) = (x.clone(), x.clone());
                plus[k] += h;
                minus[k] -= h;
                let numeric = (loss(&plus, &mut ws) - loss(&minus, &mut ws)) / (2.0 * f64::from(h));
                let err = (numeric - f64::from(d_input[k])).abs() / (1.0 + numeric.abs());
                assert!(err < 2e-3, "input {k}: {numeric} vs {}", d_input[k]);
            }
        }
    }

    #[test]
    fn rejects_degenerate_shapes() {
        assert!(Mlp::zeros(&[8]).is_err());
        assert!(Mlp::zeros(&[8, 0, 4]).is_err());
        assert_eq!(
            Mlp::zeros(&[8, 256, 128, 64, 4]).unwrap().params().len(),
            43_716
        );
    }
}
