//! The network code both agent families use: a small hand-written CPU MLP
//! with manual backprop, Adam, and the matrix products under them.
//!
//! * [`Mlp`]: fully connected ReLU network, optionally layer-normalised,
//!   parameters in one flat slice, forward and backward into a preallocated
//!   [`Workspace`], on one thread or split across a `lunarlab_pool` pool
//!   with the same bits ([`Workspace::rows_for`] and [`Mlp::forward_part`]
//!   let a caller run several forward passes in the same shares).
//! * [`Adam`] (PyTorch's arithmetic order), [`soft_update`] and
//!   [`soft_update_on`].
//! * The matrix products, with bias, ReLU and the ReLU mask fused in: our own
//!   AVX-512 and AVX2 + FMA kernels, and `matrixmultiply`'s sgemm as the
//!   portable path. [`KernelPath`] says which path runs, chosen once per
//!   process (`LUNARLAB_KERNELS` forces one). Every path computes the same
//!   bits as the portable one; the tests check each kernel on every path
//!   the CPU runs against it.
//! * [`FlushDenormals`]: flush-to-zero while the network computes, and
//!   [`run_shares`], which carries it onto a pool's threads.
//! * [`tensor_file`]: safetensors files written canonically and
//!   atomically, read back with every tensor checked.
//! * [`fma_peak`]: one core's measured FMA peak, which the benchmarks
//!   report their update's GFLOP/s against.
//! * [`NnError`]: a network of the wrong shape, a kernel path this CPU
//!   cannot run, a file that cannot be used.
//!
//! ```
//! use lunarlab_nn::{Adam, Mlp, Workspace};
//! use lunarlab_rng::Generator;
//! let net = Mlp::new(&[8, 64, 4], &mut Generator::from_seed(0))?;
//! let mut ws = Workspace::new(net.sizes(), 2);
//! let out = net.forward(&[0.0; 16], 2, &mut ws).to_vec();
//! let mut grads = vec![0.0; net.params().len()];
//! net.backward(&out, &mut ws, &mut grads);
//! let mut adam = Adam::new(grads.len(), 1e-3);
//! let mut params = net.params().to_vec();
//! adam.step(&mut params, &grads);
//! # Ok::<(), lunarlab_nn::NnError>(())
//! ```

#![warn(missing_docs)]
// The kernels are unsafe (target features, raw pointers into tiles): every
// unsafe operation sits in its own block with the reason it holds.
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

mod denormal;
mod error;
mod gemm;
mod kernels;
mod mlp;
mod optim;
mod peak;
pub mod tensor_file;

pub use denormal::{run_shares, FlushDenormals};
pub use error::NnError;
pub use kernels::{KernelPath, KERNELS_VAR};
pub use mlp::{worst_gradient_error, Mlp, RowsPart, Workspace};
pub use optim::{soft_update, soft_update_on, Adam};
pub use peak::{fma_peak, FmaPeak};
