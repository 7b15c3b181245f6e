//! Spec validation: messages name the field.

use roughtraj_lattice::{LatticeError, LatticeSpec};

use crate::common::{UNIFORM8, spec_text};

fn parse(text: &str) -> Result<LatticeSpec, LatticeError> {
    LatticeSpec::from_toml_str(text, "bad.toml".as_ref())
}

#[test]
fn unknown_fields_are_errors_naming_the_field() {
    let err = parse(&spec_text(UNIFORM8, "[motion2]\nx = 1\n")).unwrap_err();
    assert!(err.to_string().contains("motion2"), "{err}");
    let text = spec_text(UNIFORM8, "").replace("resolution_m", "resolution");
    let err = parse(&text).unwrap_err();
    assert!(err.to_string().contains("resolution"), "{err}");
}

#[test]
fn invalid_values_name_the_field() {
    let cases = [
        (
            spec_text(UNIFORM8, "").replace("resolution_m = 0.25", "resolution_m = -1"),
            "grid.resolution_m",
        ),
        (
            spec_text("kind = \"uniform\"\ncount = 7", ""),
            "headings.count",
        ),
        (
            spec_text("kind = \"square_perimeter\"\ncount = 12", ""),
            "headings.count",
        ),
        (
            spec_text(UNIFORM8, "").replace("max_radius_m = 1.3", "max_radius_m = 0.5"),
            "ends.max_radius_m",
        ),
        (
            spec_text(UNIFORM8, "").replace("start_speed_m_s = 0.5", "start_speed_m_s = -0.5"),
            "motion.start_speed_m_s",
        ),
        (
            spec_text(UNIFORM8, "[limits]\nmax_steer_rad = 0\n"),
            "limits.max_steer_rad",
        ),
        (
            spec_text(UNIFORM8, "[filters]\nmax_per_heading = 0\n"),
            "filters.max_per_heading",
        ),
        (
            spec_text(UNIFORM8, "[terrain]\nkind = \"plane\"\n"),
            "region",
        ),
        (
            spec_text(UNIFORM8, "[region]\ncells = [[0, 0]]\n"),
            "region",
        ),
    ];
    for (text, field) in cases {
        let err = parse(&text).unwrap_err();
        assert!(
            matches!(err, LatticeError::Invalid { .. }),
            "{field}: {err}"
        );
        assert!(
            err.to_string().contains(field),
            "expected `{field}` in: {err}"
        );
    }
}

#[test]
fn explicit_lists_cover_other_headings_by_symmetry_or_are_refused() {
    let list = |starts: &str| {
        spec_text(UNIFORM8, "").replace(
            "kind = \"band\"\nmin_radius_m = 0.9\nmax_radius_m = 1.3\nmax_heading_change_rad = 0.8",
            &format!("kind = \"list\"\n{starts}"),
        )
    };
    // headings 0 and 1 reach all eight by quarter turns and mirrors
    let text = list(
        "starts = [{ heading = 0, ends = [[4, 0, 0], [4, 1, 1], [4, -1, 7]] }, { heading = 1, ends = [[3, 3, 1], [2, 4, 2], [4, 2, 0]] }]",
    );
    let spec = parse(&text).unwrap();
    let problem = roughtraj_lattice::LatticeProblem::new(spec, ".".as_ref()).unwrap();
    assert_eq!(problem.flat_jobs().len(), 6);
    // heading 0 alone cannot reach the odd headings
    let text = list("starts = [{ heading = 0, ends = [[4, 0, 0]] }]");
    let err =
        roughtraj_lattice::LatticeProblem::new(parse(&text).unwrap(), ".".as_ref()).unwrap_err();
    assert!(
        err.to_string().contains("heading 1 is neither listed"),
        "{err}"
    );
    // an end heading out of range
    let err = parse(&list("starts = [{ heading = 0, ends = [[4, 0, 9]] }]")).unwrap_err();
    assert!(err.to_string().contains("ends.starts.ends"), "{err}");
}
