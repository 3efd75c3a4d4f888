//! The whole Qwen2.5-VL: vision tower, decoder and output head; the
//! multimodal rotary positions (`get_rope_index` in transformers) and the
//! replacement of image placeholder tokens by vision features.

use candle_core::Tensor;
use candle_nn::VarBuilder;

use crate::config::Config;
use crate::error::{QwenError, Result};
use crate::processor::PixelBatch;
use crate::text::{KvCache, LmHead, Position, TextModel};
use crate::vision::VisionModel;
use crate::weights::Weights;

/// How a checkpoint names its tensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TensorLayout {
    /// transformers 5: `model.language_model.*`, `model.visual.*`, `lm_head`.
    Nested,
    /// transformers 4 (the released checkpoints): `model.*`, `visual.*`, `lm_head`.
    Flat,
}

impl TensorLayout {
    /// Finds the layout from the embedding's name.
    pub fn detect(vb: &VarBuilder<'_>) -> Result<TensorLayout> {
        if vb.contains_tensor("model.language_model.embed_tokens.weight") {
            Ok(TensorLayout::Nested)
        } else if vb.contains_tensor("model.embed_tokens.weight") {
            Ok(TensorLayout::Flat)
        } else {
            Err(QwenError::MissingTensor {
                name: "model.language_model.embed_tokens.weight (or model.embed_tokens.weight)"
                    .into(),
            })
        }
    }

    fn prefixes(self) -> (&'static str, &'static str) {
        match self {
            TensorLayout::Nested => ("model.language_model", "model.visual"),
            TensorLayout::Flat => ("model", "visual"),
        }
    }
}

/// Qwen2.5-VL for conditional generation.
pub struct Model {
    vision: VisionModel,
    text: TextModel,
    lm_head: LmHead,
    cfg: Config,
}

/// The state after a prompt: cache, rotary offset for the next tokens.
#[derive(Debug, Clone)]
pub struct Prefix {
    /// Keys and values of the prompt.
    pub cache: KvCache,
    /// Rotary position of a token minus its index (images take fewer
    /// positions than tokens).
    pub rope_delta: i64,
}

impl Model {
    /// Loads all weights from `vb` (either tensor layout).
    pub fn load(vb: VarBuilder<'_>, cfg: &Config) -> Result<Model> {
        let layout = TensorLayout::detect(&vb)?;
        let (text_prefix, vision_prefix) = layout.prefixes();
        let w = Weights::new(vb);
        let text = TextModel::load(&w.pp(text_prefix), &cfg.text)?;
        let vision = VisionModel::load(&w.pp(vision_prefix), &cfg.vision)?;
        let lm_head = LmHead::load(&w, &cfg.text, text.embed_tokens())?;
        Ok(Model {
            vision,
            text,
            lm_head,
            cfg: cfg.clone(),
        })
    }

    /// The config.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The vision tower.
    pub fn vision(&self) -> &VisionModel {
        &self.vision
    }

    /// The rotary positions of a prompt and the offset for later tokens:
    /// text counts up on all three axes; an image's tokens take (frame, row,
    /// column) of its merged grid, starting after the text before it.
    pub fn rope_positions(
        &self,
        ids: &[u32],
        grids: &[[usize; 3]],
    ) -> Result<(Vec<Position>, i64)> {
        let m = self.cfg.vision.spatial_merge_size;
        let image = self.cfg.image_token_id;
        let mut positions = Vec::with_capacity(ids.len());
        let mut next: i64 = 0;
        let mut images = grids.iter();
        let mut i = 0;
        while i < ids.len() {
            if ids[i] != image {
                positions.push([next; 3]);
                next += 1;
                i += 1;
                continue;
            }
            let &[t, h, w] = images.next().ok_or_else(|| {
                QwenError::Prompt(format!(
                    "more image placeholders than the {} images given",
                    grids.len()
                ))
            })?;
            let (lh, lw) = (h / m, w / m);
            let n = t * lh * lw;
            if ids.len() < i + n || ids[i..i + n].iter().any(|&t| t != image) {
                return Err(QwenError::Prompt(format!(
                    "an image of grid {t}×{h}×{w} needs {n} consecutive placeholder tokens at token {i}"
                )));
            }
            // Images: one frame per temporal patch, no time step (as the
            // reference does for still images).
            for _f in 0..t {
                for y in 0..lh {
                    for x in 0..lw {
                        positions.push([next, next + y as i64, next + x as i64]);
                    }
                }
            }
            next += lh.max(lw).max(1) as i64;
            i += n;
        }
        if images.next().is_some() {
            return Err(QwenError::Prompt(format!(
                "{} images given but fewer image placeholders in the prompt",
                grids.len()
            )));
        }
        Ok((positions, next - ids.len() as i64))
    }

