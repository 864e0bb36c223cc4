//! The tile coders' indices against hand-computed examples of their
//! formulas, and their value/update semantics.

use lunarlab_tabular::{
    HashedTileCoder, PaperTileCoder, Preset, QFunction, Resolution, DEFAULT_CLIP_HIGH,
    DEFAULT_CLIP_LOW,
};

fn res2() -> Resolution {
    Resolution::preset(Preset::Res2)
}

#[test]
fn paper_indices_match_the_formulas_by_hand() {
    // r = res2 = 0.5 on the six continuous dimensions, k = 2: grid 1 has no
    // offset, grid 2 is shifted by r / k = 0.25. Legs: resolution 0, raw value.
    let coder = PaperTileCoder::new(2, res2()).unwrap();
    let obs = [0.3, -0.3, 0.75, -1.25, 0.1, -0.6, 1.0, 0.0];
    // Grid 1: round(x / 0.5) = round(0.6, -0.6, 1.5, -2.5, 0.2, -1.2) with
    // halves to even: 1.5 -> 2, -2.5 -> -2.
    assert_eq!(coder.tile(&obs, 0).coords, [1, -1, 2, -2, 0, -1, 1, 0]);
    // Grid 2: round((x - 0.25) / 0.5) = round(0.1, -1.1, 1.0, -3.0, -0.3, -1.7).
    assert_eq!(coder.tile(&obs, 1).coords, [0, -1, 1, -3, 0, -2, 1, 0]);
    assert_eq!(coder.tile(&obs, 1).tiling, 1);
}

#[test]
fn paper_rounding_is_half_to_even_like_python() {
    // Python: round(0.5) = 0, round(1.5) = 2, round(-0.5) = -0, round(-2.5) = -2.
    let coder = PaperTileCoder::new(1, res2()).unwrap();
    let obs = [0.25, 0.75, -0.25, -1.25, 1.25, -0.75, 0.0, 1.0];
    assert_eq!(coder.tile(&obs, 0).coords, [0, 2, 0, -2, 2, -2, 0, 1]);
}

#[test]
fn paper_res1_and_res3_use_their_own_widths() {
    let obs = [0.3, 0.9, -0.2, -0.7, 0.35, -0.45, 0.0, 1.0];
    let res1 = PaperTileCoder::new(1, Resolution::preset(Preset::Res1)).unwrap();
    // 0.35 / 0.2 = 1.75 -> 2, -0.45 / 0.2 = -2.25 -> -2.
    assert_eq!(res1.tile(&obs, 0).coords, [1, 2, 0, -1, 2, -2, 0, 1]);
    let res3 = PaperTileCoder::new(4, Resolution::preset(Preset::Res3)).unwrap();
    // Grid 4 (i = 4): offset 3 * r / 4 = 1.125 (r = 1.5) or 0.75 (r = 1).
    // (0.3 - 1.125) / 1.5 = -0.55 -> -1, (0.9 - 1.125) / 1.5 = -0.15 -> 0,
    // (-0.2 - 1.125) / 1.5 = -0.883 -> -1, (-0.7 - 1.125) / 1.5 = -1.217 -> -1,
    // (0.35 - 0.75) / 1 = -0.4 -> 0, (-0.45 - 0.75) / 1 = -1.2 -> -1.
    assert_eq!(res3.tile(&obs, 3).coords, [-1, 0, -1, -1, 0, -1, 0, 1]);
}

#[test]
fn leg_booleans_take_no_offset_and_no_division() {
    let coder = PaperTileCoder::new(8, res2()).unwrap();
    for legs in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
        let obs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, legs[0], legs[1]];
        for grid in 0..8 {
            let coords = coder.tile(&obs, grid).coords;
            assert_eq!([coords[6], coords[7]], [legs[0] as i32, legs[1] as i32]);
        }
    }
}

