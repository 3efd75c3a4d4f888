//! The plots draw their text with the embedded font (no system fonts
//! needed): the title band and the label column of a rendered PNG hold dark
//! glyph pixels, and every plot renders for the example graphs.

#![cfg(feature = "plots")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use momagraph_viz::Stats;
use momagraph_viz::plots::{Plot, render_rgb};
use momagraph_viz::stats::{expand_inputs, read_graph};

fn example_stats() -> Stats {
    let files = expand_inputs(&[common::root().join("examples/graphs")]).unwrap();
    let graphs: Vec<_> = files
        .into_iter()
        .map(|f| {
            let g = read_graph(&f).unwrap();
            (f, g)
        })
        .collect();
    Stats::collect(&graphs)
}

/// Dark pixels (text, axes) in the rectangle x0..x1, y0..y1.
fn dark(w: u32, buf: &[u8], (x0, x1): (u32, u32), (y0, y1): (u32, u32)) -> usize {
    let mut n = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = ((y * w + x) * 3) as usize;
            if buf[i..i + 3].iter().all(|&c| c < 100) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn plot_text_is_drawn_with_the_embedded_font() {
    let s = example_stats();
    let (w, h, buf) = render_rgb(Plot::Rooms, &s, 20).unwrap();
    assert_eq!(buf.len(), (w * h * 3) as usize);
    // The caption sits in the top band, centred; the margins stay blank.
    assert!(
        dark(w, &buf, (w / 4, 3 * w / 4), (0, 50)) > 200,
        "no title text"
    );
    assert_eq!(dark(w, &buf, (0, 15), (0, 50)), 0);
    // Room names in the label column left of the axis.
    assert!(
        dark(w, &buf, (15, 130), (60, h - 60)) > 200,
        "no row labels"
    );
}

#[test]
fn every_plot_renders_for_the_examples() {
    let s = example_stats();
    for p in Plot::ALL {
        let (w, h, buf) = render_rgb(p, &s, 20).unwrap();
        assert!(w >= 900 && h >= 320, "{p:?}");
        // Some of the picture is ink, most is background.
        let ink = dark(w, &buf, (0, w), (0, h));
        assert!(ink > 500 && ink < (w * h / 3) as usize, "{p:?}: {ink}");
    }
}
