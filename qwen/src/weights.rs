//! Checked tensor loading: a missing tensor or a wrong shape is an error
//! naming the tensor, never a panic or a bare candle message.

use candle_core::Tensor;
use candle_nn::{Linear, VarBuilder};

use crate::error::{QwenError, Result};

/// A `VarBuilder` whose look-ups report the full tensor name.
#[derive(Clone)]
pub struct Weights<'a> {
    vb: VarBuilder<'a>,
}

impl<'a> Weights<'a> {
    /// Wraps a var builder.
    pub fn new(vb: VarBuilder<'a>) -> Weights<'a> {
        Weights { vb }
    }

    /// The weights under `prefix.`.
    pub fn pp(&self, prefix: impl ToString) -> Weights<'a> {
        Weights {
            vb: self.vb.pp(prefix),
        }
    }

    /// The underlying var builder.
    pub fn vb(&self) -> &VarBuilder<'a> {
        &self.vb
    }

    fn full_name(&self, name: &str) -> String {
        let prefix = self.vb.prefix();
        if prefix.is_empty() {
            name.to_string()
        } else {
            format!("{prefix}.{name}")
        }
    }

    /// Whether the tensor exists.
    pub fn contains(&self, name: &str) -> bool {
        self.vb.contains_tensor(name)
    }

    /// The tensor `name`, which must have `shape`.
    pub fn get(&self, shape: &[usize], name: &str) -> Result<Tensor> {
        let full = self.full_name(name);
        if !self.vb.contains_tensor(name) {
            return Err(QwenError::MissingTensor { name: full });
        }
        let t = self.vb.get_unchecked(name).map_err(|e| QwenError::Io {
            path: full.clone(),
            message: e.to_string(),
        })?;
        if t.dims() != shape {
            return Err(QwenError::WrongShape {
                name: full,
                expected: shape.to_vec(),
                found: t.dims().to_vec(),
            });
        }
        Ok(t)
    }

    /// A linear layer `in → out` (`weight` is `[out, in]`), with a bias or not.
    pub fn linear(&self, in_dim: usize, out_dim: usize, bias: bool) -> Result<Linear> {
        let w = self.get(&[out_dim, in_dim], "weight")?;
        let b = if bias {
            Some(self.get(&[out_dim], "bias")?)
        } else {
            None
        };
        Ok(Linear::new(w, b))
    }
}

/// An RMSNorm computed in f32 whatever the weight type, as the reference does.
#[derive(Debug, Clone)]
pub struct RmsNorm {
    weight: Tensor,
    eps: f64,
}

impl RmsNorm {
    /// Loads `weight` of `[size]`.
    pub fn load(w: &Weights<'_>, size: usize, eps: f64) -> Result<RmsNorm> {
        Ok(RmsNorm {
            weight: w.get(&[size], "weight")?,
            eps,
        })
    }

    /// Normalizes over the last dimension.
    pub fn forward(&self, xs: &Tensor) -> Result<Tensor> {
        let dtype = xs.dtype();
        if dtype == candle_core::DType::F32 && self.weight.dtype() == dtype {
            // candle's fused kernel: one pass, the same arithmetic in f32.
            return Ok(candle_nn::ops::rms_norm(
                &xs.contiguous()?,
                &self.weight,
                self.eps as f32,
            )?);
        }
        let x = xs.to_dtype(candle_core::DType::F32)?;
        let var = x.sqr()?.mean_keepdim(candle_core::D::Minus1)?;
        let x = x.broadcast_div(&(var + self.eps)?.sqrt()?)?;
        Ok(x.to_dtype(dtype)?.broadcast_mul(&self.weight)?)
    }
}
