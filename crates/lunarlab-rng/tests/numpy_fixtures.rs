//! Bit-for-bit comparison with streams recorded from real numpy by
//! `tools/record_numpy_rng.py` (`fixtures/numpy/rng_streams.json`).

use lunarlab_rng::{Generator, Pcg64, Pcg64State, SeedSequence};
use serde::Deserialize;
use serde_json::Value;

#[derive(Deserialize)]
struct Fixture {
    meta: Meta,
    mixed_ops: Vec<Vec<Value>>,
    seeds: Vec<SeedRecord>,
    seed_sequences: Vec<SeedSequenceRecord>,
}

#[derive(Deserialize)]
struct Meta {
    numpy_version: String,
}

/// PCG64 state as `[state, inc, has_uint32, uinteger]`, 128-bit ones as text.
type StateRecord = (String, String, u8, u32);

#[derive(Deserialize)]
struct SeedRecord {
    seed: String,
    pool: Vec<u32>,
    state_u64x4: Vec<u64>,
    state_u32x8: Vec<u32>,
    pcg_state_seeded: StateRecord,
    raw: Vec<u64>,
    gym_terrain: Vec<String>,
    gym_force: Vec<String>,
    gym_wind: Vec<i64>,
    gym_dispersion: Vec<String>,
    pcg_state_after_gym: StateRecord,
    mixed: Vec<Vec<Value>>,
    pcg_state_after_mixed: StateRecord,
}

#[derive(Deserialize)]
struct SeedSequenceRecord {
    label: String,
    entropy_words: Vec<u32>,
    spawn_key: Vec<u64>,
    pool_size: usize,
    pool: Vec<u32>,
    state_u32x8: Vec<u32>,
    state_u64x4: Vec<u64>,
    raw: Vec<u64>,
}

fn load() -> Fixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/numpy/rng_streams.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture file readable");
    serde_json::from_str(&text).expect("fixture parses")
}

/// Parses Python's `repr(float)`; Rust's parser is correctly rounded.
fn float(text: &str) -> f64 {
    text.parse().expect("float text")
}

fn state(record: &StateRecord) -> Pcg64State {
    Pcg64State {
        state: record.0.parse().expect("u128 state"),
        inc: record.1.parse().expect("u128 inc"),
        has_uint32: record.2 != 0,
        uinteger: record.3,
    }
}

fn assert_floats(label: &str, expected: &[String], actual: &[f64]) {
    assert_eq!(expected.len(), actual.len(), "{label}: length");
    for (i, (e, a)) in expected.iter().zip(actual).enumerate() {
        assert_eq!(
            float(e).to_bits(),
            a.to_bits(),
            "{label}[{i}]: numpy {e}, got {a:?}"
        );
    }
}

fn i64_of(value: &Value) -> i64 {
    value.as_i64().expect("i64 argument")
}

fn f64_of(value: &Value) -> f64 {
    value.as_f64().expect("f64 argument")
}

/// Runs one `mixed_ops` entry and returns its outputs as fixture values.
fn run_op(gen: &mut Generator, op: &[Value]) -> Vec<Value> {
    match op[0].as_str().expect("op name") {
        "integers" => {
            let (low, high) = (i64_of(&op[1]), i64_of(&op[2]));
            let endpoint = op[3].as_bool().expect("endpoint flag");
            let out: Vec<i64> = match (&op[4], endpoint) {
                (Value::Null, false) => vec![gen.integers(low, high)],
                (Value::Null, true) => vec![gen.integers_inclusive(low, high)],
                (size, false) => {
                    let mut out = vec![0; size.as_u64().expect("size") as usize];
                    gen.integers_into(low, high, &mut out);
                    out
                }
                (_, true) => panic!("sized endpoint=True calls are not recorded"),
            };
            out.into_iter().map(Value::from).collect()
        }
        "uniform" => {
            let (low, high) = (f64_of(&op[1]), f64_of(&op[2]));
            let out = match &op[3] {
                Value::Null => vec![gen.uniform(low, high)],
                size => {
                    let mut out = vec![0.0; size.as_u64().expect("size") as usize];
                    gen.uniform_into(low, high, &mut out);
                    out
                }
            };
            out.into_iter()
                .map(|v| Value::from(format!("{v:?}")))
                .collect()
        }
        "random" => vec![Value::from(format!("{:?}", gen.random()))],
        other => panic!("unknown op {other}"),
    }
}

