//! The FMUs' icon: the robot seen from above (body, two driven wheels, caster, heading),
//! drawn pixel by pixel, so it needs no image file in the repository.

use super::png::png;

/// The icon's side [px].
pub(super) const SIZE: u32 = 128;

/// model.png / terminalsAndIcons/icon.png: the same picture for both models.
pub(super) fn icon_png() -> Vec<u8> {
    let s = SIZE as f64;
    let mut rgba = Vec::with_capacity((SIZE * SIZE * 4) as usize);
    for j in 0..SIZE {
        for i in 0..SIZE {
            // Pixel centre in [-1, 1]², y up.
            let x = (f64::from(i) + 0.5) / s * 2.0 - 1.0;
            let y = 1.0 - (f64::from(j) + 0.5) / s * 2.0;
            rgba.extend_from_slice(&pixel(x, y));
        }
    }
    png(SIZE, SIZE, &rgba)
}

fn pixel(x: f64, y: f64) -> [u8; 4] {
    let r = x.hypot(y);
    // Heading arrow (pointing right, along the robot's x axis).
    let arrow = x > 0.05 && x < 0.6 && y.abs() < 0.35 * (0.6 - x);
    let shaft = x > -0.35 && x <= 0.1 && y.abs() < 0.05;
    // Wheels: two dark bars at y = ±0.72, along x.
    let wheel = x.abs() < 0.38 && (y.abs() - 0.72).abs() < 0.11;
    let caster = (x + 0.62).hypot(y) < 0.1;
    if arrow || shaft {
        [0xd9, 0x3a, 0x2b, 0xff]
    } else if wheel {
        [0x22, 0x22, 0x22, 0xff]
    } else if caster {
        [0x55, 0x55, 0x55, 0xff]
    } else if r < 0.78 {
        [0x3b, 0x6e, 0xa8, 0xff]
    } else if r < 0.84 {
        [0x24, 0x45, 0x6b, 0xff]
    } else {
        [0, 0, 0, 0]
    }
}
