//! Golden tests: our Qwen2.5-VL against transformers 5.27.1 on the tiny
//! random checkpoint in tests/data/tiny (made by scripts/make_qwen_fixture.py,
//! whose reference.json and reference.safetensors hold transformers'
//! outputs): image preprocessing, prompt tokens, vision features, logits of
//! the last prompt positions within 1e-4 in f32, and greedy tokens, for one
//! image, two images of different sizes, and text only.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
// candle's safetensors API takes and returns a std HashMap; nothing here
// depends on its order (the one listing is sorted).
#![allow(clippy::disallowed_types)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use momagraph_qwen::{
    Checkpoint, Config, GenerateOptions, ImageProcessor, Model, PixelBatch, ProcessorConfig,
    generate, smart_resize,
};
use serde_json::Value;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny")
}

fn reference() -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join("reference.json")).unwrap()).unwrap()
}

fn ref_tensors() -> HashMap<String, Tensor> {
    candle_core::safetensors::load(dir().join("reference.safetensors"), &Device::Cpu).unwrap()
}

fn case(name: &str) -> Value {
    reference()["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
        .clone()
}

fn ids_of(v: &Value) -> Vec<u32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as u32)
        .collect()
}

fn grids_of(c: &Value) -> Vec<[usize; 3]> {
    c["grids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            let g: Vec<usize> = g
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap() as usize)
                .collect();
            [g[0], g[1], g[2]]
        })
        .collect()
}

fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
    assert_eq!(a.dims(), b.dims());
    (a.to_dtype(DType::F32).unwrap() - b.to_dtype(DType::F32).unwrap())
        .unwrap()
        .abs()
        .unwrap()
        .flatten_all()
        .unwrap()
        .max(0)
        .unwrap()
        .to_scalar::<f32>()
        .unwrap()
}

fn open(dtype: DType) -> Checkpoint {
    Checkpoint::open(&dir(), dtype, &Device::Cpu).unwrap()
}

/// The reference's pixel values for a case, as the model's input.
fn ref_pixels(name: &str, c: &Value) -> Option<PixelBatch> {
    let grids = grids_of(c);
    if grids.is_empty() {
        return None;
    }
    Some(PixelBatch {
        pixel_values: ref_tensors()[&format!("{name}.pixel_values")].clone(),
        grids,
    })
}

const CASES: [&str; 3] = ["one_image", "two_images", "text_only"];

#[test]
fn smart_resize_rounds_as_transformers() {
    let r = reference();
    let table = r["smart_resize"].as_array().unwrap();
    assert!(table.len() >= 20);
    for row in table {
        let get = |k: &str| row[k].as_u64().unwrap() as usize;
        let ours = smart_resize(
            get("height"),
            get("width"),
            28,
            get("min_pixels"),
            get("max_pixels"),
        )
        .unwrap();
        let theirs = (
            row["resized"][0].as_u64().unwrap() as usize,
            row["resized"][1].as_u64().unwrap() as usize,
        );
        assert_eq!(ours, theirs, "{row}");
    }
}

#[test]
fn preprocessing_matches_transformers_on_unresized_images() {
    let cfg = ProcessorConfig::from_json_str(
        &std::fs::read_to_string(dir().join("preprocessor_config.json")).unwrap(),
    )
    .unwrap();
    let processor = ImageProcessor::new(cfg);
    let tensors = ref_tensors();
    for name in ["one_image", "two_images"] {
        let c = case(name);
        let images: Vec<_> = c["images"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                let bytes = std::fs::read(dir().join(f.as_str().unwrap())).unwrap();
                processor.preprocess_bytes(&bytes).unwrap()
            })
            .collect();
        let batch = ImageProcessor::batch(&images, &Device::Cpu).unwrap();
        assert_eq!(batch.grids, grids_of(&c), "{name}");
        let diff = max_abs_diff(
            &batch.pixel_values,
            &tensors[&format!("{name}.pixel_values")],
        );
        assert!(diff < 1e-5, "{name}: pixel values differ by {diff}");
    }
}

