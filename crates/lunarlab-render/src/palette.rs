//! A fixed 255-colour GIF palette and a fast RGB-to-index map.
//!
//! Frames hold few colours: the scene's flat colours plus anti-aliased blends
//! between them. So instead of running NeuQuant on every frame, the palette
//! holds every colour the renderer paints (matched exactly) and a 6x6x6 cube
//! plus a grey ramp for the blends; a lookup table over 15-bit RGB, filled
//! lazily, finds the nearest entry. Index 255 is kept free for transparency.

use crate::{particle_color, FLAG, LANDER_FILL, LANDER_OUTLINE, LEG_CONTACT_FILL, MOON, POLE, SKY};

/// The flat colours a scene is painted in; the palette maps each exactly.
const SCENE_COLORS: [[u8; 3]; 7] = [
    SKY,
    MOON,
    LANDER_FILL,
    LANDER_OUTLINE,
    FLAG,
    POLE,
    LEG_CONTACT_FILL,
];

/// Palette index that GIF frames use for "unchanged since the last frame".
pub(crate) const TRANSPARENT: u8 = 255;
/// Marks a lookup-table slot that has not been computed yet.
const UNSET: u8 = 255;

/// The palette and its lookup table.
#[derive(Debug, Clone)]
pub(crate) struct Palette {
    colors: Vec<[u8; 3]>,
    lut: Vec<u8>,
}

/// The lookup-table slot of a colour: its top 5 bits per channel.
fn bucket([r, g, b]: [u8; 3]) -> usize {
    (usize::from(r >> 3) << 10) | (usize::from(g >> 3) << 5) | usize::from(b >> 3)
}

impl Palette {
    /// Builds the palette: exact scene colours first, then the cube, then
    /// greys (the commonest blends: black sky against the white moon and
    /// poles) until 255 entries are used.
    pub(crate) fn new() -> Self {
        let mut colors: Vec<[u8; 3]> = Vec::with_capacity(256);
        let push = |colors: &mut Vec<[u8; 3]>, c: [u8; 3]| {
            if colors.len() < usize::from(TRANSPARENT) && !colors.contains(&c) {
                colors.push(c);
            }
        };
        for c in SCENE_COLORS {
            push(&mut colors, c);
        }
        // Particle colours at full power, frame by frame (ttl 0.85 ... 0.10).
        let mut ttl = 1.0f64;
        for _ in 0..6 {
            ttl -= 0.15;
            push(&mut colors, particle_color(ttl));
        }
        let exact = colors.len();
        let levels = [0u8, 51, 102, 153, 204, 255];
        for r in levels {
            for g in levels {
                for b in levels {
                    push(&mut colors, [r, g, b]);
                }
            }
        }
        for v in (0..32u8).map(|k| 8 * k + 4).chain((0..32u8).map(|k| 8 * k)) {
            push(&mut colors, [v, v, v]);
        }
        let mut lut = vec![UNSET; 1 << 15];
        for (i, c) in colors.iter().enumerate().take(exact) {
            lut[bucket(*c)] = i as u8;
        }
        Palette { colors, lut }
    }

    /// The palette as the GIF encoder wants it: 256 RGB triples, the last
    /// being the (black) transparent slot.
    pub(crate) fn gif_bytes(&self) -> Vec<u8> {
        let mut bytes: Vec<u8> = self.colors.iter().flatten().copied().collect();
        bytes.resize(256 * 3, 0);
        bytes
    }

    /// The palette index to paint `rgb` with.
    #[inline]
    pub(crate) fn index(&mut self, rgb: [u8; 3]) -> u8 {
        let slot = bucket(rgb);
        let i = self.lut[slot];
        if i != UNSET {
            return i;
        }
        let centre = [rgb[0] | 4, rgb[1] | 4, rgb[2] | 4];
        let i = self.nearest(centre);
        self.lut[slot] = i;
        i
    }

    /// The entry closest to `rgb`, weighting green most as the eye does.
    fn nearest(&self, rgb: [u8; 3]) -> u8 {
        let dist = |c: &[u8; 3]| {
            let d = |a: u8, b: u8| (i32::from(a) - i32::from(b)).pow(2);
            2 * d(c[0], rgb[0]) + 4 * d(c[1], rgb[1]) + 3 * d(c[2], rgb[2])
        };
        self.colors
            .iter()
            .enumerate()
            .min_by_key(|(_, c)| dist(c))
            .map_or(0, |(i, _)| i as u8)
    }

    /// The colour of palette entry `i`.
    #[cfg(test)]
    pub(crate) fn color(&self, i: u8) -> [u8; 3] {
        self.colors[usize::from(i)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_has_255_colours_and_scene_colours_are_exact() {
        let mut p = Palette::new();
        assert_eq!(p.colors.len(), 255);
        assert_eq!(p.gif_bytes().len(), 768);
        for c in SCENE_COLORS {
            let i = p.index(c);
            assert_eq!(p.color(i), c);
        }
        let mut ttl = 1.0;
        for _ in 0..6 {
            ttl -= 0.15;
            let c = particle_color(ttl);
            let i = p.index(c);
            assert_eq!(p.color(i), c);
        }
    }

    #[test]
    fn blends_map_close() {
        let mut p = Palette::new();
        for c in [
            [128u8, 128, 128],
            [100, 90, 200],
            [30, 30, 60],
            [250, 240, 10],
        ] {
            let i = p.index(c);
            let m = p.color(i);
            for k in 0..3 {
                assert!(
                    (i32::from(m[k]) - i32::from(c[k])).abs() <= 40,
                    "{c:?} -> {m:?}"
                );
            }
        }
    }
}
