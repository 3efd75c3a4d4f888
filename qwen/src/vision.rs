//! The Qwen2.5-VL vision tower: patch embedding, 2-D rotary embedding,
//! window attention (full attention in the blocks the config names),
//! RMSNorm, SwiGLU MLP, and the patch merger (exact-erf GELU).
//!
//! Tensor names follow the checkpoint (`patch_embed.proj.weight`,
//! `blocks.N.attn.qkv`, `merger.mlp.0`, ...), relative to the tower's prefix.

use candle_core::{DType, Device, Module, Tensor};
use candle_nn::Linear;

use crate::config::VisionConfig;
use crate::error::{QwenError, Result};
use crate::text::rope;
use crate::weights::{RmsNorm, Weights};

struct VisionAttention {
    qkv: Linear,
    proj: Linear,
    num_heads: usize,
    head_dim: usize,
}

impl VisionAttention {
    fn load(w: &Weights<'_>, cfg: &VisionConfig) -> Result<VisionAttention> {
        let h = cfg.hidden_size;
        Ok(VisionAttention {
            qkv: w.pp("qkv").linear(h, 3 * h, true)?,
            proj: w.pp("proj").linear(h, h, true)?,
            num_heads: cfg.num_heads,
            head_dim: cfg.head_dim(),
        })
    }

    /// `xs`: `(seq, hidden)`; `segments`: `[start, end)` ranges attending
    /// among themselves, in order and covering `seq`; `cos`/`sin`:
    /// `(seq, head_dim / 2)` in f32.
    fn forward(
        &self,
        xs: &Tensor,
        segments: &[(usize, usize)],
        cos: &Tensor,
        sin: &Tensor,
    ) -> Result<Tensor> {
        let (seq, hidden) = xs.dims2()?;
        let dtype = xs.dtype();
        // (3, heads, seq, head_dim) in one copy.
        let qkv = self
            .qkv
            .forward(xs)?
            .reshape((seq, 3, self.num_heads, self.head_dim))?
            .permute((1, 2, 0, 3))?
            .contiguous()?;
        let rotate = |t: Tensor| -> Result<Tensor> {
            let t = t.unsqueeze(0)?.to_dtype(DType::F32)?;
            Ok(rope(&t, cos, sin)?.squeeze(0)?.to_dtype(dtype)?)
        };
        // (heads, seq, head_dim)
        let q = rotate(qkv.get(0)?)?;
        let k = rotate(qkv.get(1)?)?;
        let v = qkv.get(2)?;
        let scale = (self.head_dim as f64).powf(-0.5);
        // Consecutive segments of one length (all the full windows of an
        // image, its frames) go through one batched matmul.
        let mut outs = Vec::new();
        let mut i = 0;
        while i < segments.len() {
            let (start, end) = segments[i];
            let len = end - start;
            let mut n = 1;
            while i + n < segments.len() && segments[i + n] == (end + (n - 1) * len, end + n * len)
            {
                n += 1;
            }
            let part = |t: &Tensor| -> Result<Tensor> {
                Ok(t.narrow(1, start, n * len)?
                    .reshape((self.num_heads, n, len, self.head_dim))?)
            };
            let (qs, ks, vs) = (part(&q)?, part(&k)?, part(&v)?);
            let scores = (qs.matmul(&ks.t()?)? * scale)?;
            let probs = if dtype == DType::F32 {
                candle_nn::ops::softmax_last_dim(&scores)?
            } else {
                candle_nn::ops::softmax_last_dim(&scores.to_dtype(DType::F32)?)?.to_dtype(dtype)?
            };
            outs.push(
                probs
                    .matmul(&vs)?
                    .reshape((self.num_heads, n * len, self.head_dim))?,
            );
            i += n;
        }
        let out = if outs.len() == 1 {
            outs.remove(0)
        } else {
            Tensor::cat(&outs, 1)?
        };
        if out.dim(1)? != seq {
            return Err(QwenError::Image(format!(
                "attention segments cover {} of {seq} patches",
                out.dim(1)?
            )));
        }
        let out = out.transpose(0, 1)?.reshape((seq, hidden))?;
        Ok(self.proj.forward(&out)?)
    }
}

/// The SwiGLU MLP of the vision blocks (with biases) and the text layers
/// (without).
pub(crate) struct Mlp {
    gate: Linear,
    up: Linear,
    down: Linear,
}

impl Mlp {
    pub(crate) fn load(w: &Weights<'_>, dim: usize, inner: usize, bias: bool) -> Result<Mlp> {
        Ok(Mlp {
            gate: w.pp("gate_proj").linear(dim, inner, bias)?,
            up: w.pp("up_proj").linear(dim, inner, bias)?,
            down: w.pp("down_proj").linear(inner, dim, bias)?,
        })
    }

