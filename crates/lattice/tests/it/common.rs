//! Helpers: small specs and lattices.

use roughtraj_lattice::{Lattice, LatticeProblem, LatticeSpec, NoProgress, Shard};

/// A small flat spec (8 uniform headings, 0.25 m grid, a 0.9–1.3 m band), with `extra` TOML
/// appended (sections that the base does not have, or replacing keys is not possible: keep
/// `extra` to new sections).
pub fn spec_text(headings: &str, extra: &str) -> String {
    format!(
        r#"
[grid]
resolution_m = 0.25

[headings]
{headings}

[ends]
kind = "band"
min_radius_m = 0.9
max_radius_m = 1.3
max_heading_change_rad = 0.8

[motion]
start_speed_m_s = 0.5

{extra}
"#
    )
}

pub fn spec(headings: &str, extra: &str) -> LatticeSpec {
    LatticeSpec::from_toml_str(&spec_text(headings, extra), "test.toml".as_ref()).unwrap()
}

pub fn lattice(spec: LatticeSpec) -> (LatticeProblem, Lattice) {
    let problem = LatticeProblem::new(spec, ".".as_ref()).unwrap();
    let results = problem.solve_flat(Shard::ALL, &NoProgress);
    let lattice = problem.assemble(&results).unwrap();
    (problem, lattice)
}

pub const UNIFORM8: &str = "kind = \"uniform\"\ncount = 8";
pub const NAV2_16: &str = "kind = \"square_perimeter\"\ncount = 16";
