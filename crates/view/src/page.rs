//! The page: its data (serialised to JSON) and the HTML document that inlines it with three.js
//! and the page's own script and style (`web/`).

use base64::Engine as _;
use roughtraj_forward::Trajectory;
use roughtraj_terrain::Terrain;
use serde::Serialize;

use crate::mesh::{HeightMesh, NO_DATA, Region, nice_contour_interval};
use crate::{Scene, ViewError, ViewOptions};

/// The vendored three.js release (npm `three`, `web/vendor/three/`).
pub const THREE_VERSION: &str = "0.185.0";

const TEMPLATE: &str = include_str!("../web/view.html");
const STYLE: &str = include_str!("../web/view.css");
const SCRIPT: &str = include_str!("../web/view.js");
const THREE_CORE: &str = include_str!("../web/vendor/three/three.core.min.js");
const THREE_MODULE: &str = include_str!("../web/vendor/three/three.module.min.js");
const ORBIT_CONTROLS: &str = include_str!("../web/vendor/three/OrbitControls.js");
const THREE_LICENSE: &str = include_str!("../web/vendor/three/LICENSE");

/// The import specifier by which three.module.min.js loads its core, and the bare name the page's
/// import map gives the core instead (a module loaded from a `data:` URL cannot resolve a
/// relative specifier).
const CORE_RELATIVE: &str = "from\"./three.core.min.js\"";
const CORE_BARE: &str = "from\"three/core\"";

/// Contour lines aimed at over the terrain's height range.
const CONTOUR_LINES: usize = 12;

/// A posture marker: world pose and the terrain height under it (None off the map).
#[derive(Debug, Serialize)]
struct Posture {
    x: f64,
    y: f64,
    yaw: f64,
    z: Option<f64>,
}

#[derive(Debug, Serialize)]
pub(crate) struct TerrainData {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    z_min: f64,
    z_max: f64,
    z_step: f64,
    no_data: u16,
    /// Little-endian u16 heights, row-major (y rows of x), base64.
    heights_u16le_base64: String,
    contour_interval_m: f64,
}

/// The animated trajectory, column by column (exact f64 values).
#[derive(Debug, Serialize)]
struct TrajectoryData {
    joint_names: Vec<&'static str>,
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    roll: Vec<f64>,
    pitch: Vec<f64>,
    yaw: Vec<f64>,
    v: Vec<f64>,
    omega: Vec<f64>,
    /// Joint angles per sample, in `joint_names` order, rad.
    joints: Vec<Vec<f64>>,
}

/// A polyline in the world; None breaks it (a point off the map).
type Path = Vec<Option<[f64; 3]>>;

/// Everything the page's script reads (`<script type="application/json" id="roughtraj-data">`).
#[derive(Debug, Serialize)]
pub(crate) struct ViewData<'a> {
    format: &'static str,
    kind: &'static str,
    title: &'a str,
    terrain: TerrainData,
    rover: crate::rover::RoverData<'a>,
    trajectory: TrajectoryData,
    /// The 2D solution as the flat planner predicts it, draped on the terrain.
    flat_solution: Option<Path>,
    /// The 2D solution driven on the terrain (the "2D miss" motion).
    flat_on_terrain: Option<Path>,
    start: Posture,
    goal: Posture,
    /// The hazards per sample (colour of the path, readout rows, lifted wheels).
    #[serde(skip_serializing_if = "Option::is_none")]
    hazards: Option<crate::hazards::HazardData<'a>>,
}

pub(crate) fn finite(what: &'static str, value: f64) -> Result<f64, ViewError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ViewError::NonFinite { what, value })
    }
}