    /// Embeds a prompt: token embeddings with the placeholders replaced by
    /// the vision features of `pixels`, `(seq, hidden)`.
    pub fn embed(&self, ids: &[u32], pixels: Option<&PixelBatch>) -> Result<Tensor> {
        let embeds = self.text.embed(ids)?;
        let Some(pixels) = pixels.filter(|p| !p.grids.is_empty()) else {
            if ids.contains(&self.cfg.image_token_id) {
                return Err(QwenError::Prompt(
                    "the prompt has image placeholders but no images were given".into(),
                ));
            }
            return Ok(embeds);
        };
        let feats = self
            .vision
            .forward(&pixels.pixel_values, &pixels.grids)?
            .to_dtype(embeds.dtype())?;
        let n_feats = feats.dim(0)?;
        let seq = ids.len();
        let mut next = 0usize;
        let index: Vec<u32> = ids
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                if t == self.cfg.image_token_id {
                    next += 1;
                    (seq + next - 1) as u32
                } else {
                    i as u32
                }
            })
            .collect();
        if next != n_feats {
            return Err(QwenError::Prompt(format!(
                "{next} image placeholder tokens for {n_feats} image features"
            )));
        }
        let index = Tensor::from_vec(index, seq, embeds.device())?;
        Ok(Tensor::cat(&[&embeds, &feats], 0)?.index_select(&index, 0)?)
    }

    /// Runs a prompt; returns the logits of its last `last` tokens
    /// `(last, vocab)` in f32 and the state to continue from.
    pub fn prefill(
        &self,
        ids: &[u32],
        pixels: Option<&PixelBatch>,
        last: usize,
    ) -> Result<(Tensor, Prefix)> {
        if ids.is_empty() {
            return Err(QwenError::Prompt("the prompt is empty".into()));
        }
        let grids = pixels.map(|p| p.grids.as_slice()).unwrap_or(&[]);
        let (positions, rope_delta) = self.rope_positions(ids, grids)?;
        let embeds = self.embed(ids, pixels)?;
        let mut cache = KvCache::new();
        // Only the last `last` rows reach the output head, so the last layer
        // computes only those (its keys and values are cached for all).
        let last = last.clamp(1, ids.len());
        let hidden = self
            .text
            .forward_last(&embeds, &positions, &mut cache, last)?;
        let logits = self.lm_head.forward(&hidden)?;
        Ok((logits, Prefix { cache, rope_delta }))
    }

    /// Feeds one more token; returns its logits `(vocab,)` in f32.
    pub fn step(&self, token: u32, prefix: &mut Prefix) -> Result<Tensor> {
        let pos = prefix.cache.len() as i64 + prefix.rope_delta;
        let embeds = self.text.embed(&[token])?;
        let hidden = self.text.forward(&embeds, &[[pos; 3]], &mut prefix.cache)?;
        Ok(self.lm_head.forward(&hidden)?.squeeze(0)?)
    }
}

