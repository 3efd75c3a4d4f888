//! The Qwen2 text decoder of Qwen2.5-VL: RMSNorm, grouped-query attention
//! with the multimodal rotary embedding (temporal/height/width sections),
//! SwiGLU MLP, a KV cache.
//!
//! Tensor names follow the checkpoint (`embed_tokens`, `layers.N.self_attn.q_proj`,
//! `norm`), relative to the decoder's prefix; the output head is loaded by
//! the caller (it sits outside the decoder in checkpoints).

use candle_core::{DType, Device, Module, Tensor};
use candle_nn::Linear;

use crate::config::TextConfig;
use crate::error::{QwenError, Result};
use crate::vision::Mlp;
use crate::weights::{RmsNorm, Weights};

/// Rotary positions of one token: temporal, height, width.
pub type Position = [i64; 3];

struct Attention {
    q: Linear,
    k: Linear,
    v: Linear,
    o: Linear,
    heads: usize,
    kv_heads: usize,
    head_dim: usize,
}

impl Attention {
    fn load(w: &Weights<'_>, cfg: &TextConfig) -> Result<Attention> {
        let (h, hd) = (cfg.hidden_size, cfg.head_dim());
        Ok(Attention {
            q: w.pp("q_proj")
                .linear(h, cfg.num_attention_heads * hd, true)?,
            k: w.pp("k_proj")
                .linear(h, cfg.num_key_value_heads * hd, true)?,
            v: w.pp("v_proj")
                .linear(h, cfg.num_key_value_heads * hd, true)?,
            o: w.pp("o_proj")
                .linear(cfg.num_attention_heads * hd, h, false)?,
            heads: cfg.num_attention_heads,
            kv_heads: cfg.num_key_value_heads,
            head_dim: hd,
        })
    }

    /// `xs`: `(1, seq, hidden)`; `cos`/`sin`: `(seq, head_dim / 2)`;
    /// `mask`: `(seq, past + seq)` or none. Keys and values are computed
    /// (and cached) for all `seq` tokens, queries and the output only for
    /// the last `keep`: `(1, keep, hidden)`.
    fn forward(
        &self,
        xs: &Tensor,
        cos: &Tensor,
        sin: &Tensor,
        mask: Option<&Tensor>,
        cache: &mut Option<(Tensor, Tensor)>,
        keep: usize,
    ) -> Result<Tensor> {
        let (b, seq, _) = xs.dims3()?;
        let heads = |t: Tensor, n: usize| -> Result<Tensor> {
            let rows = t.dim(1)?;
            Ok(t.reshape((b, rows, n, self.head_dim))?
                .transpose(1, 2)?
                .contiguous()?)
        };
        let first = seq - keep;
        let xq = if keep == seq {
            xs.clone()
        } else {
            xs.narrow(1, first, keep)?
        };
        let q = heads(self.q.forward(&xq)?, self.heads)?;
        let k = heads(self.k.forward(xs)?, self.kv_heads)?;
        let v = heads(self.v.forward(xs)?, self.kv_heads)?;
        let q = rope(
            &q,
            &cos.narrow(0, first, keep)?,
            &sin.narrow(0, first, keep)?,
        )?;
        let k = rope(&k, cos, sin)?;
        let (k, v) = match cache.take() {
            None => (k, v),
            Some((pk, pv)) => (Tensor::cat(&[&pk, &k], 2)?, Tensor::cat(&[&pv, &v], 2)?),
        };
        *cache = Some((k.clone(), v.clone()));
        let rep = self.heads / self.kv_heads;
        let k = repeat_kv(&k, rep)?;
        let v = repeat_kv(&v, rep)?;
        let scale = (self.head_dim as f64).powf(-0.5);
        let mut scores = (q.matmul(&k.t()?)? * scale)?;
        if let Some(mask) = mask {
            scores = scores.broadcast_add(&mask.narrow(0, first, keep)?)?;
        }
        let dtype = scores.dtype();
        let probs = if dtype == DType::F32 {
            candle_nn::ops::softmax_last_dim(&scores)?
        } else {
            candle_nn::ops::softmax_last_dim(&scores.to_dtype(DType::F32)?)?.to_dtype(dtype)?
        };
        let out =
            probs
                .matmul(&v)?
                .transpose(1, 2)?
                .reshape((b, keep, self.heads * self.head_dim))?;
        Ok(self.o.forward(&out)?)
    }
}