/// Checks every seed recorded from numpy, all streams, to the bit.
#[test]
fn every_seed_matches_numpy() {
    let fixture = load();
    assert!(fixture.seeds.len() >= 200, "fixture has all seeds");
    for rec in &fixture.seeds {
        let seed: u128 = rec.seed.parse().expect("seed fits u128");
        let label = format!("seed {seed} (numpy {})", fixture.meta.numpy_version);
        let seq = SeedSequence::from_u128(seed);
        if let Ok(small) = u64::try_from(seed) {
            assert_eq!(SeedSequence::new(small), seq, "{label}: new vs from_u128");
        }
        assert_eq!(seq.pool(), rec.pool, "{label}: pool");
        assert_eq!(seq.generate_state_u64(4), rec.state_u64x4, "{label}: u64x4");
        assert_eq!(seq.generate_state_u32(8), rec.state_u32x8, "{label}: u32x8");

        let mut bits = Pcg64::from_seed_sequence(&seq);
        assert_eq!(
            bits.state(),
            state(&rec.pcg_state_seeded),
            "{label}: seeded"
        );
        let raw: Vec<u64> = (0..rec.raw.len()).map(|_| bits.next_u64()).collect();
        assert_eq!(raw, rec.raw, "{label}: raw");

        let mut gen = Generator::from_seed_sequence(&seq);
        if let Ok(small) = u64::try_from(seed) {
            assert_eq!(Generator::from_seed(small), gen, "{label}: from_seed");
        }
        let mut terrain = vec![0.0; rec.gym_terrain.len()];
        gen.uniform_into(0.0, 400.0 / 30.0 / 2.0, &mut terrain);
        assert_floats(&format!("{label}: terrain"), &rec.gym_terrain, &terrain);
        let force: Vec<f64> = (0..2).map(|_| gen.uniform(-1000.0, 1000.0)).collect();
        assert_floats(&format!("{label}: force"), &rec.gym_force, &force);
        let wind: Vec<i64> = (0..2).map(|_| gen.integers(-9999, 9999)).collect();
        assert_eq!(wind, rec.gym_wind, "{label}: wind/torque idx");
        let dispersion: Vec<f64> = (0..rec.gym_dispersion.len())
            .map(|_| gen.uniform(-1.0, 1.0))
            .collect();
        assert_floats(
            &format!("{label}: dispersion"),
            &rec.gym_dispersion,
            &dispersion,
        );
        assert_eq!(
            gen.state(),
            state(&rec.pcg_state_after_gym),
            "{label}: after gym"
        );

        let mut gen = Generator::from_seed_sequence(&seq);
        for (i, (op, expected)) in fixture.mixed_ops.iter().zip(&rec.mixed).enumerate() {
            assert_eq!(
                &run_op(&mut gen, op),
                expected,
                "{label}: mixed op {i} {op:?}"
            );
        }
        assert_eq!(
            gen.state(),
            state(&rec.pcg_state_after_mixed),
            "{label}: after mixed"
        );
    }
}

/// Checks spawn keys, spawned children, wide entropy, word arrays and pool
/// sizes against numpy.
#[test]
fn seed_sequence_variants_match_numpy() {
    let fixture = load();
    let mut spawned = SeedSequence::new(42);
    let mut children = spawned.spawn(3);
    children.extend(spawned.spawn(2));
    let grandchildren = children[1].spawn(2);
    for rec in &fixture.seed_sequences {
        let label = &rec.label;
        let seq = SeedSequence::from_parts(
            rec.entropy_words.clone(),
            rec.spawn_key.clone(),
            rec.pool_size,
        );
        assert_eq!(seq.pool(), rec.pool, "{label}: pool");
        assert_eq!(seq.generate_state_u32(8), rec.state_u32x8, "{label}: u32x8");
        assert_eq!(seq.generate_state_u64(4), rec.state_u64x4, "{label}: u64x4");
        let mut bits = Pcg64::from_seed_sequence(&seq);
        let raw: Vec<u64> = (0..rec.raw.len()).map(|_| bits.next_u64()).collect();
        assert_eq!(raw, rec.raw, "{label}: raw");

        if let Some(i) = label.strip_prefix("42 spawn child 1 grandchild ") {
            let child = &grandchildren[i.parse::<usize>().expect("index")];
            assert_eq!(child.pool(), rec.pool, "{label}: via spawn");
        } else if let Some(i) = label.strip_prefix("42 spawn child ") {
            let child = &children[i.parse::<usize>().expect("index")];
            assert_eq!(child.pool(), rec.pool, "{label}: via spawn");
        }
    }
}