#[test]
fn one_grid_is_bucketization() {
    let coder_r = Resolution::new([0.5, 0.25, 0.4, 0.3, 0.2, 0.7, 0.0, 0.0]);
    let mut coder = PaperTileCoder::new(1, coder_r).unwrap();
    let obs = [-0.83, 1.21, 0.07, -1.9, 2.5, -0.02, 1.0, 0.0];
    let widths = coder_r.widths();
    let bucket: Vec<i32> = (0..6)
        .map(|d| (f64::from(obs[d]) / widths[d]).round_ties_even() as i32)
        .chain([1, 0])
        .collect();
    assert_eq!(coder.tile(&obs, 0).coords.to_vec(), bucket);
    coder.update(&obs, 2, 1.5);
    assert_eq!(
        coder.value(&obs, 2),
        1.5,
        "one grid: Q moves by the whole dQ"
    );
    assert_eq!(coder.values(&obs), [0.0, 0.0, 1.5, 0.0]);
    // Anything in the same bucket shares the value; the next bucket does not.
    let same = [-0.76, 1.24, 0.19, -1.86, 2.45, 0.3, 1.0, 0.0];
    assert_eq!(coder.value(&same, 2), 1.5);
    let next = [-0.76, 1.24, 0.21, -1.86, 2.45, 0.3, 1.0, 0.0];
    assert_eq!(coder.value(&next, 2), 0.0);
    assert_eq!(coder.tiles_stored(), 1);
}

#[test]
fn k_grids_weigh_each_grid_one_kth_so_an_update_moves_q_by_dq_over_k() {
    // GetFromTile sums w_i * G_i with w_i = 1/k; UpdateTile adds w_i * dQ to
    // each G_i, so Q moves by k * (1/k)^2 * dQ = dQ / k.
    let mut coder = PaperTileCoder::new(4, res2()).unwrap();
    let obs = [0.1, 0.6, -0.3, -0.4, 0.05, 0.2, 0.0, 0.0];
    coder.update(&obs, 1, 2.0);
    assert!((coder.value(&obs, 1) - 0.5).abs() < 1e-15);
    assert_eq!(coder.tiles_stored(), 4);
    for grid in 0..4 {
        let tile = coder.tile(&obs, grid);
        assert_eq!(coder.tile_values(&tile), [0.0, 0.5, 0.0, 0.0]);
    }
    // A neighbour sharing some of the grids gets part of the value.
    let near = [0.1, 0.6, -0.3, -0.4, 0.05, 0.3, 0.0, 0.0];
    let shared = (0..4)
        .filter(|g| coder.tile(&near, *g) == coder.tile(&obs, *g))
        .count();
    assert!(shared > 0 && shared < 4);
    assert!((coder.value(&near, 1) - 0.125 * shared as f64).abs() < 1e-15);
}

