//! Level renders stay bit-identical: digests of frames rendered by the
//! level camera (`CameraPose::at_height`, and shifted horizontally), over
//! every sensor option, as the renderer produced them before it learnt to
//! tilt (measured on commit 3fc347d, before the tilted path existed).
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::camera::{
    BrightnessChange, CameraPose, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind,
};

/// FNV-1a, 64 bits.
fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[test]
fn level_renders_are_unchanged() {
    let texture = Texture::procedural(TextureKind::Fine, 512, 2.0, 3).unwrap();
    let camera = PinholeCamera::default();
    let options = [
        RenderOptions::default(),
        RenderOptions {
            supersampling: 2,
            ..RenderOptions::default()
        },
        RenderOptions {
            blur_sigma_px: 1.0,
            noise_std_gray: 3.0,
            seed: 7,
            brightness: BrightnessChange {
                gain_rate_per_s: 0.1,
                ..BrightnessChange::default()
            },
            ..RenderOptions::default()
        },
    ];
    let mut digests = Vec::new();
    for options in options {
        let mut renderer = Renderer::new(camera, options).unwrap();
        let mut frame = vec![0u8; camera.pixel_count()];
        for (index, height_m) in [0.3, 2.0, 13.0].into_iter().enumerate() {
            renderer
                .render(
                    &texture,
                    CameraPose::at_height(height_m),
                    0.5,
                    index as u64,
                    &mut frame,
                )
                .unwrap();
            digests.push(digest(&frame));
            let shifted = CameraPose {
                x_m: 0.37,
                y_m: -1.1,
                ..CameraPose::at_height(height_m)
            };
            renderer
                .render(&texture, shifted, 0.5, index as u64, &mut frame)
                .unwrap();
            digests.push(digest(&frame));
        }
    }
    let expected: [u64; 18] = [
        0x8862c177bae78de9,
        0x50fd6c069257cced,
        0xf4224800423aba2b,
        0xb959d5a09abb2179,
        0xfca9d4a1f81d6e78,
        0xd4b278656b2d833c,
        0x990003b7fa5f7dc4,
        0x597cab0e3468d0ac,
        0x507993f9d57d83f0,
        0xd7ac4de9b2d78643,
        0x84d148c1904e62bd,
        0x2ae54f8f724139f3,
        0xdf9837dabe9da4e2,
        0xc2ff5c11259305c4,
        0x68582717ab32cc88,
        0x4e496ea12f7770ce,
        0x4652b12946b47d8e,
        0x6fbd4a60756a3c33,
    ];
    assert_eq!(digests, expected);
}
