//! Image preprocessing as transformers' `Qwen2VLImageProcessor` does it:
//! smart resize to a multiple of patch × merge pixels within min/max pixels,
//! scale to [0, 1], mean/std normalization, and cutting into flattened
//! patches of `channels × temporal × patch × patch` values in the order the
//! vision tower expects (merge groups contiguous).
//!
//! Resizing uses the `image` crate's Catmull-Rom (bicubic) filter; PIL's and
//! torchvision's bicubic differ from it (and from each other) by up to about
//! 0.15 in normalized units, so exact agreement with transformers holds for
//! images whose size is already a multiple of 28 (no resize).

use candle_core::{Device, Tensor};
use image::{DynamicImage, RgbImage, imageops::FilterType};

use crate::config::ProcessorConfig;
use crate::error::{QwenError, Result};

/// The largest aspect ratio the reference accepts.
pub const MAX_ASPECT_RATIO: f64 = 200.0;

/// The size `(height, width)` an image is resized to: both sides multiples
/// of `factor`, the area within `[min_pixels, max_pixels]`, the aspect ratio
/// kept as well as that allows. Rounds as the reference does (Python's
/// `round`, half to even, then floor/ceil when the area is out of bounds).
pub fn smart_resize(
    height: usize,
    width: usize,
    factor: usize,
    min_pixels: usize,
    max_pixels: usize,
) -> Result<(usize, usize)> {
    if height == 0 || width == 0 || factor == 0 {
        return Err(QwenError::Image(format!(
            "cannot resize a {width}×{height} image (factor {factor})"
        )));
    }
    let (h, w, f) = (height as f64, width as f64, factor as f64);
    let ratio = h.max(w) / h.min(w);
    if ratio > MAX_ASPECT_RATIO {
        return Err(QwenError::Image(format!(
            "aspect ratio {ratio:.1} of a {width}×{height} image is over {MAX_ASPECT_RATIO}"
        )));
    }
    let mut h_bar = (h / f).round_ties_even() * f;
    let mut w_bar = (w / f).round_ties_even() * f;
    if h_bar * w_bar > max_pixels as f64 {
        let beta = ((h * w) / max_pixels as f64).sqrt();
        h_bar = f.max((h / beta / f).floor() * f);
        w_bar = f.max((w / beta / f).floor() * f);
    } else if h_bar * w_bar < min_pixels as f64 {
        let beta = (min_pixels as f64 / (h * w)).sqrt();
        h_bar = (h * beta / f).ceil() * f;
        w_bar = (w * beta / f).ceil() * f;
    }
    Ok((h_bar as usize, w_bar as usize))
}

/// One preprocessed image.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessedImage {
    /// Flattened patches, `grid_t·grid_h·grid_w` rows of
    /// `channels·temporal·patch·patch` values, row-major.
    pub patches: Vec<f32>,
    /// Values per patch row.
    pub patch_len: usize,
    /// The patch grid: frames / temporal patch, rows, columns.
    pub grid_thw: [usize; 3],
}

impl ProcessedImage {
    /// Placeholder tokens this image takes in the prompt (one per merge group).
    pub fn num_tokens(&self, merge_size: usize) -> usize {
        self.grid_thw.iter().product::<usize>() / (merge_size * merge_size)
    }
}

/// The patches of several images, ready for the vision tower.
#[derive(Debug, Clone)]
pub struct PixelBatch {
    /// `(total patches, patch_len)` in f32.
    pub pixel_values: Tensor,
    /// The grid of each image, in order.
    pub grids: Vec<[usize; 3]>,
}

/// Turns images into patches.
#[derive(Debug, Clone)]
pub struct ImageProcessor {
    cfg: ProcessorConfig,
}

impl ImageProcessor {
    /// A processor with these settings.
    pub fn new(cfg: ProcessorConfig) -> ImageProcessor {
        ImageProcessor { cfg }
    }

    /// The settings.
    pub fn config(&self) -> &ProcessorConfig {
        &self.cfg
    }

