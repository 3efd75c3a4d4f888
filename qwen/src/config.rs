//! The model and image-processor configs, read from a checkpoint's
//! `config.json` and `preprocessor_config.json`.
//!
//! Two layouts of `config.json` exist: the flat one written by transformers
//! 4 (text keys at the top, `rope_scaling.mrope_section`), and the nested one
//! written by transformers 5 (`text_config` with `rope_parameters`). Both give
//! the same [`Config`]. Errors name the dotted key.

use serde_json::{Map, Value};

use crate::error::{QwenError, Result};

/// The text decoder's hyper-parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct TextConfig {
    /// Tokens in the vocabulary (rows of the embedding).
    pub vocab_size: usize,
    /// Width of the residual stream.
    pub hidden_size: usize,
    /// Width of the SwiGLU MLP.
    pub intermediate_size: usize,
    /// Decoder layers.
    pub num_hidden_layers: usize,
    /// Query heads.
    pub num_attention_heads: usize,
    /// Key/value heads (grouped-query attention).
    pub num_key_value_heads: usize,
    /// RMSNorm epsilon.
    pub rms_norm_eps: f64,
    /// RoPE base.
    pub rope_theta: f64,
    /// Temporal, height and width sections of the rotary half-dimension.
    pub mrope_section: [usize; 3],
    /// Whether the output head shares the embedding matrix.
    pub tie_word_embeddings: bool,
}

impl TextConfig {
    /// Width of one attention head.
    pub fn head_dim(&self) -> usize {
        self.hidden_size / self.num_attention_heads
    }
}

/// The vision tower's hyper-parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionConfig {
    /// Transformer blocks.
    pub depth: usize,
    /// Width of the vision residual stream.
    pub hidden_size: usize,
    /// Width of the SwiGLU MLP.
    pub intermediate_size: usize,
    /// Attention heads.
    pub num_heads: usize,
    /// Image channels (3).
    pub in_channels: usize,
    /// Width of the merged features (the text hidden size).
    pub out_hidden_size: usize,
    /// Pixels per patch side (14).
    pub patch_size: usize,
    /// Patches merged per side (2).
    pub spatial_merge_size: usize,
    /// Frames per patch (2).
    pub temporal_patch_size: usize,
    /// Pixels per attention window side (112 in the released models).
    pub window_size: usize,
    /// Blocks that attend over the whole image instead of windows.
    pub fullatt_block_indexes: Vec<usize>,
    /// Temporal rotary positions per second of video.
    pub tokens_per_second: f64,
    /// Base of the 2-D rotary embedding.
    pub rope_theta: f64,
}

impl VisionConfig {
    /// Width of one attention head.
    pub fn head_dim(&self) -> usize {
        self.hidden_size / self.num_heads
    }
}

/// A Qwen2.5-VL model config.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The text decoder.
    pub text: TextConfig,
    /// The vision tower.
    pub vision: VisionConfig,
    /// `<|image_pad|>`: replaced by vision features.
    pub image_token_id: u32,
    /// `<|video_pad|>`.
    pub video_token_id: u32,
    /// `<|vision_start|>`.
    pub vision_start_token_id: u32,
    /// `<|vision_end|>`.
    pub vision_end_token_id: u32,
    /// End-of-sequence tokens named by the config.
    pub eos_token_ids: Vec<u32>,
}

/// A typed view of a JSON object with dotted key names for errors.
struct Obj<'a> {
    map: &'a Map<String, Value>,
    path: String,
}