impl<'a> ViewData<'a> {
    pub(crate) fn new(scene: &Scene<'a>, options: &ViewOptions) -> Result<Self, ViewError> {
        scene.rover.validate()?;
        let trajectory = trajectory_data(scene.trajectory)?;
        if let Some(h) = scene.hazards {
            h.check(trajectory.t.len())?;
        }
        let terrain = scene.terrain;
        let flat_solution = scene.flat_solution.map(|t| draped(t, terrain));
        let flat_on_terrain = scene.flat_on_terrain.map(|t| {
            t.samples
                .iter()
                .map(|s| [s.x, s.y, s.z])
                .map(|p| p.iter().all(|v| v.is_finite()).then_some(p))
                .collect::<Path>()
        });
        let mut points: Vec<(f64, f64)> = trajectory
            .x
            .iter()
            .zip(&trajectory.y)
            .map(|(x, y)| (*x, *y))
            .collect();
        for path in [&flat_solution, &flat_on_terrain].into_iter().flatten() {
            points.extend(path.iter().flatten().map(|p| (p[0], p[1])));
        }
        let (start, goal) = (scene.start, scene.goal);
        for (what, v) in [
            ("start x", start.x),
            ("start y", start.y),
            ("start yaw", start.yaw),
            ("goal x", goal.x),
            ("goal y", goal.y),
            ("goal yaw", goal.yaw),
        ] {
            finite(what, v)?;
        }
        points.extend([(start.x, start.y), (goal.x, goal.y)]);
        let domain = terrain.domain();
        // The trajectory has at least one finite sample (checked above), so a region exists
        // unless it lies entirely off a bounded map.
        let region = Region::around(points, options.margin_m, options.margin_fraction, &domain)
            .ok_or_else(|| {
                let (x, y) = (trajectory.x[0], trajectory.y[0]);
                ViewError::NoTerrain {
                    x_min: x,
                    x_max: x,
                    y_min: y,
                    y_max: y,
                }
            })?;
        let mesh = HeightMesh::sample(terrain, region, options)?;
        let posture = |p: roughtraj_suspension::PlanarPose| Posture {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
            z: terrain.height(p.x, p.y).ok(),
        };
        Ok(Self {
            format: "roughtraj-view/1",
            kind: "plan",
            title: scene.title,
            terrain: terrain_data(&mesh),
            rover: scene.rover.data(),
            trajectory,
            flat_solution,
            flat_on_terrain,
            start: posture(start),
            goal: posture(goal),
            hazards: scene.hazards.map(crate::hazards::HazardData::new),
        })
    }
}

impl From<roughtraj_suspension::GeometryError> for ViewError {
    fn from(e: roughtraj_suspension::GeometryError) -> Self {
        match e {
            roughtraj_suspension::GeometryError::BadRadius { radius_m, .. } => {
                ViewError::NonFinite {
                    what: "the wheel radius (or it is not positive)",
                    value: radius_m,
                }
            }
            _ => ViewError::InvalidOption {
                field: "rover",
                reason: "the rocker-bogie geometry has a non-finite offset or an inverted joint limit",
            },
        }
    }
}

fn trajectory_data(t: &Trajectory) -> Result<TrajectoryData, ViewError> {
    if t.samples.is_empty() {
        return Err(ViewError::EmptyTrajectory);
    }
    let n = t.samples.len();
    let mut d = TrajectoryData {
        joint_names: t.joint_names.clone(),
        t: Vec::with_capacity(n),
        x: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        z: Vec::with_capacity(n),
        roll: Vec::with_capacity(n),
        pitch: Vec::with_capacity(n),
        yaw: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        omega: Vec::with_capacity(n),
        joints: Vec::with_capacity(n),
    };
    for (index, s) in t.samples.iter().enumerate() {
        let c = s
            .configuration
            .as_ref()
            .ok_or(ViewError::MissingConfiguration { index })?;
        d.t.push(finite("sample t", s.t)?);
        d.x.push(finite("sample x", s.x)?);
        d.y.push(finite("sample y", s.y)?);
        d.z.push(finite("sample z", s.z)?);
        d.roll.push(finite("sample roll", s.roll)?);
        d.pitch.push(finite("sample pitch", s.pitch)?);
        d.yaw.push(finite("sample yaw", s.yaw)?);
        d.v.push(finite("sample v", s.v)?);
        d.omega.push(finite("sample omega", s.omega)?);
        let joints = c
            .joints()
            .iter()
            .map(|j| finite("sample joint angle", *j))
            .collect::<Result<Vec<f64>, _>>()?;
        d.joints.push(joints);
    }
    Ok(d)
}

/// The planar path of `t` laid on the terrain (z = h(x, y)); points off the map break it.
fn draped(t: &Trajectory, terrain: &dyn Terrain) -> Path {
    t.samples
        .iter()
        .map(|s| {
            terrain
                .height(s.x, s.y)
                .ok()
                .filter(|z| z.is_finite())
                .map(|z| [s.x, s.y, z])
        })
        .collect()
}