#[test]
fn visit_keys_are_equal_exactly_when_the_tiles_are() {
    let coder = PaperTileCoder::new(2, res2()).unwrap();
    let a = [0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let b = [0.32, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let c = [0.55, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(coder.visit_key(&a, 1), coder.visit_key(&b, 1));
    assert_ne!(coder.visit_key(&a, 1), coder.visit_key(&b, 2));
    // c shares grid 1's tile with a (round(1.1) = round(0.6) = 1) but not grid 2's.
    assert_eq!(coder.tile(&a, 0), coder.tile(&c, 0));
    assert_ne!(coder.visit_key(&a, 1), coder.visit_key(&c, 1));
}

fn hashed(tilings: usize, size: usize) -> HashedTileCoder {
    let widths = Resolution::new([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
    HashedTileCoder::new(tilings, widths, [0.0; 8], [10.0; 8], size).unwrap()
}

#[test]
fn hashed_offsets_are_tiles3s_asymmetric_displacements() {
    // k = 4, width 1, inputs from 0: q = floor(x * 4). Tiling t files
    // dimension j under floor((q + t * (2j + 1)) / 4).
    let coder = hashed(4, 1024);
    let obs = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 0.0];
    // q = 1 everywhere. t = 0: all 0.
    assert_eq!(coder.tile(&obs, 0).coords, [0, 0, 0, 0, 0, 0, 1, 0]);
    // t = 1: (1 + 1, 1 + 3, 1 + 5, 1 + 7, 1 + 9, 1 + 11) / 4.
    assert_eq!(coder.tile(&obs, 1).coords, [0, 1, 1, 2, 2, 3, 1, 0]);
    // t = 3: (1 + 3, 1 + 9, 1 + 15, 1 + 21, 1 + 27, 1 + 33) / 4.
    assert_eq!(coder.tile(&obs, 3).coords, [1, 2, 4, 5, 7, 8, 1, 0]);
}

#[test]
fn hashed_inputs_are_clipped_to_their_range() {
    let coder = HashedTileCoder::new(2, res2(), DEFAULT_CLIP_LOW, DEFAULT_CLIP_HIGH, 1024).unwrap();
    let mut far = [0.0f32; 8];
    let mut edge = [0.0f32; 8];
    for d in 0..6 {
        far[d] = DEFAULT_CLIP_HIGH[d] as f32 + 50.0;
        edge[d] = DEFAULT_CLIP_HIGH[d] as f32;
    }
    for t in 0..2 {
        assert_eq!(coder.tile(&far, t), coder.tile(&edge, t));
    }
    far[2] = -1000.0;
    edge[2] = DEFAULT_CLIP_LOW[2] as f32;
    assert_eq!(coder.tile(&far, 1), coder.tile(&edge, 1));
}

#[test]
fn hashed_updates_move_q_by_the_whole_dq_whatever_k() {
    for k in [1, 2, 8] {
        let mut coder = hashed(k, 4096);
        let obs = [1.3, 2.7, 0.4, 5.5, 3.3, 0.0, 0.0, 1.0];
        coder.update(&obs, 3, 0.8);
        assert!((coder.value(&obs, 3) - 0.8).abs() < 1e-12, "k = {k}");
        assert_eq!(coder.values(&obs)[..3], [0.0; 3]);
        assert_eq!(coder.tiles_stored(), k);
        assert_eq!(coder.collisions(), 0);
    }
}

#[test]
fn reads_claim_no_slot_and_a_full_table_counts_collisions() {
    let mut coder = hashed(4, 8);
    let a = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0];
    let b = [5.5, 5.5, 5.5, 5.5, 5.5, 5.5, 0.0, 0.0];
    let c = [9.5, 9.5, 9.5, 9.5, 9.5, 9.5, 1.0, 1.0];
    assert_eq!(coder.value(&c, 0), 0.0);
    assert_eq!(coder.tiles_stored(), 0, "reading claims nothing");
    coder.update(&a, 0, 1.0);
    coder.update(&b, 0, 2.0);
    assert_eq!((coder.tiles_stored(), coder.collisions()), (8, 0));
    // Table full: c's four tiles share hashed slots with a's or b's.
    let before = coder.value(&c, 0);
    assert!(before != 0.0, "a full table reads shared slots");
    coder.update(&c, 0, 1.0);
    assert_eq!(coder.collisions(), 4);
    assert_eq!(coder.tiles_stored(), 8);
    // a and b own all 8 slots, so c's update (4 x 0.25) landed in theirs:
    // their values now sum to 1 + 2 + 1. c's own value grew by at least 1
    // (more if two of its tiles share a slot).
    let total = coder.value(&a, 0) + coder.value(&b, 0);
    assert!((total - 4.0).abs() < 1e-12, "{total}");
    assert!(coder.value(&c, 0) - before >= 1.0 - 1e-12);
}

#[test]
fn coders_refuse_bad_shapes_and_name_the_key() {
    let err = PaperTileCoder::new(0, res2()).unwrap_err().to_string();
    assert!(err.contains("coder.tilings"), "{err}");
    let bad = Resolution::new([0.5, 0.5, -1.0, 0.5, 0.5, 0.5, 0.0, 0.0]);
    let err = PaperTileCoder::new(1, bad).unwrap_err().to_string();
    assert!(err.contains("coder.resolution[2]"), "{err}");
    let err = HashedTileCoder::new(1, res2(), [1.0; 8], [0.0; 8], 16)
        .unwrap_err()
        .to_string();
    assert!(err.contains("clip_low[0]"), "{err}");
    let err = HashedTileCoder::new(1, res2(), [0.0; 8], [1.0; 8], 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("coder.table_size"), "{err}");
}