    pub(crate) fn forward(&self, xs: &Tensor) -> Result<Tensor> {
        let gate = candle_nn::ops::silu(&self.gate.forward(xs)?)?;
        Ok(self.down.forward(&(gate * self.up.forward(xs)?)?)?)
    }
}

struct VisionBlock {
    norm1: RmsNorm,
    norm2: RmsNorm,
    attn: VisionAttention,
    mlp: Mlp,
}

impl VisionBlock {
    fn load(w: &Weights<'_>, cfg: &VisionConfig) -> Result<VisionBlock> {
        Ok(VisionBlock {
            norm1: RmsNorm::load(&w.pp("norm1"), cfg.hidden_size, 1e-6)?,
            norm2: RmsNorm::load(&w.pp("norm2"), cfg.hidden_size, 1e-6)?,
            attn: VisionAttention::load(&w.pp("attn"), cfg)?,
            mlp: Mlp::load(&w.pp("mlp"), cfg.hidden_size, cfg.intermediate_size, true)?,
        })
    }

    fn forward(
        &self,
        xs: &Tensor,
        segments: &[(usize, usize)],
        cos: &Tensor,
        sin: &Tensor,
    ) -> Result<Tensor> {
        let xs = (xs
            + self
                .attn
                .forward(&self.norm1.forward(xs)?, segments, cos, sin)?)?;
        Ok((&xs + self.mlp.forward(&self.norm2.forward(&xs)?)?)?)
    }
}

struct PatchMerger {
    ln_q: RmsNorm,
    fc1: Linear,
    fc2: Linear,
    group: usize,
}

impl PatchMerger {
    fn load(w: &Weights<'_>, cfg: &VisionConfig) -> Result<PatchMerger> {
        let group = cfg.hidden_size * cfg.spatial_merge_size * cfg.spatial_merge_size;
        Ok(PatchMerger {
            ln_q: RmsNorm::load(&w.pp("ln_q"), cfg.hidden_size, 1e-6)?,
            fc1: w.pp("mlp.0").linear(group, group, true)?,
            fc2: w.pp("mlp.2").linear(group, cfg.out_hidden_size, true)?,
            group,
        })
    }

    fn forward(&self, xs: &Tensor) -> Result<Tensor> {
        let xs = self.ln_q.forward(xs)?;
        let rows = xs.elem_count() / self.group;
        let xs = xs.reshape((rows, self.group))?;
        let xs = self.fc1.forward(&xs)?.gelu_erf()?;
        Ok(self.fc2.forward(&xs)?)
    }
}

/// The vision tower.
pub struct VisionModel {
    patch_embed: Tensor,
    blocks: Vec<VisionBlock>,
    merger: PatchMerger,
    cfg: VisionConfig,
    inv_freq: Vec<f32>,
}

/// Where the patches of a batch go: the window order and attention segments.
struct Layout {
    /// Merge-group indices in window order.
    window_index: Vec<u32>,
    /// Patch ranges of each window, in window order.
    windows: Vec<(usize, usize)>,
    /// Patch ranges of each frame (full attention), in window order.
    frames: Vec<(usize, usize)>,
    /// Per patch (original order): row and column in its image.
    positions: Vec<(usize, usize)>,
}

impl VisionModel {
    /// Loads the tower from `w` (the `visual` prefix of a checkpoint).
    pub fn load(w: &Weights<'_>, cfg: &VisionConfig) -> Result<VisionModel> {
        let (p, t) = (cfg.patch_size, cfg.temporal_patch_size);
        let patch_embed = w
            .pp("patch_embed.proj")
            .get(&[cfg.hidden_size, cfg.in_channels, t, p, p], "weight")?;
        let patch_embed = patch_embed.reshape((cfg.hidden_size, cfg.in_channels * t * p * p))?;
        let blocks = (0..cfg.depth)
            .map(|i| VisionBlock::load(&w.pp(format!("blocks.{i}")), cfg))
            .collect::<Result<Vec<_>>>()?;
        let merger = PatchMerger::load(&w.pp("merger"), cfg)?;
        // The rotary embedding covers half a head: a quarter for rows, a
        // quarter for columns.
        let dim = cfg.head_dim() / 2;
        let theta = cfg.rope_theta as f32;
        let inv_freq = (0..dim)
            .step_by(2)
            .map(|i| 1.0 / theta.powf(i as f32 / dim as f32))
            .collect();
        Ok(VisionModel {
            patch_embed,
            blocks,
            merger,
            cfg: cfg.clone(),
            inv_freq,
        })
    }

    /// The config the tower was loaded with.
    pub fn config(&self) -> &VisionConfig {
        &self.cfg
    }