impl<'a> Obj<'a> {
    fn key(&self, k: &str) -> String {
        if self.path.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.path)
        }
    }

    fn err(&self, k: &str, message: impl Into<String>) -> QwenError {
        QwenError::Config {
            key: self.key(k),
            message: message.into(),
        }
    }

    fn opt(&self, k: &str) -> Option<&'a Value> {
        self.map.get(k).filter(|v| !v.is_null())
    }

    fn req(&self, k: &str) -> Result<&'a Value> {
        self.opt(k).ok_or_else(|| self.err(k, "missing"))
    }

    fn obj(&self, k: &str) -> Result<Option<Obj<'a>>> {
        match self.opt(k) {
            None => Ok(None),
            Some(Value::Object(map)) => Ok(Some(Obj {
                map,
                path: self.key(k),
            })),
            Some(_) => Err(self.err(k, "expected an object")),
        }
    }

    fn usize_of(&self, k: &str, v: &Value) -> Result<usize> {
        v.as_u64()
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| self.err(k, format!("expected a non-negative integer, found {v}")))
    }

    fn usize(&self, k: &str) -> Result<usize> {
        self.usize_of(k, self.req(k)?)
    }

    fn positive(&self, k: &str) -> Result<usize> {
        match self.usize(k)? {
            0 => Err(self.err(k, "must be positive")),
            n => Ok(n),
        }
    }

    fn positive_or(&self, k: &str, default: usize) -> Result<usize> {
        if self.opt(k).is_some() {
            self.positive(k)
        } else {
            Ok(default)
        }
    }

    fn f64(&self, k: &str) -> Result<f64> {
        let v = self.req(k)?;
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.err(k, format!("expected a number, found {v}")))
    }

    fn f64_or(&self, k: &str, default: f64) -> Result<f64> {
        if self.opt(k).is_some() {
            self.f64(k)
        } else {
            Ok(default)
        }
    }

    fn bool_or(&self, k: &str, default: bool) -> Result<bool> {
        match self.opt(k) {
            None => Ok(default),
            Some(v) => v
                .as_bool()
                .ok_or_else(|| self.err(k, format!("expected true or false, found {v}"))),
        }
    }

    fn usizes(&self, k: &str) -> Result<Vec<usize>> {
        match self.req(k)? {
            Value::Array(items) => items.iter().map(|v| self.usize_of(k, v)).collect(),
            v => Err(self.err(k, format!("expected a list of integers, found {v}"))),
        }
    }

    fn token(&self, k: &str) -> Result<u32> {
        let n = self.usize(k)?;
        u32::try_from(n).map_err(|_| self.err(k, "token id too large"))
    }

    fn str_or(&self, k: &str) -> Result<Option<&'a str>> {
        match self.opt(k) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.err(k, format!("expected a string, found {v}"))),
        }
    }
}

fn root<'a>(value: &'a Value, what: &str) -> Result<Obj<'a>> {
    match value {
        Value::Object(map) => Ok(Obj {
            map,
            path: String::new(),
        }),
        _ => Err(QwenError::UnknownLayout(format!(
            "{what} is not a JSON object"
        ))),
    }
}

impl Config {
    /// Parses `config.json` text.
    pub fn from_json_str(text: &str) -> Result<Config> {
        let value: Value = serde_json::from_str(text).map_err(|e| QwenError::Config {
            key: "<root>".into(),
            message: format!("not JSON: {e}"),
        })?;
        Config::from_value(&value)
    }