/// Every tensor a checkpoint of this config holds (names in `layout`), with
/// its shape: what [`Model::load`] reads. The memory a checkpoint needs is
/// the sum of the element counts times the bytes of the type.
pub fn tensor_shapes(cfg: &Config, layout: TensorLayout) -> Vec<(String, Vec<usize>)> {
    let (tp, vp) = layout.prefixes();
    let t = &cfg.text;
    let v = &cfg.vision;
    let (h, hd) = (t.hidden_size, t.head_dim());
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    let mut push = |name: String, shape: &[usize]| out.push((name, shape.to_vec()));
    push(format!("{tp}.embed_tokens.weight"), &[t.vocab_size, h]);
    for i in 0..t.num_hidden_layers {
        let l = format!("{tp}.layers.{i}");
        let kv = t.num_key_value_heads * hd;
        let q = t.num_attention_heads * hd;
        push(format!("{l}.input_layernorm.weight"), &[h]);
        push(format!("{l}.post_attention_layernorm.weight"), &[h]);
        push(format!("{l}.self_attn.q_proj.weight"), &[q, h]);
        push(format!("{l}.self_attn.q_proj.bias"), &[q]);
        push(format!("{l}.self_attn.k_proj.weight"), &[kv, h]);
        push(format!("{l}.self_attn.k_proj.bias"), &[kv]);
        push(format!("{l}.self_attn.v_proj.weight"), &[kv, h]);
        push(format!("{l}.self_attn.v_proj.bias"), &[kv]);
        push(format!("{l}.self_attn.o_proj.weight"), &[h, q]);
        push(
            format!("{l}.mlp.gate_proj.weight"),
            &[t.intermediate_size, h],
        );
        push(format!("{l}.mlp.up_proj.weight"), &[t.intermediate_size, h]);
        push(
            format!("{l}.mlp.down_proj.weight"),
            &[h, t.intermediate_size],
        );
    }
    push(format!("{tp}.norm.weight"), &[h]);
    if !t.tie_word_embeddings {
        push("lm_head.weight".into(), &[t.vocab_size, h]);
    }
    let (vh, p) = (v.hidden_size, v.patch_size);
    push(
        format!("{vp}.patch_embed.proj.weight"),
        &[vh, v.in_channels, v.temporal_patch_size, p, p],
    );
    for i in 0..v.depth {
        let b = format!("{vp}.blocks.{i}");
        push(format!("{b}.norm1.weight"), &[vh]);
        push(format!("{b}.norm2.weight"), &[vh]);
        push(format!("{b}.attn.qkv.weight"), &[3 * vh, vh]);
        push(format!("{b}.attn.qkv.bias"), &[3 * vh]);
        push(format!("{b}.attn.proj.weight"), &[vh, vh]);
        push(format!("{b}.attn.proj.bias"), &[vh]);
        for (name, shape) in [
            ("gate_proj", [v.intermediate_size, vh]),
            ("up_proj", [v.intermediate_size, vh]),
            ("down_proj", [vh, v.intermediate_size]),
        ] {
            push(format!("{b}.mlp.{name}.weight"), &shape);
            push(format!("{b}.mlp.{name}.bias"), &shape[..1]);
        }
    }
    let group = vh * v.spatial_merge_size * v.spatial_merge_size;
    push(format!("{vp}.merger.ln_q.weight"), &[vh]);
    push(format!("{vp}.merger.mlp.0.weight"), &[group, group]);
    push(format!("{vp}.merger.mlp.0.bias"), &[group]);
    push(
        format!("{vp}.merger.mlp.2.weight"),
        &[v.out_hidden_size, group],
    );
    push(format!("{vp}.merger.mlp.2.bias"), &[v.out_hidden_size]);
    out
}

/// Parameters of a checkpoint of this config.
pub fn parameter_count(cfg: &Config) -> u64 {
    tensor_shapes(cfg, TensorLayout::Flat)
        .iter()
        .map(|(_, s)| s.iter().map(|&d| d as u64).product::<u64>())
        .sum()
}
