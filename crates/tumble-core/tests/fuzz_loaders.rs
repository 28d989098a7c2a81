//! Stable-Rust fuzzing of every loader: thousands of byte-level mutations of the built-in files
//! (flips, deletions, insertions of hostile tokens, splices), made deterministically from a
//! fixed seed, each run through a `tumble_core::fuzz` entry point under `catch_unwind`; no
//! input may panic. Also the regressions found by cargo fuzz (crates/tumble-core/fuzz/).

use std::panic::{catch_unwind, AssertUnwindSafe};

use tumble_core::{builtin, fuzz};

/// Mutated cases per entry point (fewer in an unoptimised build, to keep it quick).
const CASES: usize = if cfg!(debug_assertions) { 2_000 } else { 10_000 };

/// Tokens that break careless loaders.
const TOKENS: &[&str] = &[
    "nan", "-nan", "inf", "+inf", "-inf", "-1", "0", "-0.0", "1e308", "-1e308", "1e-320", "1e9", "1e12", "1000000",
    "99999999999999999999", "\"", "'", "'''", "\"\"\"", "[", "]", "{", "}", "[[", "]]", ",", "=", ".", "\n", "#",
    "\\u", "\\", "\u{e9}", "\u{0}", "\u{feff}", "[[link]]", "[[joint]]", "[[point]]", "[[primitive]]", "[prune]",
    "[let]", "[search]", "[sim]\ndt = 1e-6\n", "(", ")", "^", "pi", "1/0", "0/0", "sqrt(-1)", "log(0)", "theta", "x",
    "true", "null", "[]", "{}", ":", "-", "+", "e", "E", "9", "\t", "\r\n",
];

/// splitmix64: a small, fixed generator, so the cases are the same on every run and machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

/// One to four mutations of a seed (with, sometimes, a splice of another seed).
fn mutate(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut b = seeds[rng.below(seeds.len())].clone();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(8) {
            // flip a bit
            0 if !b.is_empty() => {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            // delete a run
            1 if !b.is_empty() => {
                let len = 1 + rng.below(16.min(b.len() - at.min(b.len() - 1)));
                let at = at.min(b.len() - 1);
                b.drain(at..(at + len).min(b.len()));
            }
            // replace a number (or any word) by a hostile token
            2 | 3 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                let start = (at..b.len()).find(|&i| b[i].is_ascii_digit() || b[i] == b'"').unwrap_or(at.min(b.len()));
                let end = (start..b.len()).find(|&i| !(b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'-')).unwrap_or(b.len());
                let end = end.max(start);
                b.splice(start..end, t.iter().copied());
            }
            // insert a hostile token
            4 | 5 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
            // splice: this seed's head, another's tail
            6 => {
                let other = &seeds[rng.below(seeds.len())];
                let from = rng.below(other.len() + 1);
                b.truncate(at);
                b.extend_from_slice(&other[from..]);
            }
            // repeat a line many times
            _ => {
                let start = b[..at].iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
                let end = b[at..].iter().position(|&c| c == b'\n').map_or(b.len(), |i| at + i + 1);
                let line = b[start..end].to_vec();
                let times = 1 + rng.below(200);
                for _ in 0..times {
                    b.splice(end..end, line.iter().copied());
                }
            }
        }
    }
    b
}

fn sources(list: &[(&str, &str)]) -> Vec<Vec<u8>> {
    list.iter().map(|(_, s)| s.as_bytes().to_vec()).collect()
}

/// The JSON inputs seeds: the first byte picks the task (even: flip, odd: luxo).
fn input_seeds() -> Vec<Vec<u8>> {
    [
        "\0[{\"targets\": [0.5]}, {\"targets\": [-1.25]}, {\"targets\": [2.0]}]",
        "\x01[{\"primitive\": 0}, {\"primitive\": 4}, {\"primitive\": 2}]",
        "\0[]",
        "\x01[\n  {\"primitive\": 1},\n  {\"primitive\": 3}\n]",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect()
}

/// Run `entry` on the seeds and on CASES mutations of them; panics are collected, then reported.
fn run(name: &str, seed: u64, seeds: Vec<Vec<u8>>, entry: fn(&[u8])) {
    let mut rng = Rng(seed);
    let mut failures = Vec::new();
    let cases: Vec<Vec<u8>> = seeds.iter().cloned().chain((0..CASES).map(|_| mutate(&mut rng, &seeds))).collect();
    for case in &cases {
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| entry(case))) {
            let msg = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            failures.push((msg, String::from_utf8_lossy(case).into_owned()));
        }
    }
    if let Some((msg, input)) = failures.first() {
        panic!("{name}: {} of {} inputs panicked; the first with {msg:?} on input {input:?}", failures.len(), cases.len());
    }
}

#[test]
fn mutated_figures_never_panic() {
    run("figure", 1, sources(builtin::FIGURES), fuzz::figure);
}

#[test]
fn mutated_terrains_never_panic() {
    run("terrain", 2, sources(builtin::TERRAINS), fuzz::terrain);
}

#[test]
fn mutated_tasks_never_panic() {
    run("task", 3, sources(builtin::TASKS), fuzz::task);
}

#[test]
fn mutated_inputs_never_panic() {
    run("inputs", 4, input_seeds(), fuzz::inputs);
}

/// The mutations really reach past the parsers: a good share of the mutated files still load.
#[test]
fn the_mutations_reach_past_the_parsers() {
    let mut rng = Rng(3);
    let seeds = sources(builtin::TASKS);
    let loaded = (0..300)
        .filter(|_| {
            let src = String::from_utf8_lossy(&mutate(&mut rng, &seeds)).into_owned();
            tumble_core::task::parse_task(&src, "t", &Default::default()).is_ok()
        })
        .count();
    assert!(loaded > 30, "only {loaded} of 300 mutated tasks loaded");
}