pub(crate) fn terrain_data(mesh: &HeightMesh) -> TerrainData {
    let (z_min, z_step, k) = mesh.quantised();
    let (_, z_max) = mesh.height_range();
    let bytes: Vec<u8> = k.iter().flat_map(|v| v.to_le_bytes()).collect();
    TerrainData {
        x0: mesh.x0,
        y0: mesh.y0,
        dx: mesh.dx,
        dy: mesh.dy,
        nx: mesh.nx,
        ny: mesh.ny,
        z_min,
        z_max,
        z_step,
        no_data: NO_DATA,
        heights_u16le_base64: base64::engine::general_purpose::STANDARD.encode(bytes),
        contour_interval_m: nice_contour_interval(z_max - z_min, CONTOUR_LINES),
    }
}

/// `data:text/javascript;base64,…` for a module's source.
fn module_url(source: &str) -> String {
    format!(
        "data:text/javascript;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(source)
    )
}

/// three.module.min.js with its core import renamed to the bare `three/core`.
pub(crate) fn three_module_source() -> String {
    THREE_MODULE.replace(CORE_RELATIVE, CORE_BARE)
}

/// Escapes text for an HTML element's content or a double-quoted attribute.
fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON that is safe inside a `<script>` element: `</` (which could close it) and `<!--` are
/// written with the JSON escape `\u003c`.
fn json_for_script<T: Serialize>(value: &T) -> Result<String, ViewError> {
    let text = serde_json::to_string(value).map_err(|_| ViewError::NonFinite {
        what: "a value of the page's data",
        value: f64::NAN,
    })?;
    Ok(text.replace('<', "\\u003c"))
}

pub(crate) fn assemble<T: Serialize>(title: &str, data: &T) -> Result<String, ViewError> {
    #[derive(Serialize)]
    struct ImportMap {
        imports: std::collections::BTreeMap<&'static str, String>,
    }
    let imports = [
        ("three", module_url(&three_module_source())),
        ("three/core", module_url(THREE_CORE)),
        (
            "three/addons/controls/OrbitControls.js",
            module_url(ORBIT_CONTROLS),
        ),
    ]
    .into_iter()
    .collect();
    let import_map = json_for_script(&ImportMap { imports })?;
    let data = json_for_script(data)?;
    let license = THREE_LICENSE.replace("--", "- -");
    let html = TEMPLATE
        .replace("{{TITLE}}", &escape_html(title))
        .replace("{{THREE_VERSION}}", THREE_VERSION)
        .replace("{{THREE_LICENSE}}", license.trim())
        .replace("{{STYLE}}", STYLE)
        .replace("{{IMPORT_MAP}}", &import_map)
        .replace("{{DATA}}", &data)
        .replace("{{SCRIPT}}", SCRIPT);
    Ok(html)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vendored_module_imports_its_core_only_through_the_bare_name() {
        assert_eq!(THREE_MODULE.matches(CORE_RELATIVE).count(), 2);
        let m = three_module_source();
        assert!(!m.contains("three.core.min.js"));
        assert_eq!(m.matches(CORE_BARE).count(), 2);
        // Nothing else is imported by a relative or absolute URL.
        assert!(!m.contains("from\"./") && !m.contains("from\"http"));
        assert!(!THREE_CORE.contains("from\"./"));
        assert!(ORBIT_CONTROLS.contains("from 'three'"));
    }

    #[test]
    fn the_page_sources_cannot_close_their_script_elements() {
        for (name, text) in [
            ("view.js", SCRIPT),
            ("view.css", STYLE),
            ("three.core.min.js", THREE_CORE),
            ("OrbitControls.js", ORBIT_CONTROLS),
        ] {
            assert!(!text.to_ascii_lowercase().contains("</script"), "{name}");
        }
        let json = json_for_script(&["</script><!--"]).expect("serialises");
        assert!(!json.contains('<'));
        let back: Vec<String> = serde_json::from_str(&json).expect("parses");
        assert_eq!(back, ["</script><!--"]);
    }

    #[test]
    fn titles_are_escaped() {
        assert_eq!(
            escape_html("a<b> & \"c\""),
            "a&lt;b&gt; &amp; &quot;c&quot;"
        );
    }
}
