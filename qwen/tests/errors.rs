//! A malformed or mismatched checkpoint is a clear error naming the tensor,
//! key or file: missing tensor, wrong shape, unknown config layout, bad
//! values, a tokenizer that disagrees with the config. Each case copies the
//! tiny fixture into a scratch directory and breaks one thing.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
// candle's safetensors API takes and returns a std HashMap; nothing here
// depends on its order (the one listing is sorted).
#![allow(clippy::disallowed_types)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use momagraph_qwen::model::{TensorLayout, parameter_count, tensor_shapes};
use momagraph_qwen::{Checkpoint, Config, ProcessorConfig, QwenError};
use serde_json::Value;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny")
}

/// A fresh copy of the fixture's checkpoint files.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("momagraph-qwen-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in [
        "config.json",
        "preprocessor_config.json",
        "tokenizer.json",
        "generation_config.json",
        "model.safetensors",
    ] {
        std::fs::copy(fixture().join(f), dir.join(f)).unwrap();
    }
    dir
}

fn open(dir: &Path) -> Result<Checkpoint, QwenError> {
    Checkpoint::open(dir, DType::F32, &Device::Cpu)
}

fn edit_weights(dir: &Path, f: impl FnOnce(&mut HashMap<String, Tensor>)) {
    let path = dir.join("model.safetensors");
    let mut tensors = candle_core::safetensors::load(&path, &Device::Cpu).unwrap();
    f(&mut tensors);
    candle_core::safetensors::save(&tensors, &path).unwrap();
}

fn edit_config(dir: &Path, f: impl FnOnce(&mut Value)) {
    let path = dir.join("config.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
}

#[test]
fn the_untouched_copy_loads() {
    let dir = scratch("ok");
    assert!(open(&dir).is_ok());
}

#[test]
fn a_missing_tensor_is_named() {
    let dir = scratch("missing");
    edit_weights(&dir, |t| {
        t.remove("visual.blocks.1.attn.qkv.bias").unwrap();
    });
    match open(&dir) {
        Err(QwenError::MissingTensor { name }) => assert_eq!(name, "visual.blocks.1.attn.qkv.bias"),
        other => panic!("expected a missing tensor, got {:?}", other.err()),
    }
    let message = open(&dir).err().unwrap().to_string();
    assert!(
        message.contains("visual.blocks.1.attn.qkv.bias"),
        "{message}"
    );
}

#[test]
fn a_missing_embedding_names_both_layouts() {
    let dir = scratch("noembed");
    edit_weights(&dir, |t| {
        t.remove("model.embed_tokens.weight").unwrap();
    });
    let message = open(&dir).err().unwrap().to_string();
    assert!(message.contains("model.embed_tokens.weight"), "{message}");
    assert!(
        message.contains("model.language_model.embed_tokens.weight"),
        "{message}"
    );
}

#[test]
fn a_wrong_shape_is_named_with_both_shapes() {
    let dir = scratch("shape");
    edit_weights(&dir, |t| {
        t.insert(
            "model.layers.1.self_attn.k_proj.weight".into(),
            Tensor::zeros((16, 64), DType::F32, &Device::Cpu).unwrap(),
        );
    });
    match open(&dir) {
        Err(QwenError::WrongShape {
            name,
            expected,
            found,
        }) => {
            assert_eq!(name, "model.layers.1.self_attn.k_proj.weight");
            assert_eq!(expected, vec![32, 64]);
            assert_eq!(found, vec![16, 64]);
        }
        other => panic!("expected a wrong shape, got {:?}", other.err()),
    }
}

#[test]
fn a_config_that_disagrees_with_the_weights_names_the_tensor() {
    let dir = scratch("mismatch");
    edit_config(&dir, |v| {
        v["vision_config"]["intermediate_size"] = 48.into()
    });
    let message = open(&dir).err().unwrap().to_string();
    assert!(
        message.contains("visual.blocks.0.mlp.gate_proj.weight"),
        "{message}"
    );
    assert!(
        message.contains("[48, 32]") && message.contains("[64, 32]"),
        "{message}"
    );
}

#[test]
fn an_unknown_config_layout_says_what_it_looked_for() {
    let dir = scratch("layout");
    edit_config(&dir, |v| {
        let text = v.as_object_mut().unwrap().remove("text_config").unwrap();
        v["language_config"] = text;
    });
    match open(&dir) {
        Err(QwenError::UnknownLayout(m)) => {
            assert!(
                m.contains("text_config") && m.contains("hidden_size"),
                "{m}"
            );
            assert!(m.contains("config.json"), "{m}");
        }
        other => panic!("expected an unknown layout, got {:?}", other.err()),
    }
}

#[test]
fn a_missing_key_is_named_with_its_path_and_file() {
    let dir = scratch("key");
    edit_config(&dir, |v| {
        v["text_config"]
            .as_object_mut()
            .unwrap()
            .remove("num_attention_heads");
    });
    match open(&dir) {
        Err(QwenError::Config { key, message }) => {
            assert!(
                key.ends_with("config.json: text_config.num_attention_heads"),
                "{key}"
            );
            assert_eq!(message, "missing");
        }
        other => panic!("expected a config error, got {:?}", other.err()),
    }
}

#[test]
fn bad_values_are_named() {
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit, &str); 5] = [
        (
            "mrope",
            |v| v["text_config"]["rope_parameters"]["mrope_section"] = serde_json::json!([2, 3, 4]),
            "text_config.rope_parameters.mrope_section",
        ),
        (
            "type",
            |v| v["text_config"]["hidden_size"] = "64".into(),
            "text_config.hidden_size",
        ),
        ("model", |v| v["model_type"] = "llava".into(), "model_type"),
        (
            "fullatt",
            |v| v["vision_config"]["fullatt_block_indexes"] = serde_json::json!([5]),
            "vision_config.fullatt_block_indexes",
        ),
        (
            "token",
            |v| v["image_token_id"] = 9999.into(),
            "image_token_id",
        ),
    ];
    for (tag, edit, key) in cases {
        let dir = scratch(tag);
        edit_config(&dir, edit);
        let message = open(&dir).err().unwrap().to_string();
        assert!(message.contains(key), "{tag}: {message}");
    }
}

