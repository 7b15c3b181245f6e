//! Lattice throughput on one thread: flat-ground primitives (the Nav2 example spec) and
//! rough-terrain primitives of 1–2 m solved with the full 3D model (criterion reports
//! elements/s = primitives per second per core).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use roughtraj_lattice::{LatticeProblem, LatticeSpec, NoProgress, Shard};

fn problem(path: &str) -> LatticeProblem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path);
    let spec = LatticeSpec::from_path(&path).expect("the example spec parses");
    LatticeProblem::new(spec, path.parent().expect("a directory")).expect("the spec builds")
}

const ROUGH: &str = r#"
[grid]
resolution_m = 0.25
[headings]
kind = "uniform"
count = 8
[ends]
kind = "band"
min_radius_m = 1.0
max_radius_m = 2.0
max_heading_change_rad = 0.8
[filters]
max_per_heading = 5
[motion]
start_speed_m_s = 0.5
[terrain]
kind = "sum"
terms = [
  { kind = "wave", amplitude = 0.35, kx = 0.8, ky = 0.3 },
  { kind = "wave", amplitude = 0.12, kx = 1.7, ky = 1.3, phase_x = 0.5, phase_y = 1.0 },
]
[region]
cells = [[0, 0], [5, 3]]
headings = [0, 1]
"#;

fn lattice(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut group = c.benchmark_group("lattice");
    group.sample_size(10);

    let flat = problem("examples/lattice-rocky7-flat.toml");
    group.throughput(Throughput::Elements(flat.flat_jobs().len() as u64));
    group.bench_function("flat_primitives_1_thread", |b| {
        b.iter(|| pool.install(|| flat.solve_flat(Shard::ALL, &NoProgress)))
    });

    let spec = LatticeSpec::from_toml_str(ROUGH, "rough.toml".as_ref()).expect("spec");
    let rough = LatticeProblem::new(spec, ".".as_ref()).expect("problem");
    let results = rough.solve_flat(Shard::ALL, &NoProgress);
    let set = rough.assemble(&results).expect("flat lattice");
    let jobs = rough.terrain_jobs(&set).len();
    group.throughput(Throughput::Elements(jobs as u64));
    group.bench_function("rough_primitives_1_thread", |b| {
        b.iter(|| pool.install(|| rough.solve_terrain(&set, Shard::ALL, &NoProgress)))
    });
    group.finish();
}

criterion_group!(benches, lattice);
criterion_main!(benches);