    /// Reads a parsed `config.json` in either layout.
    pub fn from_value(value: &Value) -> Result<Config> {
        let top = root(value, "config.json")?;
        if let Some(model_type) = top.str_or("model_type")? {
            if model_type != "qwen2_5_vl" {
                return Err(top.err(
                    "model_type",
                    format!("'{model_type}' is not qwen2_5_vl (Qwen2.5-VL)"),
                ));
            }
        }
        // The nested layout keeps the text keys under `text_config`; the
        // flat one at the top.
        let nested = top.obj("text_config")?;
        let text_obj = match (&nested, top.opt("hidden_size")) {
            (Some(t), _) if t.opt("hidden_size").is_some() => t,
            (None, Some(_)) => &top,
            (Some(t), _) => {
                return Err(QwenError::UnknownLayout(format!(
                    "'{}' has no hidden_size",
                    t.path
                )));
            }
            (None, None) => {
                return Err(QwenError::UnknownLayout(
                    "neither 'text_config' (transformers 5) nor a top-level 'hidden_size' \
                     (transformers 4)"
                        .into(),
                ));
            }
        };
        let vision_obj = top
            .obj("vision_config")?
            .ok_or_else(|| top.err("vision_config", "missing"))?;
        let text = text_config(text_obj, &top)?;
        let vision = vision_config(&vision_obj)?;
        if vision.out_hidden_size != text.hidden_size {
            return Err(vision_obj.err(
                "out_hidden_size",
                format!(
                    "{} differs from the text hidden_size {}",
                    vision.out_hidden_size, text.hidden_size
                ),
            ));
        }
        // Token ids sit at the top in both layouts; transformers 5 may also
        // repeat them in text_config.
        let token = |k: &str, default: Option<u32>| -> Result<u32> {
            if top.opt(k).is_some() {
                top.token(k)
            } else if text_obj.opt(k).is_some() {
                text_obj.token(k)
            } else {
                default.ok_or_else(|| top.err(k, "missing"))
            }
        };
        let eos_holder = if top.opt("eos_token_id").is_some() {
            Some(&top)
        } else if text_obj.opt("eos_token_id").is_some() {
            Some(text_obj)
        } else {
            None
        };
        let eos_token_ids = match eos_holder {
            None => Vec::new(),
            Some(o) => match o.req("eos_token_id")? {
                Value::Array(_) => o
                    .usizes("eos_token_id")?
                    .into_iter()
                    .map(|n| u32::try_from(n).map_err(|_| o.err("eos_token_id", "too large")))
                    .collect::<Result<_>>()?,
                _ => vec![o.token("eos_token_id")?],
            },
        };
        let config = Config {
            image_token_id: token("image_token_id", None)?,
            video_token_id: token("video_token_id", Some(u32::MAX))?,
            vision_start_token_id: token("vision_start_token_id", None)?,
            vision_end_token_id: token("vision_end_token_id", None)?,
            eos_token_ids,
            text,
            vision,
        };
        for (k, id) in [
            ("image_token_id", config.image_token_id),
            ("vision_start_token_id", config.vision_start_token_id),
            ("vision_end_token_id", config.vision_end_token_id),
        ] {
            if id as usize >= config.text.vocab_size {
                return Err(top.err(
                    k,
                    format!(
                        "{id} is outside the vocabulary of {}",
                        config.text.vocab_size
                    ),
                ));
            }
        }
        Ok(config)
    }
}

