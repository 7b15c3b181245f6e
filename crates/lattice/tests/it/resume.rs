//! Resumable runs: shards written as they are solved, reused on a restart, merged into the
//! same result as one uninterrupted run.

use std::path::PathBuf;

use roughtraj_lattice::resume::{ResumeReport, run_resumable, shard_path};
use roughtraj_lattice::{LatticeProblem, NoProgress, RunOutput, Shard, run};

use crate::common::{UNIFORM8, spec, spec_text};

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roughtraj-lattice-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_resumed_run_reuses_the_shards_on_disk_and_gives_the_uninterrupted_result() {
    let problem = LatticeProblem::new(
        spec(UNIFORM8, "[filters]\nmax_per_heading = 4\n"),
        ".".as_ref(),
    )
    .unwrap();
    let whole = run(&problem, Shard::ALL, &NoProgress).unwrap();
    let dir = fresh_dir("resume");
    let (first, report) = run_resumable(&problem, &dir, 3, &NoProgress).unwrap();
    assert_eq!(first, whole);
    assert_eq!(
        report,
        ResumeReport {
            chunks: 3,
            reused: 0,
            solved: 3
        }
    );
    // "interrupted": shard 2 never written; shard 1 carries a mark the solver would not write
    // (an iteration count of 999 on every converged job), so reusing it shows in the result
    let paths: Vec<PathBuf> = (0..3).map(|i| shard_path(&dir, i, 3)).collect();
    let shard2 = std::fs::read_to_string(&paths[2]).unwrap();
    std::fs::remove_file(&paths[2]).unwrap();
    let mut doctored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&paths[1]).unwrap()).unwrap();
    for r in doctored["flat"].as_array_mut().unwrap() {
        if r["outcome"]["status"] == "converged" {
            r["outcome"]["iterations"] = 999.into();
        }
    }
    std::fs::write(&paths[1], doctored.to_string()).unwrap();
    let (second, report) = run_resumable(&problem, &dir, 3, &NoProgress).unwrap();
    assert_eq!(
        report,
        ResumeReport {
            chunks: 3,
            reused: 2,
            solved: 1
        }
    );
    // the missing shard is solved again to the same file
    assert_eq!(std::fs::read_to_string(&paths[2]).unwrap(), shard2);
    let (RunOutput::Flat(a), RunOutput::Flat(b)) = (&whole, &second) else {
        panic!("flat lattices expected");
    };
    assert!(a.primitives.iter().all(|p| p.iterations != 999));
    assert!(
        b.primitives.iter().any(|p| p.iterations == 999),
        "shard 1 was not reused"
    );
    assert_eq!(a.primitives.len(), b.primitives.len());
    for (p, q) in a.primitives.iter().zip(&b.primitives) {
        let mut q = q.clone();
        if q.iterations == 999 {
            q.iterations = p.iterations;
        }
        assert_eq!(*p, q);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_shard_file_of_another_spec_is_refused_not_replaced() {
    let problem = LatticeProblem::new(spec(UNIFORM8, ""), ".".as_ref()).unwrap();
    let dir = fresh_dir("resume-other");
    std::fs::create_dir_all(&dir).unwrap();
    let other = LatticeProblem::new(
        roughtraj_lattice::LatticeSpec::from_toml_str(
            &spec_text(UNIFORM8, "").replace("start_speed_m_s = 0.5", "start_speed_m_s = 0.4"),
            "o.toml".as_ref(),
        )
        .unwrap(),
        ".".as_ref(),
    )
    .unwrap();
    let (_, _) = run_resumable(&other, &dir, 2, &NoProgress).unwrap();
    let before = std::fs::read_to_string(shard_path(&dir, 0, 2)).unwrap();
    let err = run_resumable(&problem, &dir, 2, &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("different spec") && err.contains("shard-0000-of-0002"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(shard_path(&dir, 0, 2)).unwrap(),
        before
    );
    // another split of the same spec is not mixed in either
    let err = run_resumable(&other, &dir, 3, &NoProgress);
    assert!(err.is_ok(), "a 3-way split uses its own files: {err:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