#[test]
fn prompt_tokens_match_the_reference() {
    let ckpt = open(DType::F32);
    for name in CASES {
        let c = case(name);
        let images: Vec<Vec<u8>> = c["images"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| std::fs::read(dir().join(f.as_str().unwrap())).unwrap())
            .collect();
        let refs: Vec<&[u8]> = images.iter().map(Vec::as_slice).collect();
        let processed = ckpt.preprocess(&refs).unwrap();
        let ids = ckpt
            .prompt_ids(
                c["system"].as_str().unwrap(),
                c["user"].as_str().unwrap(),
                &processed,
            )
            .unwrap();
        assert_eq!(ids, ids_of(&c["input_ids"]), "{name}");
    }
}

#[test]
fn vision_features_match_transformers() {
    let ckpt = open(DType::F32);
    let tensors = ref_tensors();
    for name in ["one_image", "two_images"] {
        let c = case(name);
        let pixels = ref_pixels(name, &c).unwrap();
        let ours = ckpt
            .model
            .vision()
            .forward(&pixels.pixel_values, &pixels.grids)
            .unwrap();
        let diff = max_abs_diff(&ours, &tensors[&format!("{name}.image_features")]);
        eprintln!("{name}: vision features max |diff| {diff:e}");
        assert!(diff < 1e-4, "{name}: vision features differ by {diff}");
    }
}

fn check_logits(model: &Model, tol: f32) -> Vec<f32> {
    let tensors = ref_tensors();
    let last = reference()["last_positions"].as_u64().unwrap() as usize;
    let mut diffs = Vec::new();
    for name in CASES {
        let c = case(name);
        let pixels = ref_pixels(name, &c);
        let (logits, _) = model
            .prefill(&ids_of(&c["input_ids"]), pixels.as_ref(), last)
            .unwrap();
        let theirs = &tensors[&format!("{name}.logits")];
        let diff = max_abs_diff(&logits, theirs);
        eprintln!("{name}: logits max |diff| {diff:e}");
        assert!(
            diff < tol,
            "{name}: logits differ by {diff} (tolerance {tol})"
        );
        // The logits are not trivially small: a 1e-4 match means something.
        let scale = theirs
            .abs()
            .unwrap()
            .flatten_all()
            .unwrap()
            .max(0)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!(scale > 1.0, "{name}: reference logits are tiny ({scale})");
        diffs.push(diff);
    }
    diffs
}

#[test]
fn logits_match_transformers_in_f32() {
    check_logits(&open(DType::F32).model, 1e-4);
}

/// Prefill computes the last layer only for the rows the head needs: the
/// logits of the last token and the next step's logits (which read every
/// layer's cached keys and values) are those of a prefill of all rows.
#[test]
fn prefill_of_the_last_row_matches_prefill_of_all_rows() {
    let ckpt = open(DType::F32);
    for name in CASES {
        let c = case(name);
        let ids = ids_of(&c["input_ids"]);
        let pixels = ref_pixels(name, &c);
        let (all, mut all_prefix) = ckpt
            .model
            .prefill(&ids, pixels.as_ref(), ids.len())
            .unwrap();
        let (one, mut one_prefix) = ckpt.model.prefill(&ids, pixels.as_ref(), 1).unwrap();
        assert_eq!(
            all.dims(),
            &[ids.len(), ckpt.model.config().text.vocab_size]
        );
        assert_eq!(one.dim(0).unwrap(), 1);
        let diff = max_abs_diff(&all.narrow(0, ids.len() - 1, 1).unwrap(), &one);
        assert!(diff < 1e-5, "{name}: last-row logits differ by {diff}");
        let token = ids[0];
        let a = ckpt.model.step(token, &mut all_prefix).unwrap();
        let b = ckpt.model.step(token, &mut one_prefix).unwrap();
        let diff = max_abs_diff(&a, &b);
        assert!(diff < 1e-5, "{name}: next-step logits differ by {diff}");
    }
}

