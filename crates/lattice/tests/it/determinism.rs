//! Results are bit-identical for any thread count, and shards merge into the same file.

use roughtraj_lattice::{
    LatticeProblem, NoProgress, RunOutput, Shard, ShardFile, merge, output, run,
};

use crate::common::{UNIFORM8, spec, spec_text};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn our_json(problem: &LatticeProblem, out: &RunOutput) -> String {
    match out {
        RunOutput::Flat(l) => output::json(problem.spec(), l, None).unwrap(),
        RunOutput::Terrain(t) => output::json(problem.spec(), &t.lattice, Some(t)).unwrap(),
        RunOutput::Shard(_) => panic!("a shard where a whole run was expected"),
    }
}

/// Runs every shard of `n`, sends each through JSON text (as the CLI does), and merges.
fn sharded(problem: &LatticeProblem, n: usize) -> RunOutput {
    let files: Vec<ShardFile> = (0..n)
        .rev() // merge order does not matter
        .map(|i| {
            let out = run(problem, Shard { index: i, count: n }, &NoProgress).unwrap();
            let RunOutput::Shard(file) = out else {
                panic!("expected a shard")
            };
            serde_json::from_str(&serde_json::to_string(&*file).unwrap()).unwrap()
        })
        .collect();
    merge(problem, &files, &NoProgress).unwrap()
}

#[test]
fn flat_lattice_is_bit_identical_for_one_and_two_threads() {
    let problem = LatticeProblem::new(spec(UNIFORM8, ""), ".".as_ref()).unwrap();
    let one = pool(1).install(|| run(&problem, Shard::ALL, &NoProgress).unwrap());
    let two = pool(2).install(|| run(&problem, Shard::ALL, &NoProgress).unwrap());
    let three = pool(3).install(|| run(&problem, Shard::ALL, &NoProgress).unwrap());
    assert_eq!(our_json(&problem, &one), our_json(&problem, &two));
    assert_eq!(our_json(&problem, &one), our_json(&problem, &three));
}

#[test]
fn flat_shards_merge_into_the_same_file() {
    let problem = LatticeProblem::new(spec(UNIFORM8, ""), ".".as_ref()).unwrap();
    let whole = run(&problem, Shard::ALL, &NoProgress).unwrap();
    let merged = sharded(&problem, 3);
    assert_eq!(our_json(&problem, &whole), our_json(&problem, &merged));
    let (RunOutput::Flat(a), RunOutput::Flat(b)) = (&whole, &merged) else {
        panic!()
    };
    assert_eq!(
        output::nav2_json(a, "2026-01-01").unwrap(),
        output::nav2_json(b, "2026-01-01").unwrap()
    );
}

#[test]
fn a_missing_or_repeated_shard_is_refused() {
    let problem = LatticeProblem::new(spec(UNIFORM8, ""), ".".as_ref()).unwrap();
    let part = |i| match run(&problem, Shard { index: i, count: 2 }, &NoProgress).unwrap() {
        RunOutput::Shard(f) => *f,
        _ => panic!(),
    };
    let (a, b) = (part(0), part(1));
    let err = merge(&problem, std::slice::from_ref(&a), &NoProgress).unwrap_err();
    assert!(err.to_string().contains("shard 1/2 is missing"), "{err}");
    let err = merge(&problem, &[a.clone(), a.clone(), b.clone()], &NoProgress).unwrap_err();
    assert!(err.to_string().contains("given twice"), "{err}");
    // a shard of another spec
    let other = LatticeProblem::new(
        spec(UNIFORM8, "[limits]\nmax_steer_rad = 0.9\n"),
        ".".as_ref(),
    )
    .unwrap();
    let err = merge(&other, &[a, b], &NoProgress).unwrap_err();
    assert!(err.to_string().contains("different spec"), "{err}");
}

fn terrain_spec() -> roughtraj_lattice::LatticeSpec {
    let text = spec_text(
        UNIFORM8,
        r#"
[filters]
max_per_heading = 3

[terrain]
kind = "wave"
amplitude = 0.1
kx = 1.3
ky = 0.8

[region]
cells = [[0, 0], [3, 1]]
headings = [0, 1]
"#,
    );
    roughtraj_lattice::LatticeSpec::from_toml_str(&text, "t.toml".as_ref()).unwrap()
}

#[test]
fn terrain_sets_are_bit_identical_across_threads_and_shards() {
    let problem = LatticeProblem::new(terrain_spec(), ".".as_ref()).unwrap();
    let one = pool(1).install(|| run(&problem, Shard::ALL, &NoProgress).unwrap());
    let two = pool(2).install(|| run(&problem, Shard::ALL, &NoProgress).unwrap());
    let a = our_json(&problem, &one);
    assert_eq!(a, our_json(&problem, &two));
    let merged = pool(2).install(|| sharded(&problem, 2));
    assert_eq!(a, our_json(&problem, &merged));
    let RunOutput::Terrain(t) = one else { panic!() };
    assert_eq!(output::terrain_csv(&t).unwrap(), {
        let RunOutput::Terrain(m) = merged else {
            panic!()
        };
        output::terrain_csv(&m).unwrap()
    });
}