    /// Decodes an encoded image (PNG or JPEG) and preprocesses it.
    pub fn preprocess_bytes(&self, bytes: &[u8]) -> Result<ProcessedImage> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| QwenError::Image(format!("cannot decode: {e}")))?;
        self.preprocess(&img)
    }

    /// Preprocesses a decoded image (converted to RGB, alpha dropped).
    pub fn preprocess(&self, img: &DynamicImage) -> Result<ProcessedImage> {
        self.preprocess_rgb(&img.to_rgb8())
    }

    /// Preprocesses an RGB image.
    pub fn preprocess_rgb(&self, rgb: &RgbImage) -> Result<ProcessedImage> {
        let c = &self.cfg;
        let factor = c.patch_size * c.merge_size;
        let (h, w) = smart_resize(
            rgb.height() as usize,
            rgb.width() as usize,
            factor,
            c.min_pixels,
            c.max_pixels,
        )?;
        let resized;
        let img = if (h, w) == (rgb.height() as usize, rgb.width() as usize) {
            rgb
        } else {
            let (w32, h32) = (
                u32::try_from(w).map_err(|_| QwenError::Image("too wide".into()))?,
                u32::try_from(h).map_err(|_| QwenError::Image("too tall".into()))?,
            );
            resized = image::imageops::resize(rgb, w32, h32, FilterType::CatmullRom);
            &resized
        };
        // Normalized planes, channel-major.
        let mut planes = vec![0f32; 3 * h * w];
        for (x, y, px) in img.enumerate_pixels() {
            let (x, y) = (x as usize, y as usize);
            for ch in 0..3 {
                let v = f32::from(px.0[ch]) / 255.0;
                planes[ch * h * w + y * w + x] = (v - c.image_mean[ch]) / c.image_std[ch];
            }
        }
        let (p, m, t) = (c.patch_size, c.merge_size, c.temporal_patch_size);
        let (gh, gw) = (h / p, w / p);
        let patch_len = 3 * t * p * p;
        let mut patches = Vec::with_capacity(gh * gw * patch_len);
        // Row order: merge-block row, merge-block column, row and column
        // inside the block; values: channel, frame (the image repeated), y, x.
        for bh in 0..gh / m {
            for bw in 0..gw / m {
                for mh in 0..m {
                    for mw in 0..m {
                        let (y0, x0) = ((bh * m + mh) * p, (bw * m + mw) * p);
                        for ch in 0..3 {
                            let plane = &planes[ch * h * w..(ch + 1) * h * w];
                            for _frame in 0..t {
                                for py in 0..p {
                                    let row = (y0 + py) * w + x0;
                                    patches.extend_from_slice(&plane[row..row + p]);
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(ProcessedImage {
            patches,
            patch_len,
            grid_thw: [1, gh, gw],
        })
    }

    /// Stacks preprocessed images into one tensor on `device`.
    pub fn batch(images: &[ProcessedImage], device: &Device) -> Result<PixelBatch> {
        let patch_len = images.first().map_or(0, |i| i.patch_len);
        if images.iter().any(|i| i.patch_len != patch_len) {
            return Err(QwenError::Image("images with different patch sizes".into()));
        }
        let rows: usize = images
            .iter()
            .map(|i| i.grid_thw.iter().product::<usize>())
            .sum();
        let mut data = Vec::with_capacity(rows * patch_len);
        for i in images {
            data.extend_from_slice(&i.patches);
        }
        Ok(PixelBatch {
            pixel_values: Tensor::from_vec(data, (rows, patch_len), device)?,
            grids: images.iter().map(|i| i.grid_thw).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn patches_are_ordered_by_merge_group() {
        // A 56×56 image whose red channel is the column and green the row:
        // row 1 of the patches is the second patch of the first 2×2 group
        // (patch row 0, column 1), so its first value sits at x = 14, y = 0.
        let img = RgbImage::from_fn(56, 56, |x, y| image::Rgb([x as u8, y as u8, 0]));
        let cfg = ProcessorConfig {
            image_mean: [0.0; 3],
            image_std: [1.0; 3],
            ..ProcessorConfig::default()
        };
        let p = ImageProcessor::new(cfg).preprocess_rgb(&img).unwrap();
        assert_eq!(p.grid_thw, [1, 4, 4]);
        assert_eq!(p.patch_len, 3 * 2 * 14 * 14);
        assert_eq!(p.num_tokens(2), 4);
        let row = |r: usize| &p.patches[r * p.patch_len..(r + 1) * p.patch_len];
        let px = |v: f32| (v * 255.0).round() as u32;
        assert_eq!((px(row(1)[0]), px(row(1)[2 * 196])), (14, 0)); // red: x; green starts after 2 frames
        assert_eq!((px(row(2)[0]), px(row(2)[2 * 196])), (0, 14)); // patch row 1, column 0
        assert_eq!((px(row(4)[0]), px(row(4)[2 * 196])), (28, 0)); // the second group
        // Both frames are the image.
        assert_eq!(row(3)[..196], row(3)[196..392]);
    }

    #[test]
    fn smart_resize_keeps_bounds_and_refuses_extremes() {
        assert_eq!(smart_resize(56, 56, 28, 3136, 1_003_520).unwrap(), (56, 56));
        // 70 / 28 = 2.5 rounds to even: 2.
        assert_eq!(smart_resize(70, 70 * 4, 28, 1, 1 << 30).unwrap(), (56, 280));
        let (h, w) = smart_resize(4000, 3000, 28, 3136, 1_003_520).unwrap();
        assert!(h * w <= 1_003_520 && h % 28 == 0 && w % 28 == 0);
        assert!(smart_resize(10, 3000, 28, 3136, 1_003_520).is_err());
        assert!(smart_resize(0, 10, 28, 3136, 1_003_520).is_err());
    }

    #[test]
    fn undecodable_bytes_are_an_image_error() {
        let err = ImageProcessor::new(ProcessorConfig::default())
            .preprocess_bytes(b"not an image")
            .unwrap_err();
        assert!(matches!(err, QwenError::Image(_)), "{err}");
    }
}