/// The rotary embedding in the reference's "rotate half" convention on
/// `(1, heads, seq, head_dim)`, with `cos`/`sin` `(seq, head_dim / 2)`: candle's
/// fused kernel (it needs a contiguous input and tables of the input's type).
pub(crate) fn rope(x: &Tensor, cos: &Tensor, sin: &Tensor) -> Result<Tensor> {
    let x = x.contiguous()?;
    Ok(candle_nn::rotary_emb::rope(
        &x,
        &cos.contiguous()?,
        &sin.contiguous()?,
    )?)
}

fn repeat_kv(x: &Tensor, rep: usize) -> Result<Tensor> {
    if rep == 1 {
        return Ok(x.clone());
    }
    let (b, kv, s, d) = x.dims4()?;
    Ok(x.unsqueeze(2)?
        .broadcast_as((b, kv, rep, s, d))?
        .reshape((b, kv * rep, s, d))?)
}

struct Layer {
    input_norm: RmsNorm,
    attn: Attention,
    post_norm: RmsNorm,
    mlp: Mlp,
}

impl Layer {
    fn load(w: &Weights<'_>, cfg: &TextConfig) -> Result<Layer> {
        Ok(Layer {
            input_norm: RmsNorm::load(&w.pp("input_layernorm"), cfg.hidden_size, cfg.rms_norm_eps)?,
            attn: Attention::load(&w.pp("self_attn"), cfg)?,
            post_norm: RmsNorm::load(
                &w.pp("post_attention_layernorm"),
                cfg.hidden_size,
                cfg.rms_norm_eps,
            )?,
            mlp: Mlp::load(&w.pp("mlp"), cfg.hidden_size, cfg.intermediate_size, false)?,
        })
    }
}

/// The keys and values of the tokens seen so far, per layer.
#[derive(Debug, Clone, Default)]
pub struct KvCache {
    layers: Vec<Option<(Tensor, Tensor)>>,
    len: usize,
}

impl KvCache {
    /// An empty cache.
    pub fn new() -> KvCache {
        KvCache::default()
    }

    /// Tokens cached.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The decoder (embedding, layers, final norm).
pub struct TextModel {
    embed_tokens: Tensor,
    layers: Vec<Layer>,
    norm: RmsNorm,
    cfg: TextConfig,
    inv_freq: Vec<f32>,
}

impl TextModel {
    /// Loads the decoder from `w` (`model.language_model` or `model`).
    pub fn load(w: &Weights<'_>, cfg: &TextConfig) -> Result<TextModel> {
        let embed_tokens = w
            .pp("embed_tokens")
            .get(&[cfg.vocab_size, cfg.hidden_size], "weight")?;
        let layers = (0..cfg.num_hidden_layers)
            .map(|i| Layer::load(&w.pp(format!("layers.{i}")), cfg))
            .collect::<Result<Vec<_>>>()?;
        let norm = RmsNorm::load(&w.pp("norm"), cfg.hidden_size, cfg.rms_norm_eps)?;
        let hd = cfg.head_dim();
        let theta = cfg.rope_theta as f32;
        let inv_freq = (0..hd)
            .step_by(2)
            .map(|i| 1.0 / theta.powf(i as f32 / hd as f32))
            .collect();
        Ok(TextModel {
            embed_tokens,
            layers,
            norm,
            cfg: cfg.clone(),
            inv_freq,
        })
    }

    /// The config the decoder was loaded with.
    pub fn config(&self) -> &TextConfig {
        &self.cfg
    }

    /// The embedding matrix `(vocab, hidden)`.
    pub fn embed_tokens(&self) -> &Tensor {
        &self.embed_tokens
    }

    /// Embeds token ids: `(seq, hidden)`.
    pub fn embed(&self, ids: &[u32]) -> Result<Tensor> {
        let vocab = self.cfg.vocab_size;
        if let Some(bad) = ids.iter().find(|&&t| t as usize >= vocab) {
            return Err(QwenError::Prompt(format!(
                "token {bad} is outside the vocabulary of {vocab}"
            )));
        }
        let ids = Tensor::new(ids, self.embed_tokens.device())?;
        Ok(self.embed_tokens.index_select(&ids, 0)?)
    }