fn text_config(t: &Obj<'_>, top: &Obj<'_>) -> Result<TextConfig> {
    if let Some(act) = t.str_or("hidden_act")? {
        if act != "silu" {
            return Err(t.err(
                "hidden_act",
                format!("'{act}' is not supported (only silu)"),
            ));
        }
    }
    let hidden_size = t.positive("hidden_size")?;
    let num_attention_heads = t.positive("num_attention_heads")?;
    let num_key_value_heads = t.positive_or("num_key_value_heads", num_attention_heads)?;
    if hidden_size % num_attention_heads != 0 {
        return Err(t.err(
            "num_attention_heads",
            format!("{num_attention_heads} does not divide hidden_size {hidden_size}"),
        ));
    }
    if num_attention_heads % num_key_value_heads != 0 {
        return Err(t.err(
            "num_key_value_heads",
            format!(
                "{num_key_value_heads} does not divide num_attention_heads {num_attention_heads}"
            ),
        ));
    }
    let head_dim = hidden_size / num_attention_heads;
    if head_dim % 2 != 0 {
        return Err(t.err(
            "num_attention_heads",
            format!("head size {head_dim} is odd"),
        ));
    }
    // The rotary settings: `rope_parameters` (transformers 5) or
    // `rope_scaling` plus a top-level `rope_theta` (transformers 4).
    let rope = match t.obj("rope_parameters")? {
        Some(r) => Some(r),
        None => t.obj("rope_scaling")?,
    };
    let rope = rope.ok_or_else(|| {
        t.err(
            "rope_parameters",
            "missing (nor 'rope_scaling'): the multimodal rotary sections are needed",
        )
    })?;
    if let Some(kind) = rope.str_or("rope_type")?.or(rope.str_or("type")?) {
        if !matches!(kind, "mrope" | "default") {
            return Err(rope.err("rope_type", format!("'{kind}' is not supported (mrope)")));
        }
    }
    let sections = rope.usizes("mrope_section")?;
    let mrope_section: [usize; 3] = sections.as_slice().try_into().map_err(|_| {
        rope.err(
            "mrope_section",
            format!("expected 3 sections, found {sections:?}"),
        )
    })?;
    if mrope_section.iter().sum::<usize>() != head_dim / 2 {
        return Err(rope.err(
            "mrope_section",
            format!("{mrope_section:?} does not sum to half the head size {head_dim}"),
        ));
    }
    let rope_theta = if rope.opt("rope_theta").is_some() {
        rope.f64("rope_theta")?
    } else {
        t.f64_or("rope_theta", 1_000_000.0)?
    };
    // Tied when either the root or (pre-v5 saves) the text config says so,
    // as transformers reads it.
    let tie_word_embeddings =
        top.bool_or("tie_word_embeddings", false)? || t.bool_or("tie_word_embeddings", false)?;
    Ok(TextConfig {
        vocab_size: t.positive("vocab_size")?,
        hidden_size,
        intermediate_size: t.positive("intermediate_size")?,
        num_hidden_layers: t.positive("num_hidden_layers")?,
        num_attention_heads,
        num_key_value_heads,
        rms_norm_eps: t.f64_or("rms_norm_eps", 1e-6)?,
        rope_theta,
        mrope_section,
        tie_word_embeddings,
    })
}

fn vision_config(v: &Obj<'_>) -> Result<VisionConfig> {
    if let Some(act) = v.str_or("hidden_act")? {
        if act != "silu" {
            return Err(v.err(
                "hidden_act",
                format!("'{act}' is not supported (only silu)"),
            ));
        }
    }
    let hidden_size = v.positive("hidden_size")?;
    let num_heads = v.positive("num_heads")?;
    if hidden_size % num_heads != 0 || (hidden_size / num_heads) % 4 != 0 {
        return Err(v.err(
            "num_heads",
            format!("{num_heads} heads do not split hidden_size {hidden_size} into multiples of 4"),
        ));
    }
    let depth = v.positive("depth")?;
    let in_channels = if v.opt("in_channels").is_some() {
        v.positive("in_channels")?
    } else {
        v.positive_or("in_chans", 3)?
    };
    let fullatt_block_indexes = if v.opt("fullatt_block_indexes").is_some() {
        v.usizes("fullatt_block_indexes")?
    } else {
        Vec::new()
    };
    if let Some(bad) = fullatt_block_indexes.iter().find(|&&i| i >= depth) {
        return Err(v.err(
            "fullatt_block_indexes",
            format!("block {bad} is past the depth {depth}"),
        ));
    }
    let patch_size = v.positive_or("patch_size", 14)?;
    let spatial_merge_size = v.positive_or("spatial_merge_size", 2)?;
    let window_size = v.positive_or("window_size", 112)?;
    if window_size % (patch_size * spatial_merge_size) != 0 {
        return Err(v.err(
            "window_size",
            format!(
                "{window_size} is not a multiple of patch_size × spatial_merge_size = {}",
                patch_size * spatial_merge_size
            ),
        ));
    }
    Ok(VisionConfig {
        depth,
        hidden_size,
        intermediate_size: v.positive("intermediate_size")?,
        num_heads,
        in_channels,
        out_hidden_size: v.positive("out_hidden_size")?,
        patch_size,
        spatial_merge_size,
        temporal_patch_size: v.positive_or("temporal_patch_size", 2)?,
        window_size,
        fullatt_block_indexes,
        tokens_per_second: v.f64_or("tokens_per_second", 2.0)?,
        rope_theta: match v.obj("rope_parameters")? {
            Some(r) => r.f64_or("rope_theta", 10_000.0)?,
            None => 10_000.0,
        },
    })
}