#[test]
fn greedy_decoding_gives_the_reference_tokens() {
    let ckpt = open(DType::F32);
    let r = reference();
    let max_new = r["max_new_tokens"].as_u64().unwrap() as usize;
    for name in CASES {
        let c = case(name);
        let pixels = ref_pixels(name, &c);
        let opts = GenerateOptions {
            max_new_tokens: max_new,
            stop_tokens: ckpt.stop_tokens.clone(),
            ..GenerateOptions::default()
        };
        let generation = generate(
            &ckpt.model,
            &ids_of(&c["input_ids"]),
            pixels.as_ref(),
            &opts,
        )
        .unwrap();
        let mut expected = ids_of(&c["generated"]);
        if let Some(stop) = expected.iter().position(|t| ckpt.stop_tokens.contains(t)) {
            expected.truncate(stop);
        }
        assert_eq!(generation.tokens, expected, "{name}");
    }
}

#[test]
fn chat_from_image_files_generates_the_reference_tokens() {
    // End to end from PNG bytes: preprocessing, template, tokens, decoding.
    let ckpt = open(DType::F32);
    let c = case("two_images");
    let images: Vec<Vec<u8>> = c["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| std::fs::read(dir().join(f.as_str().unwrap())).unwrap())
        .collect();
    let refs: Vec<&[u8]> = images.iter().map(Vec::as_slice).collect();
    let opts = GenerateOptions {
        max_new_tokens: 12,
        ..GenerateOptions::default()
    };
    let out = ckpt
        .chat(
            c["system"].as_str().unwrap(),
            c["user"].as_str().unwrap(),
            &refs,
            &opts,
        )
        .unwrap();
    assert_eq!(out.tokens, ids_of(&c["generated"]));
    assert_eq!(out.prompt_tokens, c["input_ids"].as_array().unwrap().len());
    assert_eq!(out.text, ckpt.decode(&out.tokens).unwrap());
}

#[test]
fn transformers5_tensor_names_load_the_same_model() {
    // Checkpoints may name tensors model.language_model.* / model.visual.*.
    let flat =
        candle_core::safetensors::load(dir().join("model.safetensors"), &Device::Cpu).unwrap();
    let nested: HashMap<String, Tensor> = flat
        .into_iter()
        .map(|(k, v)| {
            let k = if let Some(rest) = k.strip_prefix("visual.") {
                format!("model.visual.{rest}")
            } else if let Some(rest) = k.strip_prefix("model.") {
                format!("model.language_model.{rest}")
            } else {
                k
            };
            (k, v)
        })
        .collect();
    assert!(nested.contains_key("model.language_model.embed_tokens.weight"));
    let cfg = Checkpoint::read_config(&dir()).unwrap();
    let vb = VarBuilder::from_tensors(nested, DType::F32, &Device::Cpu);
    let model = Model::load(vb, &cfg).unwrap();
    check_logits(&model, 1e-4);
}

#[test]
fn bf16_logits_stay_near_the_f32_reference() {
    // bf16 keeps 8 bits of mantissa: measured 0.03 to 0.04 on logits of
    // magnitude ~4; the tolerance is 0.15.
    let diffs = check_logits(&open(DType::BF16).model, 0.15);
    assert!(
        diffs.iter().all(|d| *d > 0.0),
        "bf16 should not be bit-equal to f32"
    );
}

#[test]
fn the_fixture_config_is_the_nested_layout() {
    let text = std::fs::read_to_string(dir().join("config.json")).unwrap();
    assert!(text.contains("\"text_config\""));
    let cfg = Config::from_json_str(&text).unwrap();
    assert_eq!(cfg.text.mrope_section, [2, 3, 3]);
    assert_eq!(cfg.vision.fullatt_block_indexes, vec![1]);
    assert_eq!(cfg.vision.window_size, 56);
}