    /// cos and sin `(seq, head_dim / 2)` of the multimodal rotary angles (the
    /// second half of a head uses the same angles).
    fn rotary(
        &self,
        positions: &[Position],
        device: &Device,
        dtype: DType,
    ) -> Result<(Tensor, Tensor)> {
        let half = self.inv_freq.len();
        let [t_len, h_len, _] = self.cfg.mrope_section;
        let mut cos = Vec::with_capacity(positions.len() * half);
        let mut sin = Vec::with_capacity(positions.len() * half);
        let mut angles = vec![0f32; half];
        for p in positions {
            for (j, (a, f)) in angles.iter_mut().zip(&self.inv_freq).enumerate() {
                let section = if j < t_len {
                    0
                } else if j < t_len + h_len {
                    1
                } else {
                    2
                };
                *a = p[section] as f32 * f;
            }
            cos.extend(angles.iter().map(|a| a.cos()));
            sin.extend(angles.iter().map(|a| a.sin()));
        }
        let shape = (positions.len(), half);
        Ok((
            Tensor::from_vec(cos, shape, device)?.to_dtype(dtype)?,
            Tensor::from_vec(sin, shape, device)?.to_dtype(dtype)?,
        ))
    }

    /// Runs the decoder on `embeds` `(seq, hidden)` at `positions`, after the
    /// tokens in `cache` (which it extends); returns the normalized hidden
    /// states `(seq, hidden)`.
    pub fn forward(
        &self,
        embeds: &Tensor,
        positions: &[Position],
        cache: &mut KvCache,
    ) -> Result<Tensor> {
        self.forward_last(embeds, positions, cache, positions.len())
    }

    /// As [`TextModel::forward`], but returns only the hidden states of the
    /// last `keep` tokens `(keep, hidden)` (clamped to 1..=seq): the last
    /// layer computes its queries, attention output and MLP for those rows
    /// only (every layer still caches the keys and values of all tokens).
    pub fn forward_last(
        &self,
        embeds: &Tensor,
        positions: &[Position],
        cache: &mut KvCache,
        keep: usize,
    ) -> Result<Tensor> {
        let (seq, _) = embeds.dims2()?;
        if seq != positions.len() || seq == 0 {
            return Err(QwenError::Prompt(format!(
                "{seq} embeddings for {} positions",
                positions.len()
            )));
        }
        let keep = keep.clamp(1, seq);
        let device = embeds.device();
        let dtype = self.embed_tokens.dtype();
        let (cos, sin) = self.rotary(positions, device, dtype)?;
        let past = cache.len;
        let mask = if seq > 1 {
            let total = past + seq;
            let data: Vec<f32> = (0..seq)
                .flat_map(|i| {
                    (0..total).map(move |j| if j > past + i { f32::NEG_INFINITY } else { 0.0 })
                })
                .collect();
            Some(Tensor::from_vec(data, (seq, total), device)?.to_dtype(dtype)?)
        } else {
            None
        };
        if cache.layers.len() != self.layers.len() {
            cache.layers = vec![None; self.layers.len()];
        }
        let mut xs = embeds.to_dtype(dtype)?.unsqueeze(0)?;
        let last = self.layers.len().saturating_sub(1);
        for (i, (layer, kv)) in self.layers.iter().zip(cache.layers.iter_mut()).enumerate() {
            let rows = if i == last { keep } else { seq };
            let h = layer.attn.forward(
                &layer.input_norm.forward(&xs)?,
                &cos,
                &sin,
                mask.as_ref(),
                kv,
                rows,
            )?;
            if rows != xs.dim(1)? {
                xs = xs.narrow(1, seq - rows, rows)?;
            }
            xs = (xs + h)?;
            let h = layer.mlp.forward(&layer.post_norm.forward(&xs)?)?;
            xs = (xs + h)?;
        }
        cache.len += seq;
        if xs.dim(1)? != keep {
            xs = xs.narrow(1, seq - keep, keep)?;
        }
        self.norm.forward(&xs.squeeze(0)?)
    }
}

/// The output head: logits `(rows, vocab)` in f32 from hidden states.
pub struct LmHead {
    weight: Tensor,
}

impl LmHead {
    /// Loads `lm_head.weight`, or shares the embedding when tied.
    pub fn load(w: &Weights<'_>, cfg: &TextConfig, embed: &Tensor) -> Result<LmHead> {
        let weight = if cfg.tie_word_embeddings && !w.pp("lm_head").contains("weight") {
            embed.clone()
        } else {
            w.pp("lm_head")
                .get(&[cfg.vocab_size, cfg.hidden_size], "weight")?
        };
        Ok(LmHead { weight })
    }

    /// Logits for each row of `hidden` `(rows, hidden)`.
    pub fn forward(&self, hidden: &Tensor) -> Result<Tensor> {
        Ok(hidden.matmul(&self.weight.t()?)?.to_dtype(DType::F32)?)
    }
}
