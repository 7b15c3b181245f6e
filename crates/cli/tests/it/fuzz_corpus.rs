//! The fuzz targets' committed corpora (`fuzz/corpus/<target>/`, and crashes turned regression
//! inputs in `fuzz/regressions/<target>/`) replayed through the same entry points as plain
//! tests, plus a few hundred deterministic byte mutations of each input: CI exercises every
//! target without a nightly toolchain (`cargo xtask fuzz` runs the real fuzzer).

use std::path::Path;

use roughtraj_cli::fuzzing::TARGETS;
use roughtraj_testkit::SeededRng;

use crate::common::workspace;

fn inputs(dir: &Path) -> Vec<Vec<u8>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// Flips, inserts, deletes or duplicates a few bytes.
fn mutate(input: &[u8], rng: &mut SeededRng) -> Vec<u8> {
    let mut v = input.to_vec();
    const INTERESTING: &[&[u8]] = &[
        b"1e308",
        b"-0",
        b"nan",
        b"inf",
        b"18446744073709551615",
        b"\"",
        b"[",
        b"{",
        b",",
        b"\n",
        b"=",
        b"0",
        b"-1",
        b"1e-320",
    ];
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(4) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.below(8);
            }
            1 => {
                let token = INTERESTING[rng.below(INTERESTING.len())];
                v.splice(at..at, token.iter().copied());
            }
            2 if !v.is_empty() => {
                let end = (at + 1 + rng.below(8)).min(v.len());
                v.drain(at.min(end)..end);
            }
            _ => {
                let end = (at + rng.below(16)).min(v.len());
                let piece = v[at.min(end)..end].to_vec();
                v.splice(at..at, piece);
            }
        }
    }
    v
}

#[test]
fn every_fuzz_target_survives_its_corpus_and_mutations_of_it() {
    let root = workspace().join("fuzz");
    for (name, target) in TARGETS {
        let mut corpus = inputs(&root.join("corpus").join(name));
        corpus.extend(inputs(&root.join("regressions").join(name)));
        assert!(!corpus.is_empty(), "no corpus for fuzz target {name}");
        for input in &corpus {
            target(input);
        }
        // The structured target runs whole plans: fewer mutations.
        let rounds = if name == "settle_plan" { 8 } else { 300 };
        // A fixed sequence per target, so a failure reproduces.
        let mut rng = SeededRng::new(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64);
        for k in 0..rounds {
            let input = &corpus[k % corpus.len()];
            target(&mutate(input, &mut rng));
        }
    }
}