    fn layout(&self, grids: &[[usize; 3]]) -> Result<Layout> {
        let m = self.cfg.spatial_merge_size;
        let unit = m * m;
        let ws = self.cfg.window_size / m / self.cfg.patch_size;
        let mut window_index = Vec::new();
        let mut windows = Vec::new();
        let mut frames = Vec::new();
        let mut positions = Vec::new();
        let mut offset = 0usize; // merge groups before this image
        let mut cursor = 0usize; // patches placed so far (window order)
        for &[gt, gh, gw] in grids {
            if gh % m != 0 || gw % m != 0 || gt == 0 {
                return Err(QwenError::Image(format!(
                    "patch grid {gt}×{gh}×{gw} is not a multiple of the merge size {m}"
                )));
            }
            let (lh, lw) = (gh / m, gw / m);
            for f in 0..gt {
                let frame_start = cursor;
                for wy in 0..lh.div_ceil(ws) {
                    for wx in 0..lw.div_ceil(ws) {
                        let start = cursor;
                        for y in wy * ws..((wy + 1) * ws).min(lh) {
                            for x in wx * ws..((wx + 1) * ws).min(lw) {
                                let idx = offset + f * lh * lw + y * lw + x;
                                window_index
                                    .push(u32::try_from(idx).map_err(|_| {
                                        QwenError::Image("too many patches".into())
                                    })?);
                                cursor += unit;
                            }
                        }
                        windows.push((start, cursor));
                    }
                }
                frames.push((frame_start, cursor));
                for by in 0..lh {
                    for bx in 0..lw {
                        for my in 0..m {
                            for mx in 0..m {
                                positions.push((by * m + my, bx * m + mx));
                            }
                        }
                    }
                }
            }
            offset += gt * lh * lw;
        }
        Ok(Layout {
            window_index,
            windows,
            frames,
            positions,
        })
    }

    /// Runs the tower: `pixel_values` `(patches, channels·temporal·patch²)`
    /// for images with patch grids `grids`; returns one row of
    /// `out_hidden_size` per merge group, images in order.
    pub fn forward(&self, pixel_values: &Tensor, grids: &[[usize; 3]]) -> Result<Tensor> {
        let device = pixel_values.device().clone();
        let dtype = self.patch_embed.dtype();
        let (seq, patch_len) = pixel_values.dims2()?;
        let expected_len = self.patch_embed.dim(1)?;
        let expected_seq: usize = grids.iter().map(|g| g.iter().product::<usize>()).sum();
        if patch_len != expected_len || seq != expected_seq {
            return Err(QwenError::Image(format!(
                "pixel values are {seq}×{patch_len}, the grids {grids:?} need {expected_seq}×{expected_len}"
            )));
        }
        let layout = self.layout(grids)?;
        let unit = self.cfg.spatial_merge_size * self.cfg.spatial_merge_size;
        let xs = pixel_values
            .to_dtype(dtype)?
            .matmul(&self.patch_embed.t()?)?;
        let hidden = self.cfg.hidden_size;
        let groups = seq / unit;
        let order = Tensor::from_vec(layout.window_index.clone(), groups, &device)?;
        let xs = xs
            .reshape((groups, unit, hidden))?
            .index_select(&order, 0)?
            .reshape((seq, hidden))?;
        let (cos, sin) = self.rotary(&layout, &device)?;
        let mut xs = xs;
        for (i, block) in self.blocks.iter().enumerate() {
            let segments = if self.cfg.fullatt_block_indexes.contains(&i) {
                &layout.frames
            } else {
                &layout.windows
            };
            xs = block.forward(&xs, segments, &cos, &sin)?;
        }
        let merged = self.merger.forward(&xs)?;
        let mut reverse = vec![0u32; groups];
        for (pos, &g) in layout.window_index.iter().enumerate() {
            reverse[g as usize] = pos as u32;
        }
        let reverse = Tensor::from_vec(reverse, groups, &device)?;
        Ok(merged.index_select(&reverse, 0)?)
    }

    /// cos and sin of the 2-D rotary angles, `(seq, head_dim / 2)` (the
    /// second half of a head uses the same angles), in window order.
    fn rotary(&self, layout: &Layout, device: &Device) -> Result<(Tensor, Tensor)> {
        let unit = self.cfg.spatial_merge_size * self.cfg.spatial_merge_size;
        let q = self.inv_freq.len();
        let seq = layout.positions.len();
        let mut cos = Vec::with_capacity(seq * 2 * q);
        let mut sin = Vec::with_capacity(seq * 2 * q);
        let mut angles = vec![0f32; 2 * q];
        for &g in &layout.window_index {
            for u in 0..unit {
                let (row, col) = layout.positions[g as usize * unit + u];
                for (k, f) in self.inv_freq.iter().enumerate() {
                    angles[k] = row as f32 * f;
                    angles[q + k] = col as f32 * f;
                }
                cos.extend(angles.iter().map(|a| a.cos()));
                sin.extend(angles.iter().map(|a| a.sin()));
            }
        }
        Ok((
            Tensor::from_vec(cos, (seq, 2 * q), device)?,
            Tensor::from_vec(sin, (seq, 2 * q), device)?,
        ))
    }
}