/// The image processor's settings (`preprocessor_config.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessorConfig {
    /// The fewest pixels a resized image may have.
    pub min_pixels: usize,
    /// The most pixels a resized image may have.
    pub max_pixels: usize,
    /// Pixels per patch side.
    pub patch_size: usize,
    /// Frames per patch.
    pub temporal_patch_size: usize,
    /// Patches merged per side.
    pub merge_size: usize,
    /// Per-channel mean subtracted after scaling to [0, 1].
    pub image_mean: [f32; 3],
    /// Per-channel standard deviation divided by.
    pub image_std: [f32; 3],
}

impl Default for ProcessorConfig {
    /// The defaults of transformers' `Qwen2VLImageProcessor`.
    fn default() -> ProcessorConfig {
        ProcessorConfig {
            min_pixels: 56 * 56,
            max_pixels: 28 * 28 * 1280,
            patch_size: 14,
            temporal_patch_size: 2,
            merge_size: 2,
            image_mean: [0.481_454_66, 0.457_827_5, 0.408_210_73],
            image_std: [0.268_629_54, 0.261_302_6, 0.275_777_1],
        }
    }
}

impl ProcessorConfig {
    /// Parses `preprocessor_config.json` text; min/max pixels come from
    /// `min_pixels`/`max_pixels` or `size.shortest_edge`/`size.longest_edge`.
    pub fn from_json_str(text: &str) -> Result<ProcessorConfig> {
        let value: Value = serde_json::from_str(text).map_err(|e| QwenError::Config {
            key: "<root>".into(),
            message: format!("preprocessor config is not JSON: {e}"),
        })?;
        let top = root(&value, "preprocessor_config.json")?;
        let d = ProcessorConfig::default();
        let size = top.obj("size")?;
        let pick = |flat: &str, nested: &str, default: usize| -> Result<usize> {
            if top.opt(flat).is_some() {
                top.positive(flat)
            } else if let Some(s) = size.as_ref().filter(|s| s.opt(nested).is_some()) {
                s.positive(nested)
            } else {
                Ok(default)
            }
        };
        let min_pixels = pick("min_pixels", "shortest_edge", d.min_pixels)?;
        let max_pixels = pick("max_pixels", "longest_edge", d.max_pixels)?;
        if min_pixels > max_pixels {
            return Err(top.err(
                "min_pixels",
                format!("{min_pixels} is above max_pixels {max_pixels}"),
            ));
        }
        let triple = |k: &str, default: [f32; 3]| -> Result<[f32; 3]> {
            match top.opt(k) {
                None => Ok(default),
                Some(Value::Array(items)) if items.len() == 3 => {
                    let mut out = [0f32; 3];
                    for (o, v) in out.iter_mut().zip(items) {
                        *o = v
                            .as_f64()
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| top.err(k, format!("expected numbers, found {v}")))?
                            as f32;
                    }
                    Ok(out)
                }
                Some(v) => Err(top.err(k, format!("expected three numbers, found {v}"))),
            }
        };
        let image_std = triple("image_std", d.image_std)?;
        if image_std.iter().any(|&s| s <= 0.0) {
            return Err(top.err("image_std", "must be positive"));
        }
        Ok(ProcessorConfig {
            min_pixels,
            max_pixels,
            patch_size: top.positive_or("patch_size", d.patch_size)?,
            temporal_patch_size: top.positive_or("temporal_patch_size", d.temporal_patch_size)?,
            merge_size: top.positive_or("merge_size", d.merge_size)?,
            image_mean: triple("image_mean", d.image_mean)?,
            image_std,
        })
    }
}