#[test]
fn a_tokenizer_without_the_image_token_is_refused() {
    let dir = scratch("tok");
    edit_config(&dir, |v| v["image_token_id"] = 7.into());
    let message = open(&dir).err().unwrap().to_string();
    assert!(
        message.contains("<|image_pad|> is token 6, config.json says 7"),
        "{message}"
    );
}

#[test]
fn missing_files_are_named() {
    let dir = scratch("files");
    std::fs::remove_file(dir.join("model.safetensors")).unwrap();
    let message = open(&dir).err().unwrap().to_string();
    assert!(message.contains("no *.safetensors"), "{message}");
    std::fs::remove_file(dir.join("tokenizer.json")).unwrap();
    let message = open(&dir).err().unwrap().to_string();
    assert!(message.contains("tokenizer.json"), "{message}");
}

#[test]
fn a_truncated_safetensors_file_is_an_error() {
    let dir = scratch("trunc");
    let path = dir.join("model.safetensors");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let message = open(&dir).err().unwrap().to_string();
    assert!(message.contains("model.safetensors"), "{message}");
}

#[test]
fn the_flat_layout_of_the_released_7b_config_reads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/qwen2.5-vl-7b-instruct");
    let cfg = Checkpoint::read_config(&dir).unwrap();
    assert_eq!(cfg.text.hidden_size, 3584);
    assert_eq!(cfg.text.num_key_value_heads, 4);
    assert_eq!(cfg.text.mrope_section, [16, 24, 24]);
    assert_eq!(cfg.text.rope_theta, 1e6);
    assert_eq!(cfg.vision.in_channels, 3);
    assert_eq!(cfg.vision.fullatt_block_indexes, vec![7, 15, 23, 31]);
    assert_eq!(cfg.image_token_id, 151655);
    assert_eq!(cfg.eos_token_ids, vec![151645]);
    let pre = ProcessorConfig::from_json_str(
        &std::fs::read_to_string(dir.join("preprocessor_config.json")).unwrap(),
    )
    .unwrap();
    assert_eq!((pre.min_pixels, pre.max_pixels), (3136, 12845056));
}

#[test]
fn both_spellings_of_min_max_pixels_read() {
    let flat =
        ProcessorConfig::from_json_str(r#"{"min_pixels": 1000, "max_pixels": 2000}"#).unwrap();
    let nested = ProcessorConfig::from_json_str(
        r#"{"size": {"shortest_edge": 1000, "longest_edge": 2000}}"#,
    )
    .unwrap();
    assert_eq!(flat, nested);
    assert_eq!((flat.min_pixels, flat.max_pixels), (1000, 2000));
    let err =
        ProcessorConfig::from_json_str(r#"{"min_pixels": 3000, "max_pixels": 2000}"#).unwrap_err();
    assert!(err.to_string().contains("min_pixels"), "{err}");
}

#[test]
fn the_flat_and_nested_layouts_give_the_same_config() {
    // The fixture's nested config rewritten in the transformers 4 layout.
    let nested: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture().join("config.json")).unwrap())
            .unwrap();
    let mut flat = nested.clone();
    let obj = flat.as_object_mut().unwrap();
    let text = obj.remove("text_config").unwrap();
    for (k, v) in text.as_object().unwrap() {
        if k == "rope_parameters" {
            obj.insert("rope_theta".into(), v["rope_theta"].clone());
            obj.insert(
                "rope_scaling".into(),
                serde_json::json!({"type": "mrope", "mrope_section": v["mrope_section"]}),
            );
        } else if !obj.contains_key(k) {
            obj.insert(k.clone(), v.clone());
        }
    }
    let a = Config::from_value(&nested).unwrap();
    let b = Config::from_value(&flat).unwrap();
    assert_eq!(a, b);
}

#[test]
fn tensor_shapes_are_those_of_the_checkpoint() {
    let cfg = Checkpoint::read_config(&fixture()).unwrap();
    let tensors =
        candle_core::safetensors::load(fixture().join("model.safetensors"), &Device::Cpu).unwrap();
    let mut ours: Vec<(String, Vec<usize>)> = tensor_shapes(&cfg, TensorLayout::Flat);
    let mut theirs: Vec<(String, Vec<usize>)> = tensors
        .iter()
        .map(|(k, v)| (k.clone(), v.dims().to_vec()))
        .collect();
    ours.sort();
    theirs.sort();
    assert_eq!(ours, theirs);
    let total: usize = tensors.values().map(Tensor::elem_count).sum();
    assert_eq!(parameter_count(&cfg), total as u64);
}
