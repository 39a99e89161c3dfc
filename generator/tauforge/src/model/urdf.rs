//! URDF → [`Model`], with Pinocchio 4.1's semantics and strict validation.
//!
//! Loading runs in passes, each with its own kind of error:
//!
//! 1. **XML scan** (`roxmltree`): malformed XML (with line and column), the
//!    root element, required elements and attributes, joint types (so that
//!    `type="hinge"` is reported by name rather than as a serde error),
//!    duplicate names, and every numeric attribute actually written in the
//!    file (NaN, ±inf, not a number, wrong count). Line numbers of links and
//!    joints are kept for the later passes.
//! 2. **Structured parse** (`urdf-rs`): the values themselves.
//! 3. **Graph**: unknown links, two parents, roots, cycles.
//! 4. **Inertias of links**: negative mass, non-PSD tensors and the triangle
//!    inequality (the last two a warning with [`LoadOptions::lenient`]).
//! 5. **Tree building**: an explicit-stack depth-first walk from the root,
//!    siblings in byte order of their joint names, fixed joints merged into
//!    their parent body. This is exactly the order of Pinocchio's recursive
//!    `parseTree` (urdfdom keeps joints in a `std::map` keyed by name, so each
//!    link's `child_links` come sorted by joint name).
//! 6. **Bodies**: the merged inertias are checked again, mimic joints are
//!    resolved, and the joint-space inertia at q = 0 is checked for
//!    singularity (an error, a warning with [`LoadOptions::lenient`]) or
//!    near-singularity (a warning).
//!
//! Nothing recurses on the depth of the tree, so a 100 000-link chain loads.

use std::collections::HashMap;
use std::path::Path;

pub use super::error::ModelError;
pub use super::pose::rpy_to_rot;
use super::pose::{congruence6, force_transform, inertia_tensor, spatial_inertia, InertiaDefects, Mat3, Mat6};
use super::{BaseKind, Body, BodyInertia, Frame, FrameKind, JointKind, Limits, Mimic, Model, Pose};

/// Options of [`load`] and [`parse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadOptions {
    /// Attach the root link to the world with a free-flyer joint named
    /// `"root_joint"` (default `true`). When `false`, the root link *is* the
    /// world: its inertia, and that of links fixed to it, is left out.
    pub floating_base: bool,
    /// Couple mimic joints to their masters (default `false`, Pinocchio's
    /// default: a mimic joint is then an independent DoF).
    pub couple_mimic: bool,
    /// Gravity in the world frame (default `[0, 0, −9.81]`).
    pub gravity: [f64; 3],
    /// Accept what Pinocchio accepts (default `false`; the CLI's
    /// `--lenient`): inertia tensors that break the triangle inequality or
    /// are not positive semi-definite, and a singular joint-space inertia M,
    /// become [`Model::warnings`] instead of errors (Pinocchio loads all of
    /// them). Negative masses are errors either way.
    pub lenient: bool,
}

impl LoadOptions {
    /// The options of the three loader switches every front end has (the
    /// CLI's `--fixed-base`, `--couple-mimic` and `--lenient`, the config
    /// file's `fixed_base`, `couple_mimic` and `lenient`, an emitted crate's
    /// `[package.metadata.tauforge]`), the rest (gravity) at its default:
    /// the one place they become [`LoadOptions`].
    pub fn from_flags(fixed_base: bool, couple_mimic: bool, lenient: bool) -> Self {
        LoadOptions {
            floating_base: !fixed_base,
            couple_mimic,
            lenient,
            ..LoadOptions::default()
        }
    }
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            floating_base: true,
            couple_mimic: false,
            gravity: [0.0, 0.0, -9.81],
            lenient: false,
        }
    }
}

/// Relative tolerance on an inertia tensor's own trace for the PSD and
/// triangle-inequality checks: covers rounding in exporters and in our
/// rotations.
const INERTIA_REL_TOL: f64 = 1e-9;
/// A defect smaller than this fraction of the largest link inertia (trace)
/// of the robot is negligible for its dynamics: warned about, not rejected.
/// Real robots need it: hyq's feet (like the bases of anymal, b1 and go1,
/// and tiago's antennas) are 1e-6 kg placeholder links with
/// `ixx = ixy = … = izz = 1e-6`, a tensor whose principal moments
/// (3e-6, 0, 0) break the triangle inequality by their whole trace; that is
/// 1.6e-7 of hyq's largest link inertia and 2e-5 of go1's.
const INERTIA_ROBOT_SLACK: f64 = 1e-4;
/// Appended to the errors that `--lenient` turns into warnings.
const LENIENT_HINT: &str = "; --lenient (LoadOptions::lenient) loads it with a warning";
/// Appended to those warnings.
const LENIENT_NOTE: &str = " (accepted by --lenient)";

/// Below this, relative to the natural scale (see [`check_mass_matrix`]), a
/// quantity is zero up to rounding: the mass matrix is singular.
const SINGULAR_REL: f64 = 1e-12;
/// Below this, relative to the largest joint of its kind, a joint's inertia
/// is worth a warning.
const NEAR_MASSLESS_REL: f64 = 1e-9;
/// Below this, relative to the same inertia with the child joints locked,
/// the articulated inertia is worth a warning.
const NEAR_SINGULAR_REL: f64 = 1e-9;

/// Loads a URDF file. Errors name `path` as the file.
pub fn load(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let xml = std::fs::read_to_string(path)
        .map_err(|e| ModelError::new(name.clone(), None, "file", format!("cannot read: {e}")))?;
    parse(&xml, &name, opts)
}

/// Parses URDF text. `source_name` is the file name used in errors.
pub fn parse(xml: &str, source_name: &str, opts: &LoadOptions) -> Result<Model, ModelError> {
    let cx = Cx { file: source_name };
    if !opts.gravity.iter().all(|g| g.is_finite()) {
        return Err(cx.err(None, "LoadOptions", format!("gravity {:?} is not finite", opts.gravity)));
    }
    let scan = scan_xml(xml, &cx)?;
    // urdf-rs reads only what dynamics needs: it is stricter than urdfdom on
    // visuals (e.g. it rejects the `<texture/>` without filename of icub's
    // and romeo's files), and those were already checked by the scan.
    let robot = urdf_rs::read_from_string(&strip_ranges(xml, &scan.cosmetic)).map_err(|e| {
        cx.err(
            Some(scan.robot_line),
            "robot",
            format!("urdf-rs could not read the file: {e}"),
        )
    })?;
    let (links, joints) = merge_parsed(&scan, &robot, &cx)?;
    let graph = check_graph(&scan, &links, &joints, &cx)?;
    let mut warnings = Vec::new();
    let policy = Policy {
        slack: INERTIA_ROBOT_SLACK * links.iter().fold(0.0_f64, |s, l| s.max(l.defects.trace)),
        lenient: opts.lenient,
    };
    for l in &links {
        check_link_inertia(l, policy, &cx, &mut warnings)?;
    }
    let mut built = build_tree(&links, &joints, &graph, opts, &cx)?;
    for (b, body_links) in built.body_links.iter().enumerate() {
        let line = built.body_joint[b].map_or(Some(links[graph.root].line), |j| Some(joints[j].line));
        check_body_inertia(&built.bodies[b], body_links, &links, line, policy, &cx, &mut warnings)?;
    }
    resolve_mimics(&mut built, &joints, opts, &cx, &mut warnings)?;
    check_mass_matrix(&built, &joints, opts, &cx, &mut warnings)?;
    let nq = built
        .bodies
        .iter()
        .filter(|b| b.mimic.is_none())
        .map(|b| b.kind.nq())
        .sum();
    let nv = built
        .bodies
        .iter()
        .filter(|b| b.mimic.is_none())
        .map(|b| b.kind.nv())
        .sum();
    Ok(Model {
        name: scan.robot_name,
        base: if opts.floating_base {
            BaseKind::Floating
        } else {
            BaseKind::Fixed
        },
        bodies: built.bodies,
        frames: built.frames,
        nq,
        nv,
        gravity: opts.gravity,
        warnings,
    })
}

/// Error context: the file name.
struct Cx<'a> {
    file: &'a str,
}

impl Cx<'_> {
    fn err(&self, line: Option<u32>, element: impl Into<String>, reason: impl Into<String>) -> ModelError {
        ModelError::new(self.file, line, element, reason)
    }
}

// ---------------------------------------------------------------------------
// Pass 1: XML scan.
// ---------------------------------------------------------------------------

/// Byte offsets of line starts, for O(log n) line lookups
/// (`roxmltree::Document::text_pos_at` rescans from the start each call,
/// which is quadratic over a 100 000-link file).
struct Lines {
    starts: Vec<usize>,
}

impl Lines {
    fn new(text: &str) -> Lines {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Lines { starts }
    }
    fn line(&self, pos: usize) -> u32 {
        u32::try_from(self.starts.partition_point(|s| *s <= pos)).unwrap_or(u32::MAX)
    }
}

/// Joint types we build; the others are rejected in the scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum JType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

/// Which `<limit>` attributes are written in the file: urdf-rs fills absent
/// ones with 0 (URDF < 1.2) or ±inf (1.2), and [`Limits`] wants `None`.
#[derive(Clone, Copy, Debug, Default)]
struct LimitAttrs {
    lower: bool,
    upper: bool,
    effort: bool,
    velocity: bool,
}

struct ScanLink {
    name: String,
    line: u32,
    inertial_line: Option<u32>,
}

struct ScanJoint {
    name: String,
    line: u32,
    jtype: JType,
    parent: String,
    parent_line: u32,
    child: String,
    child_line: u32,
    axis_line: Option<u32>,
    limit: Option<LimitAttrs>,
    mimic_line: Option<u32>,
}

struct Scan {
    robot_name: String,
    robot_line: u32,
    links: Vec<ScanLink>,
    joints: Vec<ScanJoint>,
    /// Byte ranges of `<visual>`, `<collision>` and `<material>` elements,
    /// in document order, not nested in each other.
    cosmetic: Vec<std::ops::Range<usize>>,
}

/// `text` without the byte ranges `cut` (sorted, disjoint).
fn strip_ranges(text: &str, cut: &[std::ops::Range<usize>]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for r in cut {
        if let (Some(keep), true) = (text.get(at..r.start), r.start >= at) {
            out.push_str(keep);
            at = r.end;
        }
    }
    out.push_str(text.get(at..).unwrap_or(""));
    out
}

/// `(major, minor)` of `<robot version>`, like urdf-rs: absent or malformed
/// means 1.0.
fn urdf_version(v: Option<&str>) -> (u32, u32) {
    v.and_then(|v| {
        let (a, b) = v.trim().split_once('.')?;
        Some((a.parse().ok()?, b.parse().ok()?))
    })
    .unwrap_or((1, 0))
}

/// How many numbers the attribute `attr` of a URDF element `elem` holds, for
/// the attributes URDF defines as numeric.
fn numeric_arity(elem: &str, attr: &str) -> Option<usize> {
    match (elem, attr) {
        ("origin", "xyz" | "rpy") | ("axis", "xyz") | ("box", "size") | ("mesh", "scale") => Some(3),
        ("origin", "quat_xyzw") | ("color", "rgba") => Some(4),
        ("mass", "value")
        | ("inertia", "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz")
        | ("limit", "lower" | "upper" | "effort" | "velocity" | "acceleration" | "deceleration" | "jerk")
        | ("mimic", "multiplier" | "offset")
        | ("dynamics", "damping" | "friction")
        | ("calibration", "rising" | "falling" | "reference_position")
        | ("safety_controller", "soft_lower_limit" | "soft_upper_limit" | "k_position" | "k_velocity")
        | ("cylinder" | "capsule", "radius" | "length")
        | ("sphere", "radius") => Some(1),
        _ => None,
    }
}

/// `link "name" <inertial> <mass>`: the element path from the enclosing
/// top-level `<link>`/`<joint>`/`<material>` down to `node`.
fn element_path(node: roxmltree::Node<'_, '_>) -> String {
    let mut parts = Vec::new();
    let mut cur = Some(node);
    while let Some(n) = cur {
        let is_top = n.parent_element().is_some_and(|p| p.parent_element().is_none());
        if is_top {
            let name = n.attribute("name").unwrap_or("?");
            parts.push(format!("{} \"{}\"", n.tag_name().name(), name));
            break;
        }
        if n.parent_element().is_none() {
            parts.push(n.tag_name().name().to_string());
            break;
        }
        parts.push(format!("<{}>", n.tag_name().name()));
        cur = n.parent_element();
    }
    parts.reverse();
    parts.join(" ")
}

fn first_child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn scan_xml(xml: &str, cx: &Cx<'_>) -> Result<Scan, ModelError> {
    let popts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(xml, popts)
        .map_err(|e| cx.err(Some(e.pos().row), "xml", format!("malformed XML: {e}")))?;
    let lines = Lines::new(xml);
    let line_of = |n: roxmltree::Node<'_, '_>| lines.line(n.range().start);
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(cx.err(
            Some(line_of(root)),
            format!("<{}>", root.tag_name().name()),
            "the root element must be <robot>",
        ));
    }
    let version = urdf_version(root.attribute("version"));
    let mut scan = Scan {
        robot_name: root.attribute("name").unwrap_or("").to_string(),
        robot_line: line_of(root),
        links: Vec::new(),
        joints: Vec::new(),
        cosmetic: Vec::new(),
    };
    let mut link_lines: HashMap<&str, u32> = HashMap::new();
    let mut joint_lines: HashMap<&str, u32> = HashMap::new();
    for top in root.children().filter(|c| c.is_element()) {
        let tag = top.tag_name().name();
        if !matches!(tag, "link" | "joint" | "material") {
            // <gazebo>, <transmission>, ...: not kinematics, not checked.
            continue;
        }
        check_numbers(top, &lines, cx)?;
        if tag == "material" {
            scan.cosmetic.push(top.range());
        } else if tag == "link" {
            scan.cosmetic.extend(
                top.children()
                    .filter(|c| c.is_element() && matches!(c.tag_name().name(), "visual" | "collision"))
                    .map(|c| c.range()),
            );
        }
        let line = line_of(top);
        let need = |n, attr| need_attr(n, attr, &lines, cx);
        match tag {
            "link" => {
                let name = need(top, "name")?;
                if let Some(first) = link_lines.insert(name, line) {
                    return Err(cx.err(
                        Some(line),
                        format!("link \"{name}\""),
                        format!("duplicate link name (first defined at line {first})"),
                    ));
                }
                let inertial = first_child(top, "inertial");
                if let Some(inl) = inertial {
                    let mass = first_child(inl, "mass")
                        .ok_or_else(|| cx.err(Some(line_of(inl)), element_path(inl), "missing <mass> element"))?;
                    need(mass, "value")?;
                    let inertia = first_child(inl, "inertia")
                        .ok_or_else(|| cx.err(Some(line_of(inl)), element_path(inl), "missing <inertia> element"))?;
                    for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                        need(inertia, a)?;
                    }
                }
                scan.links.push(ScanLink {
                    name: name.to_string(),
                    line,
                    inertial_line: inertial.map(line_of),
                });
            }
            "joint" => {
                let name = need(top, "name")?;
                if let Some(first) = joint_lines.insert(name, line) {
                    return Err(cx.err(
                        Some(line),
                        format!("joint \"{name}\""),
                        format!("duplicate joint name (first defined at line {first})"),
                    ));
                }
                let jtype = match need(top, "type")? {
                    "revolute" => JType::Revolute,
                    "continuous" => JType::Continuous,
                    "prismatic" => JType::Prismatic,
                    "fixed" => JType::Fixed,
                    t @ ("floating" | "planar" | "spherical") => {
                        return Err(cx.err(
                            Some(line),
                            format!("joint \"{name}\""),
                            format!(
                                "unsupported joint type \"{t}\" (tauforge builds revolute, \
                                 continuous, prismatic and fixed joints)"
                            ),
                        ))
                    }
                    t => {
                        return Err(cx.err(
                            Some(line),
                            format!("joint \"{name}\""),
                            format!(
                                "unknown joint type \"{t}\" (URDF types: revolute, continuous, \
                                 prismatic, fixed, floating, planar)"
                            ),
                        ))
                    }
                };
                let link_of = |which: &str| {
                    let el = first_child(top, which).ok_or_else(|| {
                        cx.err(
                            Some(line),
                            format!("joint \"{name}\""),
                            format!("missing <{which}> element"),
                        )
                    })?;
                    Ok::<_, ModelError>((need(el, "link")?.to_string(), line_of(el)))
                };
                let (parent, parent_line) = link_of("parent")?;
                let (child, child_line) = link_of("child")?;
                let axis = first_child(top, "axis");
                if let Some(ax) = axis {
                    // urdfdom leaves an <axis> without xyz as (0, 0, 0).
                    need(ax, "xyz")?;
                }
                let limit = match first_child(top, "limit") {
                    None => None,
                    Some(l) => {
                        // urdf-rs requires velocity before URDF 1.2 (urdfdom
                        // too, and effort as well, which we let default).
                        if version < (1, 2) {
                            need(l, "velocity")?;
                        }
                        Some(LimitAttrs {
                            lower: l.has_attribute("lower"),
                            upper: l.has_attribute("upper"),
                            effort: l.has_attribute("effort"),
                            velocity: l.has_attribute("velocity"),
                        })
                    }
                };
                let mimic_line = match first_child(top, "mimic") {
                    None => None,
                    Some(m) => {
                        need(m, "joint")?;
                        Some(line_of(m))
                    }
                };
                scan.joints.push(ScanJoint {
                    name: name.to_string(),
                    line,
                    jtype,
                    parent,
                    parent_line,
                    child,
                    child_line,
                    axis_line: axis.map(line_of),
                    limit,
                    mimic_line,
                });
            }
            _ => {}
        }
    }
    if scan.links.is_empty() {
        return Err(cx.err(Some(scan.robot_line), "robot", "the robot has no <link>"));
    }
    Ok(scan)
}

/// The value of a required attribute.
fn need_attr<'a>(n: roxmltree::Node<'a, '_>, attr: &str, lines: &Lines, cx: &Cx<'_>) -> Result<&'a str, ModelError> {
    n.attribute(attr).ok_or_else(|| {
        cx.err(
            Some(lines.line(n.range().start)),
            element_path(n),
            format!("missing attribute \"{attr}\""),
        )
    })
}

/// Checks every numeric attribute under the top-level element `top`.
fn check_numbers(top: roxmltree::Node<'_, '_>, lines: &Lines, cx: &Cx<'_>) -> Result<(), ModelError> {
    // `descendants` walks with an explicit cursor, no recursion.
    for n in top.descendants().filter(|n| n.is_element()) {
        for a in n.attributes() {
            let Some(arity) = numeric_arity(n.tag_name().name(), a.name()) else {
                continue;
            };
            let err = |why: String| {
                cx.err(
                    Some(lines.line(a.range().start)),
                    element_path(n),
                    format!("attribute {}=\"{}\" {why}", a.name(), a.value()),
                )
            };
            let mut count = 0;
            for tok in a.value().split_whitespace() {
                count += 1;
                let x: f64 = tok
                    .parse()
                    .map_err(|_| err(format!("has \"{tok}\", which is not a number")))?;
                if !x.is_finite() {
                    return Err(err(format!("is not finite ({tok})")));
                }
            }
            if count != arity {
                return Err(err(format!("must hold {arity} number(s), not {count}")));
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Pass 2: the urdf-rs values, joined with the scan.
// ---------------------------------------------------------------------------

struct LinkData {
    name: String,
    line: u32,
    inertial_line: Option<u32>,
    inertia: BodyInertia,
    defects: InertiaDefects,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum JKind {
    Fixed,
    Movable(JointKind),
}

struct JointData {
    name: String,
    line: u32,
    kind: JKind,
    parent: Option<usize>,
    child: Option<usize>,
    origin: Pose,
    limits: Limits,
    mimic: Option<urdf_rs::Mimic>,
    mimic_line: Option<u32>,
}

fn merge_parsed(
    scan: &Scan,
    robot: &urdf_rs::Robot,
    cx: &Cx<'_>,
) -> Result<(Vec<LinkData>, Vec<JointData>), ModelError> {
    // Both lists are in document order and both parsers keep only direct
    // children of <robot>; a mismatch would be a parser disagreement.
    let mismatch = |what: &str| {
        cx.err(
            Some(scan.robot_line),
            "robot",
            format!("internal error: urdf-rs and the XML scan disagree on the {what}"),
        )
    };
    if robot.links.len() != scan.links.len() {
        return Err(mismatch("links"));
    }
    if robot.joints.len() != scan.joints.len() {
        return Err(mismatch("joints"));
    }
    let link_index: HashMap<&str, usize> = scan
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut links = Vec::with_capacity(scan.links.len());
    for (s, l) in scan.links.iter().zip(&robot.links) {
        if s.name != l.name {
            return Err(mismatch("link names"));
        }
        let inl = &l.inertial;
        let i = &inl.inertia;
        let tensor: Mat3 = inertia_tensor(i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz);
        let inertia = BodyInertia::from_urdf_inertial(inl.mass.value, inl.origin.xyz.0, inl.origin.rpy.0, &tensor);
        links.push(LinkData {
            name: s.name.clone(),
            line: s.line,
            inertial_line: s.inertial_line,
            inertia,
            // Eigenvalues are rotation invariant: check the tensor as written.
            defects: InertiaDefects::of(&tensor),
        });
    }
    let mut joints = Vec::with_capacity(scan.joints.len());
    for (s, j) in scan.joints.iter().zip(&robot.joints) {
        if s.name != j.name {
            return Err(mismatch("joint names"));
        }
        let el = format!("joint \"{}\"", s.name);
        let axis_el = format!("joint \"{}\" <axis>", s.name);
        let axis_line = s.axis_line.or(Some(s.line));
        let unit_axis = || {
            let a = j.axis.xyz.0;
            let n = libm::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            if n.is_nan() || n <= 0.0 {
                return Err(cx.err(axis_line, axis_el.clone(), "the joint axis is zero"));
            }
            let u = a.map(|x| x / n);
            if !u.iter().all(|x| x.is_finite()) {
                return Err(cx.err(axis_line, axis_el.clone(), "the joint axis cannot be normalised"));
            }
            Ok(u)
        };
        let kind = match s.jtype {
            JType::Fixed => JKind::Fixed,
            JType::Revolute => JKind::Movable(JointKind::Revolute {
                axis: unit_axis()?,
                continuous: false,
            }),
            JType::Continuous => JKind::Movable(JointKind::Revolute {
                axis: unit_axis()?,
                continuous: true,
            }),
            JType::Prismatic => JKind::Movable(JointKind::Prismatic { axis: unit_axis()? }),
        };
        let origin = Pose::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
        if !origin.is_finite() {
            return Err(cx.err(Some(s.line), format!("{el} <origin>"), "the origin is not finite"));
        }
        let present = s.limit.unwrap_or_default();
        let pos_limits = s.jtype != JType::Continuous;
        let limits = Limits {
            lower: (pos_limits && present.lower).then_some(j.limit.lower),
            upper: (pos_limits && present.upper).then_some(j.limit.upper),
            velocity: present.velocity.then_some(j.limit.velocity),
            effort: present.effort.then_some(j.limit.effort),
        };
        joints.push(JointData {
            name: s.name.clone(),
            line: s.line,
            kind,
            parent: link_index.get(s.parent.as_str()).copied(),
            child: link_index.get(s.child.as_str()).copied(),
            origin,
            limits,
            mimic: j.mimic.clone(),
            mimic_line: s.mimic_line.or(Some(s.line)),
        });
    }
    Ok((links, joints))
}

// ---------------------------------------------------------------------------
// Pass 3: graph.
// ---------------------------------------------------------------------------

struct Graph {
    root: usize,
    /// Per link, its child joints sorted by joint name (byte order).
    children: Vec<Vec<usize>>,
}

fn check_graph(scan: &Scan, links: &[LinkData], joints: &[JointData], cx: &Cx<'_>) -> Result<Graph, ModelError> {
    let n = links.len();
    let mut parent_joint: Vec<Option<usize>> = vec![None; n];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (ji, (j, s)) in joints.iter().zip(&scan.joints).enumerate() {
        let (Some(p), Some(c)) = (j.parent, j.child) else {
            let (which, link, line) = if j.parent.is_none() {
                ("parent", &s.parent, s.parent_line)
            } else {
                ("child", &s.child, s.child_line)
            };
            return Err(cx.err(
                Some(line),
                format!("joint \"{}\" <{which}>", j.name),
                format!("unknown {which} link \"{link}\" (no <link> has that name)"),
            ));
        };
        if let Some(first) = parent_joint[c] {
            return Err(cx.err(
                Some(j.line),
                format!("link \"{}\"", links[c].name),
                format!(
                    "the link has two parent joints, \"{}\" (line {}) and \"{}\" (line {}): \
                     URDF is a tree",
                    joints[first].name, joints[first].line, j.name, j.line
                ),
            ));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..n).filter(|l| parent_joint[*l].is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(cycle_error(0, &parent_joint, links, joints, cx)),
        many => {
            let names: Vec<String> = many.iter().map(|l| format!("\"{}\"", links[*l].name)).collect();
            return Err(cx.err(
                Some(scan.robot_line),
                "robot",
                format!(
                    "several root links (links that are no joint's child): {}; \
                     a URDF must have exactly one",
                    names.join(", ")
                ),
            ));
        }
    };
    // Every link with a parent either reaches the root through its parents or
    // sits on a cycle: walk down from the root (explicit stack) and look for
    // stragglers.
    let mut seen = vec![false; n];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        seen[l] = true;
        for &j in &children[l] {
            if let Some(c) = joints[j].child {
                if !seen[c] {
                    stack.push(c);
                }
            }
        }
    }
    if let Some(l) = (0..n).find(|l| !seen[*l]) {
        return Err(cycle_error(l, &parent_joint, links, joints, cx));
    }
    for c in &mut children {
        // Pinocchio's order: urdfdom's std::map<std::string, Joint>.
        c.sort_by(|a, b| joints[*a].name.as_bytes().cmp(joints[*b].name.as_bytes()));
    }
    Ok(Graph { root, children })
}

/// The cycle reached by following parent joints up from `start` (every link
/// on the way has a parent, or it would be a root).
fn cycle_error(
    start: usize,
    parent_joint: &[Option<usize>],
    links: &[LinkData],
    joints: &[JointData],
    cx: &Cx<'_>,
) -> ModelError {
    let mut pos_in_walk: HashMap<usize, usize> = HashMap::new();
    let mut walk = Vec::new();
    let mut l = start;
    loop {
        if let Some(&p) = pos_in_walk.get(&l) {
            // walk[p..] goes child -> parent; print it parent -> child, each
            // step with the joint that makes it.
            let cyc: Vec<usize> = walk[p..].iter().rev().copied().collect();
            let mut text = format!("\"{}\"", links[cyc[0]].name);
            let mut first: Option<usize> = None;
            for k in 0..cyc.len() {
                let to = cyc[(k + 1) % cyc.len()];
                let j = parent_joint[to];
                let jname = j.map_or("?", |j| joints[j].name.as_str());
                text += &format!(" -[{jname}]-> \"{}\"", links[to].name);
                first = match (first, j) {
                    (Some(f), Some(j)) => Some(f.min(j)),
                    (f, j) => f.or(j),
                };
            }
            // Report the cycle's joint that comes first in the file.
            return match first {
                Some(j) => cx.err(
                    Some(joints[j].line),
                    format!("joint \"{}\"", joints[j].name),
                    format!("kinematic cycle: {text}"),
                ),
                None => cx.err(None, "robot", format!("kinematic cycle: {text}")),
            };
        }
        pos_in_walk.insert(l, walk.len());
        walk.push(l);
        match parent_joint[l].and_then(|j| joints[j].parent) {
            Some(p) => l = p,
            // Cannot happen (the caller found no root on this path); keep a
            // clear message rather than panic.
            None => return cx.err(None, "robot", "kinematic cycle"),
        }
    }
}

// ---------------------------------------------------------------------------
// Pass 4: link inertias.
// ---------------------------------------------------------------------------

/// How inertia defects are judged.
#[derive(Clone, Copy, Debug)]
struct Policy {
    /// Defects up to this (absolute, kg·m²) are negligible: warned about.
    slack: f64,
    /// [`LoadOptions::lenient`]: a wrong triangle inequality or a non-PSD
    /// tensor is warned about too.
    lenient: bool,
}

/// Verdict on a tensor's defects: fine, negligible (warn), or wrong (error).
/// With `policy.lenient` a wrong triangle inequality or a tensor that is not
/// PSD is a warning (Pinocchio loads both: romeo_laas_small's link "body"
/// has a principal moment of −2.1e-2 kg·m²); without it, both are errors.
fn judge_defects(d: &InertiaDefects, extra_tol: f64, policy: Policy) -> Result<Option<String>, String> {
    let Policy { slack, lenient } = policy;
    let tol = INERTIA_REL_TOL * d.trace.max(0.0) + extra_tol;
    let [l0, l1, l2] = d.principal;
    let describe =
        |what: &str, by: f64| format!("{what} (principal moments {l0:.4e}, {l1:.4e}, {l2:.4e} kg·m², off by {by:.4e})");
    let mut note: Option<String> = None;
    for (bad, what, waivable) in [
        (d.not_psd, "the inertia tensor is not positive semi-definite", true),
        (
            d.triangle,
            "the inertia tensor breaks the triangle inequality (largest principal moment > sum of the other two)",
            true,
        ),
    ] {
        if bad > tol + slack {
            if !waivable {
                return Err(describe(what, bad));
            }
            if !lenient {
                return Err(format!("{}{LENIENT_HINT}", describe(what, bad)));
            }
            // Both defects may be present: keep every description.
            let d = describe(what, bad);
            note = Some(match note {
                Some(n) if n.ends_with(LENIENT_NOTE) => format!(
                    "{}; {d}; kept as is{LENIENT_NOTE}",
                    n.trim_end_matches(LENIENT_NOTE).trim_end_matches("; kept as is")
                ),
                _ => format!("{d}; kept as is{LENIENT_NOTE}"),
            });
            continue;
        }
        if bad > tol && note.is_none() {
            note = Some(format!(
                "{}; negligible next to the robot's largest link inertia, kept as is",
                describe(what, bad)
            ));
        }
    }
    Ok(note)
}

fn check_link_inertia(l: &LinkData, policy: Policy, cx: &Cx<'_>, warnings: &mut Vec<String>) -> Result<(), ModelError> {
    let el = format!("link \"{}\" <inertial>", l.name);
    let line = l.inertial_line.or(Some(l.line));
    if l.inertia.mass < 0.0 {
        return Err(cx.err(line, el, format!("negative mass {} kg", l.inertia.mass)));
    }
    match judge_defects(&l.defects, 0.0, policy) {
        Ok(None) => Ok(()),
        Ok(Some(w)) => {
            warnings.push(format!("{el}: {w}"));
            Ok(())
        }
        Err(reason) => Err(cx.err(line, el, reason)),
    }
}

// ---------------------------------------------------------------------------
// Pass 5: tree building.
// ---------------------------------------------------------------------------

struct Built {
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    /// Per body, the links merged into it (its own link first).
    body_links: Vec<Vec<usize>>,
    /// Per body, the URDF joint that moves it (`None` for the free flyer).
    body_joint: Vec<Option<usize>>,
    /// Per URDF joint, the body it moves (`None` for fixed joints).
    joint_body: Vec<Option<usize>>,
    /// Line of the root link, for errors about the floating base.
    root_line: u32,
}

fn build_tree(
    links: &[LinkData],
    joints: &[JointData],
    graph: &Graph,
    opts: &LoadOptions,
    cx: &Cx<'_>,
) -> Result<Built, ModelError> {
    let n = links.len();
    let mut b = Built {
        bodies: Vec::new(),
        frames: Vec::with_capacity(n + joints.len() + 1),
        body_links: Vec::new(),
        body_joint: Vec::new(),
        joint_body: vec![None; joints.len()],
        root_line: links[graph.root].line,
    };
    // Per link: the body it is part of (None = the world) and its placement
    // in that body's frame.
    let mut link_body: Vec<Option<usize>> = vec![None; n];
    let mut link_pose: Vec<Pose> = vec![Pose::IDENTITY; n];
    let root = graph.root;
    let mut nq = 0;
    let mut nv = 0;
    if opts.floating_base {
        if let Some(j) = joints.iter().find(|j| j.name == "root_joint") {
            return Err(cx.err(
                Some(j.line),
                "joint \"root_joint\"",
                "the name \"root_joint\" is reserved for the floating base (load with floating_base = false, or rename the joint)",
            ));
        }
        let kind = JointKind::FreeFlyer;
        b.bodies.push(Body {
            joint_name: "root_joint".to_string(),
            link_name: links[root].name.clone(),
            parent: None,
            placement: Pose::IDENTITY,
            kind,
            inertia: links[root].inertia,
            idx_q: 0,
            idx_v: 0,
            mimic: None,
            limits: Limits::default(),
        });
        nq += kind.nq();
        nv += kind.nv();
        b.body_links.push(vec![root]);
        b.body_joint.push(None);
        link_body[root] = Some(0);
        b.frames
            .push(frame("root_joint", Some(0), Pose::IDENTITY, FrameKind::Joint));
    }
    // Fixed base: the root link is the world; its inertia is dropped.
    b.frames.push(frame(
        &links[root].name,
        link_body[root],
        Pose::IDENTITY,
        FrameKind::Link,
    ));

    // Pre-order walk; children pushed in reverse so that they pop sorted.
    let mut stack: Vec<usize> = graph.children[root].iter().rev().copied().collect();
    while let Some(ji) = stack.pop() {
        let j = &joints[ji];
        let (Some(p), Some(c)) = (j.parent, j.child) else {
            continue; // excluded by check_graph
        };
        let placement = link_pose[p].compose(&j.origin);
        match j.kind {
            JKind::Fixed => {
                let body = link_body[p];
                b.frames.push(frame(&j.name, body, placement, FrameKind::Joint));
                b.frames.push(frame(&links[c].name, body, placement, FrameKind::Link));
                link_body[c] = body;
                link_pose[c] = placement;
                if let Some(bi) = body {
                    let add = placement.transform_inertia(&links[c].inertia);
                    b.bodies[bi].inertia += add;
                    b.body_links[bi].push(c);
                }
            }
            JKind::Movable(kind) => {
                let bi = b.bodies.len();
                b.bodies.push(Body {
                    joint_name: j.name.clone(),
                    link_name: links[c].name.clone(),
                    parent: link_body[p],
                    placement,
                    kind,
                    inertia: links[c].inertia,
                    idx_q: nq,
                    idx_v: nv,
                    mimic: None,
                    limits: j.limits,
                });
                nq += kind.nq();
                nv += kind.nv();
                b.body_links.push(vec![c]);
                b.body_joint.push(Some(ji));
                b.joint_body[ji] = Some(bi);
                b.frames
                    .push(frame(&j.name, Some(bi), Pose::IDENTITY, FrameKind::Joint));
                b.frames
                    .push(frame(&links[c].name, Some(bi), Pose::IDENTITY, FrameKind::Link));
                link_body[c] = Some(bi);
                link_pose[c] = Pose::IDENTITY;
            }
        }
        if !placement.is_finite() {
            return Err(cx.err(
                Some(j.line),
                format!("joint \"{}\" <origin>", j.name),
                "the placement overflows when composed with its parents'",
            ));
        }
        stack.extend(graph.children[c].iter().rev().copied());
    }
    Ok(b)
}

fn frame(name: &str, body: Option<usize>, placement: Pose, kind: FrameKind) -> Frame {
    Frame {
        name: name.to_string(),
        body,
        placement,
        kind,
    }
}

// ---------------------------------------------------------------------------
// Pass 6: bodies.
// ---------------------------------------------------------------------------

/// Checks a body's merged inertia.
///
/// For physically valid links this cannot fail: the rotational inertias
/// about a point that some mass distribution realises (PSD with the triangle
/// inequality, i.e. `Σ = tr(I)/2·1 − I` PSD) form a convex cone, closed under
/// rotation and the parallel-axis shift (which adds the PSD `m·(c−c̄)(c−c̄)ᵀ`
/// to `Σ`); and the tolerance `1e-9·trace` is additive too, since the trace
/// of the merged `I_c` is at least the sum of the links'. What *can* fail is
/// a sum of several links whose defects were each waved through as
/// negligible (warned), but whose total is not (see the corpus file
/// `merged_body_bad_inertia.urdf`). The check also guards against overflow.
fn check_body_inertia(
    body: &Body,
    body_links: &[usize],
    links: &[LinkData],
    line: Option<u32>,
    policy: Policy,
    cx: &Cx<'_>,
    warnings: &mut Vec<String>,
) -> Result<(), ModelError> {
    let names: Vec<String> = body_links.iter().map(|l| format!("\"{}\"", links[*l].name)).collect();
    let el = format!("body of joint \"{}\" (links {})", body.joint_name, names.join(", "));
    if !body.inertia.is_finite() {
        return Err(cx.err(line, el, "the merged inertia overflows"));
    }
    if body_links.len() < 2 {
        return Ok(()); // identical to the link's own check
    }
    let d = InertiaDefects::of(&body.inertia.inertia_com());
    // Going from I_o back to I_c cancels m|c|²-sized terms: allow for that
    // rounding on top of the usual tolerance.
    let rounding = 1e-12 * super::pose::trace(&body.inertia.inertia_o).abs();
    match judge_defects(&d, rounding, policy) {
        Ok(None) => Ok(()),
        Ok(Some(w)) => {
            warnings.push(format!("{el}: merged inertia: {w}"));
            Ok(())
        }
        Err(reason) => Err(cx.err(line, el, format!("merged inertia: {reason}"))),
    }
}

fn resolve_mimics(
    b: &mut Built,
    joints: &[JointData],
    opts: &LoadOptions,
    cx: &Cx<'_>,
    warnings: &mut Vec<String>,
) -> Result<(), ModelError> {
    let by_name: HashMap<&str, usize> = joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
    // A mimic of a joint that does not exist is a broken file in either
    // mode; uncoupled, it has no effect, and `lenient` only warns (as in
    // Pinocchio, which ignores <mimic> by default: alex_psyonic_hands's
    // fingers mimic "index_q1", a joint it does not have).
    for j in joints {
        if let Some(m) = &j.mimic {
            if !by_name.contains_key(m.joint.as_str()) {
                let el = format!("joint \"{}\" <mimic>", j.name);
                let reason = format!("mimics unknown joint \"{}\"", m.joint);
                if opts.lenient && !opts.couple_mimic {
                    warnings.push(format!(
                        "{el}: {reason}; ignored, mimic joints are not coupled{LENIENT_NOTE}"
                    ));
                    continue;
                }
                let hint = if opts.couple_mimic { "" } else { LENIENT_HINT };
                return Err(cx.err(j.mimic_line, el, format!("{reason}{hint}")));
            }
        }
    }
    if !opts.couple_mimic {
        return Ok(()); // Pinocchio's default: independent DoF.
    }
    for (bi, ji) in b.body_joint.clone().into_iter().enumerate() {
        let Some(ji) = ji else { continue };
        let j = &joints[ji];
        let Some(m) = &j.mimic else { continue };
        let el = format!("joint \"{}\" <mimic>", j.name);
        let Some(&mi) = by_name.get(m.joint.as_str()) else {
            continue;
        };
        let master = &joints[mi];
        let Some(master_body) = b.joint_body[mi] else {
            return Err(cx.err(
                j.mimic_line,
                el,
                format!("mimics \"{}\", a fixed joint, which has no coordinate", master.name),
            ));
        };
        if master.mimic.is_some() {
            return Err(cx.err(
                j.mimic_line,
                el,
                format!(
                    "mimics \"{}\", which is itself a mimic joint (chains are not supported)",
                    master.name
                ),
            ));
        }
        b.bodies[bi].mimic = Some(Mimic {
            master: master_body,
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0),
        });
    }
    for j in joints {
        if j.mimic.is_some() && j.kind == JKind::Fixed {
            // talos_reduced fixes its gripper joints but keeps their <mimic>:
            // a fixed joint has no coordinate to couple, Pinocchio ignores it.
            warnings.push(format!("joint \"{}\" <mimic>: ignored on a fixed joint", j.name));
        }
    }
    // Renumber: coupled mimics take no coordinates and share their master's.
    let (mut q, mut v) = (0, 0);
    for body in b.bodies.iter_mut() {
        if body.mimic.is_none() {
            body.idx_q = q;
            body.idx_v = v;
            q += body.kind.nq();
            v += body.kind.nv();
        }
    }
    for bi in 0..b.bodies.len() {
        if let Some(m) = b.bodies[bi].mimic {
            let (iq, iv) = (b.bodies[m.master].idx_q, b.bodies[m.master].idx_v);
            b.bodies[bi].idx_q = iq;
            b.bodies[bi].idx_v = iv;
        }
    }
    Ok(())
}

/// Checks that the joint-space inertia M(q = 0) is non-singular, in O(n).
///
/// For each movable joint i with unit motion subspace S (in body i's frame):
/// - the composite inertia of its subtree, `M_ii = Sᵀ I_c S`: for a revolute
///   joint the moment of inertia of the whole subtree about the joint axis
///   line, for a prismatic one the subtree's mass. It is zero when every
///   mass of the subtree is zero or lies on the axis with no rotational
///   inertia about it; compared with the subtree's inertia trace (revolute,
///   so that rounding does not hide a point mass on the axis) or exactly
///   (prismatic: a sum of masses does not cancel);
/// - the articulated-body pivot `D_i = Sᵀ I_a S` of the ABA (the product of
///   these pivots is det M): also zero when the subtree can take the joint's
///   motion through descendant joints alone, e.g. two coaxial revolute
///   joints with a massless link between them, which the composite test
///   misses. `I_a` is the body's inertia plus its children's articulated
///   inertias with their joints' directions projected out; `D_i` is compared
///   with the same sum *before* those projections, the magnitude that
///   cancels. (Not with `M_ii`: a long floppy chain legitimately has
///   `D_i ≪ M_ii`, 1e-12 at 10 km of links.)
///
/// Either at or below [`SINGULAR_REL`] is an error (a warning with
/// [`LoadOptions::lenient`], the joint then counting as locked). Near-massless joints
/// (`M_ii` tiny next to the largest joint of the same kind) and near-
/// singular pivots only warn: such robots (sensor links, 1e-6 kg feet)
/// load in Pinocchio and must load here.
///
/// With coupled mimics the coupled mass matrix GᵀMG is not analysed: joints
/// taking part in a coupling only warn, and a mimic joint counts as locked.
fn check_mass_matrix(
    b: &Built,
    joints: &[JointData],
    opts: &LoadOptions,
    cx: &Cx<'_>,
    warnings: &mut Vec<String>,
) -> Result<(), ModelError> {
    let n = b.bodies.len();
    let mut coupled = vec![false; n];
    if opts.couple_mimic {
        for (i, body) in b.bodies.iter().enumerate() {
            if let Some(m) = body.mimic {
                coupled[i] = true;
                coupled[m.master] = true;
            }
        }
    }
    let mut composite: Vec<BodyInertia> = b.bodies.iter().map(|x| x.inertia).collect();
    let mut articulated: Vec<Mat6> = b.bodies.iter().map(|x| spatial_inertia(&x.inertia)).collect();
    // Per body, Sᵀ (Σ_children X I_a,child X*ᵀ) S with the children's
    // articulated inertias taken before their own projection.
    let mut unprojected: Vec<f64> = vec![0.0; n];
    // (body, M_ii) of each movable joint, for the near-massless warnings.
    let mut diag: Vec<(usize, f64)> = Vec::with_capacity(n);
    for i in (0..n).rev() {
        let body = &b.bodies[i];
        let line = b.body_joint[i].map(|j| joints[j].line);
        let el = format!("joint \"{}\"", body.joint_name);
        let mut pass_up = Some(articulated[i]);
        let s: [f64; 6] = match motion_subspace(&body.kind) {
            None => {
                if let Err(e) = check_free_flyer(&articulated[i], &composite[i], &el, Some(b.root_line), cx) {
                    if !opts.lenient {
                        return Err(ModelError {
                            reason: format!("{}{LENIENT_HINT}", e.reason),
                            ..e
                        });
                    }
                    warnings.push(format!("{el}: {}{LENIENT_NOTE}", e.reason));
                }
                pass_up = None;
                [0.0; 6]
            }
            Some(s) => s,
        };
        if body.kind != JointKind::FreeFlyer {
            let revolute = matches!(body.kind, JointKind::Revolute { .. });
            let (m_ii, zero) = if revolute {
                let axis = [s[0], s[1], s[2]];
                let m = composite[i].about_axis(&axis);
                let scale = super::pose::trace(&composite[i].inertia_o).abs();
                (m, m <= SINGULAR_REL * scale)
            } else {
                (composite[i].mass, composite[i].mass <= 0.0)
            };
            let locked = coupled[i] && body.mimic.is_some();
            let report = |reason: String, warnings: &mut Vec<String>| -> Result<(), ModelError> {
                if coupled[i] {
                    warnings.push(format!("{el}: {reason} (in a mimic coupling; not checked further)"));
                    Ok(())
                } else if opts.lenient {
                    warnings.push(format!("{el}: {reason}{LENIENT_NOTE}"));
                    Ok(())
                } else {
                    Err(cx.err(line, el.clone(), format!("{reason}{LENIENT_HINT}")))
                }
            };
            if zero {
                let what = if revolute {
                    format!(
                        "singular mass matrix: the joint's subtree has zero inertia about its axis \
                         ({m_ii:.3e} kg·m²: every mass is zero or lies on the axis)"
                    )
                } else {
                    format!("singular mass matrix: the joint's subtree has zero mass ({m_ii:.3e} kg)")
                };
                report(what, warnings)?;
            } else {
                diag.push((i, m_ii));
            }
            if !locked && !zero {
                let a = &articulated[i];
                let mut u = [0.0; 6];
                for (r, ur) in u.iter_mut().enumerate() {
                    *ur = (0..6).map(|k| a[r][k] * s[k]).sum();
                }
                let d: f64 = (0..6).map(|k| s[k] * u[k]).sum();
                let own = quad6(&spatial_inertia(&body.inertia), &s);
                let scale = own + unprojected[i];
                if d <= SINGULAR_REL * scale {
                    report(
                        format!(
                            "singular mass matrix: the joint's motion is not resisted, its subtree can \
                         take it through descendant joints alone (articulated inertia {d:.3e} against \
                         {scale:.3e} with those joints locked)"
                        ),
                        warnings,
                    )?;
                } else {
                    if d <= NEAR_SINGULAR_REL * scale {
                        warnings.push(format!(
                            "{el}: nearly singular mass matrix (articulated inertia {d:.3e} against {scale:.3e} with the child joints locked)"
                        ));
                    }
                    let mut ia = *a;
                    for r in 0..6 {
                        for c in 0..6 {
                            ia[r][c] -= u[r] * u[c] / d;
                        }
                    }
                    pass_up = Some(ia);
                }
            }
            // A singular joint that was only warned about counts as locked.
        }
        if let Some(p) = body.parent {
            let ci = body.placement.transform_inertia(&composite[i]);
            composite[p] += ci;
            let x = force_transform(&body.placement);
            if let Some(sp) = motion_subspace(&b.bodies[p].kind) {
                // The parent's axis in this body's coordinates: X*ᵀ S_p.
                let mut sc = [0.0; 6];
                for (k, sck) in sc.iter_mut().enumerate() {
                    *sck = (0..6).map(|r| x[r][k] * sp[r]).sum();
                }
                unprojected[p] += quad6(&articulated[i], &sc);
            }
            if let Some(ia) = pass_up {
                let moved = congruence6(&x, &ia);
                for r in 0..6 {
                    for c in 0..6 {
                        articulated[p][r][c] += moved[r][c];
                    }
                }
            }
        }
    }
    // Near-massless joints, relative to the largest joint of the same kind.
    let is_rev = |i: usize| matches!(b.bodies[i].kind, JointKind::Revolute { .. });
    let max_rev = diag
        .iter()
        .filter(|(i, _)| is_rev(*i))
        .fold(0.0_f64, |s, (_, m)| s.max(*m));
    let max_pri = diag
        .iter()
        .filter(|(i, _)| !is_rev(*i))
        .fold(0.0_f64, |s, (_, m)| s.max(*m));
    for &(i, m) in diag.iter().rev() {
        let (max, unit) = if is_rev(i) {
            (max_rev, "kg·m² about its axis")
        } else {
            (max_pri, "kg")
        };
        if m < NEAR_MASSLESS_REL * max {
            warnings.push(format!(
                "joint \"{}\": near-massless subtree ({m:.3e} {unit}, against {max:.3e} for the heaviest joint of its kind)",
                b.bodies[i].joint_name
            ));
        }
    }
    Ok(())
}

/// `sᵀ A s`.
fn quad6(a: &Mat6, s: &[f64; 6]) -> f64 {
    (0..6).map(|r| s[r] * (0..6).map(|c| a[r][c] * s[c]).sum::<f64>()).sum()
}

/// The unit motion subspace of a 1-DoF joint, `[ω; v]` ordering.
fn motion_subspace(kind: &JointKind) -> Option<[f64; 6]> {
    match kind {
        JointKind::FreeFlyer => None,
        JointKind::Revolute { axis, .. } => Some([axis[0], axis[1], axis[2], 0.0, 0.0, 0.0]),
        JointKind::Prismatic { axis } => Some([0.0, 0.0, 0.0, axis[0], axis[1], axis[2]]),
    }
}

/// The free flyer's 6×6 articulated inertia must be positive definite:
/// LDLᵀ pivots, each against its own diagonal entry.
fn check_free_flyer(
    a: &Mat6,
    composite: &BodyInertia,
    el: &str,
    line: Option<u32>,
    cx: &Cx<'_>,
) -> Result<(), ModelError> {
    if composite.mass.is_nan() || composite.mass <= 0.0 {
        return Err(cx.err(line, el, "singular mass matrix: the floating robot has zero total mass"));
    }
    let mut l = *a;
    for k in 0..6 {
        let pivot = l[k][k];
        // NaN-safe: a NaN pivot or diagonal fails too.
        let resisted = pivot > SINGULAR_REL * a[k][k] && a[k][k] > 0.0;
        if !resisted {
            let dir = [
                "rotation about x",
                "rotation about y",
                "rotation about z",
                "translation along x",
                "translation along y",
                "translation along z",
            ];
            return Err(cx.err(
                line,
                el,
                format!(
                    "singular mass matrix: the floating base's {} is not resisted by any inertia",
                    dir[k]
                ),
            ));
        }
        let row_k = l[k];
        for row in l.iter_mut().skip(k + 1) {
            let f = row[k] / pivot;
            for (x, y) in row.iter_mut().zip(row_k.iter()).skip(k) {
                *x -= f * y;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pose::{mat_mul, mat_vec, skew, transpose};

    fn parse_ok(xml: &str, opts: &LoadOptions) -> Model {
        match parse(xml, "test.urdf", opts) {
            Ok(m) => m,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    fn parse_err(xml: &str, opts: &LoadOptions) -> ModelError {
        match parse(xml, "test.urdf", opts) {
            Ok(_) => panic!("expected an error"),
            Err(e) => e,
        }
    }

    fn fixed() -> LoadOptions {
        LoadOptions {
            floating_base: false,
            ..LoadOptions::default()
        }
    }

    /// The front ends' three switches map one to one, the rest default.
    #[test]
    fn load_options_from_flags() {
        assert_eq!(LoadOptions::from_flags(false, false, false), LoadOptions::default());
        assert_eq!(LoadOptions::from_flags(true, false, false), fixed());
        let all = LoadOptions::from_flags(true, true, true);
        assert_eq!(
            all,
            LoadOptions {
                floating_base: false,
                couple_mimic: true,
                lenient: true,
                ..LoadOptions::default()
            }
        );
    }

    const UNIT: &str =
        r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

    fn link(name: &str) -> String {
        format!("<link name=\"{name}\">{UNIT}</link>\n")
    }

    fn joint(name: &str, ty: &str, parent: &str, child: &str, extra: &str) -> String {
        format!(
            "<joint name=\"{name}\" type=\"{ty}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>{extra}</joint>\n"
        )
    }

    fn robot(body: &str) -> String {
        format!("<robot name=\"r\">\n{body}</robot>\n")
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn children_ordered_by_joint_name_depth_first() {
        // Document order and link names disagree with joint-name order on
        // purpose: the joint names decide (b_j < c_j < z_j, byte order puts
        // "B2" before "a").
        let mut s = String::new();
        for l in ["base", "l1", "l2", "l3", "l4", "l5"] {
            s += &link(l);
        }
        let ax = r#"<axis xyz="0 0 1"/>"#;
        s += &joint("z_j", "revolute", "base", "l1", ax);
        s += &joint("c_j", "revolute", "base", "l2", ax);
        s += &joint("b_j", "revolute", "base", "l3", ax);
        s += &joint("a", "revolute", "l3", "l4", ax);
        s += &joint("B2", "revolute", "l3", "l5", ax);
        let m = parse_ok(&robot(&s), &LoadOptions::default());
        let names: Vec<&str> = m.bodies.iter().map(|b| b.joint_name.as_str()).collect();
        assert_eq!(names, ["root_joint", "b_j", "B2", "a", "c_j", "z_j"]);
        let parents: Vec<Option<usize>> = m.bodies.iter().map(|b| b.parent).collect();
        assert_eq!(parents, [None, Some(0), Some(1), Some(1), Some(0), Some(0)]);
        let idx_q: Vec<usize> = m.bodies.iter().map(|b| b.idx_q).collect();
        assert_eq!(idx_q, [0, 7, 8, 9, 10, 11]);
        let idx_v: Vec<usize> = m.bodies.iter().map(|b| b.idx_v).collect();
        assert_eq!(idx_v, [0, 6, 7, 8, 9, 10]);
        assert_eq!((m.nq, m.nv), (12, 11));
        assert_eq!(m.joint_names(), ["b_j", "B2", "a", "c_j", "z_j"]);
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    /// A fixed child with an offset com and a rotated inertial frame, merged
    /// into a body through a rotated, offset fixed joint: compare with the
    /// hand-written parallel-axis theorem.
    #[test]
    fn fixed_joint_lumping_matches_hand_computation() {
        let xml = robot(&format!(
            "{}{}{}{}{}",
            link("base"),
            link("arm"),
            r#"<link name="tool"><inertial><origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
                 <mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>"#,
            joint(
                "shoulder",
                "revolute",
                "base",
                "arm",
                r#"<origin xyz="0 0 1"/><axis xyz="0 1 0"/>"#
            ),
            joint(
                "flange",
                "fixed",
                "arm",
                "tool",
                r#"<origin xyz="0 0 0.5" rpy="1.5707963267948966 0 0"/>"#
            ),
        ));
        let m = parse_ok(&xml, &LoadOptions::default());
        assert_eq!(m.nbodies(), 2);
        let b = &m.bodies[1];
        assert_eq!(b.joint_name, "shoulder");
        assert_eq!(b.placement.trans, [0.0, 0.0, 1.0]);
        // Hand computation. Tool frame in arm: R_j = Rx(90°), p_j = (0,0,0.5).
        // Tool com in the tool frame (0.1, 0, 0) -> in arm: R_j c + p_j = (0.1, 0, 0.5).
        let c = [0.1, 0.0, 0.5];
        // Tool I_c in the tool frame: Rz(90°) diag(0.01, 0.02, 0.03) Rz(90°)ᵀ = diag(0.02, 0.01, 0.03).
        // In arm axes: Rx(90°) swaps y and z: diag(0.02, 0.03, 0.01).
        let ic_tool = [[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.01]];
        // About the arm origin: I_c + m (|c|² 1 − c cᵀ).
        let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        let mut io_tool = ic_tool;
        for i in 0..3 {
            for j in 0..3 {
                io_tool[i][j] += 2.0 * ((if i == j { cc } else { 0.0 }) - c[i] * c[j]);
            }
        }
        assert!(close(b.inertia.mass, 3.0));
        for i in 0..3 {
            assert!(close(b.inertia.h[i], 2.0 * c[i]), "h {:?}", b.inertia.h);
            for j in 0..3 {
                let own = if i == j { 0.1 } else { 0.0 };
                assert!(
                    (b.inertia.inertia_o[i][j] - (own + io_tool[i][j])).abs() < 1e-12,
                    "I_o {:?}",
                    b.inertia.inertia_o
                );
            }
        }
        // And the frames of the merged link and of the fixed joint.
        let tool = &m.frames[m.frame_id("tool").unwrap_or(usize::MAX)];
        assert_eq!(tool.body, Some(1));
        assert_eq!(tool.kind, FrameKind::Link);
        assert_eq!(tool.placement.trans, [0.0, 0.0, 0.5]);
        let fl = &m.frames[m.frame_id("flange").unwrap_or(usize::MAX)];
        assert_eq!((fl.body, fl.kind), (Some(1), FrameKind::Joint));
        assert_eq!(fl.placement, tool.placement);
        assert!(close(tool.placement.rot[2][1], 1.0)); // Rx(90°): y -> z
    }

    #[test]
    fn frames_follow_pinocchio_order() {
        let xml = robot(&format!(
            "{}{}{}{}{}{}",
            link("base"),
            link("a"),
            link("s1"),
            link("s2"),
            joint("j", "revolute", "base", "a", ""),
            joint("f1", "fixed", "a", "s1", r#"<origin xyz="1 0 0"/>"#)
                + &joint("f2", "fixed", "s1", "s2", r#"<origin xyz="0 2 0"/>"#),
        ));
        let m = parse_ok(&xml, &LoadOptions::default());
        let f: Vec<(&str, Option<usize>, FrameKind)> =
            m.frames.iter().map(|f| (f.name.as_str(), f.body, f.kind)).collect();
        use FrameKind::{Joint as J, Link as L};
        assert_eq!(
            f,
            [
                ("root_joint", Some(0), J),
                ("base", Some(0), L),
                ("j", Some(1), J),
                ("a", Some(1), L),
                ("f1", Some(1), J),
                ("s1", Some(1), L),
                ("f2", Some(1), J),
                ("s2", Some(1), L),
            ]
        );
        // Fixed placements accumulate; a movable body's own link frame is identity.
        assert_eq!(m.frames[7].placement.trans, [1.0, 2.0, 0.0]);
        assert_eq!(m.frames[3].placement, Pose::IDENTITY);
        // A movable joint after a fixed chain is placed through it.
        let xml2 = xml.replace(
            "</robot>",
            &(link("tip") + &joint("k", "prismatic", "s2", "tip", r#"<origin xyz="0 0 3"/>"#) + "</robot>"),
        );
        let m2 = parse_ok(&xml2, &LoadOptions::default());
        let k = &m2.bodies[2];
        assert_eq!((k.joint_name.as_str(), k.parent), ("k", Some(1)));
        assert_eq!(k.placement.trans, [1.0, 2.0, 3.0]);
        assert_eq!(k.kind, JointKind::Prismatic { axis: [1.0, 0.0, 0.0] }); // default axis
    }

    #[test]
    fn rpy_convention_in_origins() {
        let (r, p, y): (f64, f64, f64) = (0.3, -0.4, 1.1);
        let xml = robot(&format!(
            "{}{}{}",
            link("base"),
            link("a"),
            joint(
                "j",
                "revolute",
                "base",
                "a",
                &format!(r#"<origin xyz="1 2 3" rpy="{r} {p} {y}"/><axis xyz="0 0 2"/>"#)
            ),
        ));
        let m = parse_ok(&xml, &fixed());
        let b = &m.bodies[0];
        let (sr, cr, sp, cp, sy, cy) = (r.sin(), r.cos(), p.sin(), p.cos(), y.sin(), y.cos());
        let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
        let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
        let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
        let expect = mat_mul(&mat_mul(&rz, &ry), &rx);
        for i in 0..3 {
            for j in 0..3 {
                assert!((b.placement.rot[i][j] - expect[i][j]).abs() < 1e-15);
            }
        }
        assert_eq!(b.placement.trans, [1.0, 2.0, 3.0]);
        assert_eq!(
            b.kind,
            JointKind::Revolute {
                axis: [0.0, 0.0, 1.0],
                continuous: false
            }
        );
        assert_eq!(b.parent, None);
    }

    #[test]
    fn continuous_and_limits() {
        let xml = robot(&format!(
            "{}{}{}{}{}{}{}",
            link("base"),
            link("a"),
            link("b"),
            link("c"),
            joint(
                "wheel",
                "continuous",
                "base",
                "a",
                r#"<limit effort="5" velocity="10"/>"#
            ),
            joint(
                "knee",
                "revolute",
                "base",
                "b",
                r#"<limit lower="-1" upper="2" effort="3" velocity="4"/>"#
            ),
            joint("nolimit", "revolute", "base", "c", ""),
        ));
        let m = parse_ok(&xml, &fixed());
        let get = |n: &str| m.bodies.iter().find(|b| b.joint_name == n).map(|b| (b.kind, b.limits));
        let (kind, lim) = get("wheel").unwrap_or((JointKind::FreeFlyer, Limits::default()));
        assert_eq!(
            kind,
            JointKind::Revolute {
                axis: [1.0, 0.0, 0.0],
                continuous: true
            }
        );
        assert_eq!(
            lim,
            Limits {
                lower: None,
                upper: None,
                velocity: Some(10.0),
                effort: Some(5.0)
            }
        );
        let (_, lim) = get("knee").unwrap_or((JointKind::FreeFlyer, Limits::default()));
        assert_eq!(
            lim,
            Limits {
                lower: Some(-1.0),
                upper: Some(2.0),
                velocity: Some(4.0),
                effort: Some(3.0)
            }
        );
        let (_, lim) = get("nolimit").unwrap_or((
            JointKind::FreeFlyer,
            Limits {
                lower: Some(9.0),
                ..Limits::default()
            },
        ));
        assert_eq!(lim, Limits::default());
        assert_eq!((m.nq, m.nv), (3, 3)); // continuous: one angle
    }

    fn gripper() -> String {
        robot(&format!(
            "{}{}{}{}{}{}{}",
            link("base"),
            link("palm"),
            link("left"),
            link("right"),
            joint("wrist", "revolute", "base", "palm", r#"<axis xyz="0 0 1"/>"#),
            // The mimic comes before its master in DFS order ("a_" < "b_").
            joint(
                "a_right",
                "prismatic",
                "palm",
                "right",
                r#"<origin xyz="0 -0.1 0"/><axis xyz="0 1 0"/><mimic joint="b_left" multiplier="-1" offset="0.01"/>"#
            ),
            joint(
                "b_left",
                "prismatic",
                "palm",
                "left",
                r#"<origin xyz="0 0.1 0"/><axis xyz="0 1 0"/>"#
            ),
        ))
    }

    #[test]
    fn mimic_uncoupled_is_independent() {
        let m = parse_ok(&gripper(), &LoadOptions::default());
        assert_eq!((m.nq, m.nv), (10, 9));
        assert!(m.bodies.iter().all(|b| b.mimic.is_none()));
        let idx: Vec<usize> = m.bodies.iter().map(|b| b.idx_v).collect();
        assert_eq!(idx, [0, 6, 7, 8]);
    }

    #[test]
    fn mimic_coupled_shares_master_coordinates() {
        let opts = LoadOptions {
            couple_mimic: true,
            ..LoadOptions::default()
        };
        let m = parse_ok(&gripper(), &opts);
        assert_eq!((m.nq, m.nv), (9, 8));
        let names: Vec<&str> = m.bodies.iter().map(|b| b.joint_name.as_str()).collect();
        assert_eq!(names, ["root_joint", "wrist", "a_right", "b_left"]);
        assert_eq!(
            m.bodies[2].mimic,
            Some(Mimic {
                master: 3,
                multiplier: -1.0,
                offset: 0.01
            })
        );
        assert_eq!((m.bodies[3].idx_q, m.bodies[3].idx_v), (8, 7));
        assert_eq!((m.bodies[2].idx_q, m.bodies[2].idx_v), (8, 7));
        assert_eq!((m.bodies[1].idx_q, m.bodies[1].idx_v), (7, 6));
        // Default multiplier and offset.
        let xml = gripper().replace(r#" multiplier="-1" offset="0.01""#, "");
        let m = parse_ok(&xml, &opts);
        assert_eq!(
            m.bodies[2].mimic,
            Some(Mimic {
                master: 3,
                multiplier: 1.0,
                offset: 0.0
            })
        );
    }

    #[test]
    fn mimic_chain_is_rejected_when_coupled() {
        let xml = gripper().replace(
            "</robot>",
            &(link("extra")
                + &joint("c_extra", "revolute", "palm", "extra", r#"<mimic joint="a_right"/>"#)
                + "</robot>"),
        );
        let opts = LoadOptions {
            couple_mimic: true,
            ..LoadOptions::default()
        };
        let e = parse_err(&xml, &opts);
        assert!(e.reason.contains("itself a mimic"), "{e}");
        // Uncoupled it is just another DoF.
        assert_eq!(parse_ok(&xml, &LoadOptions::default()).nv, 10);
    }

    #[test]
    fn fixed_base_drops_world_inertia() {
        let xml = robot(&format!(
            "{}{}{}{}{}",
            link("world"),
            link("pedestal"),
            link("arm"),
            joint("bolt", "fixed", "world", "pedestal", r#"<origin xyz="0 0 1"/>"#),
            joint(
                "j",
                "revolute",
                "pedestal",
                "arm",
                r#"<origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>"#
            ),
        ));
        let m = parse_ok(&xml, &fixed());
        assert_eq!(m.base, BaseKind::Fixed);
        assert_eq!(m.nbodies(), 1);
        assert_eq!((m.nq, m.nv), (1, 1));
        let b = &m.bodies[0];
        assert_eq!((b.parent, b.idx_q, b.idx_v), (None, 0, 0));
        assert_eq!(b.placement.trans, [0.0, 0.0, 1.5]);
        assert!(close(m.total_mass(), 1.0)); // world and pedestal left out
        let f: Vec<(&str, Option<usize>)> = m.frames.iter().map(|f| (f.name.as_str(), f.body)).collect();
        assert_eq!(
            f,
            [
                ("world", None),
                ("bolt", None),
                ("pedestal", None),
                ("j", Some(0)),
                ("arm", Some(0))
            ]
        );
        assert_eq!(m.frames[2].placement.trans, [0.0, 0.0, 1.0]);
        // Floating, the same file has a free flyer carrying world + pedestal.
        let m = parse_ok(&xml, &LoadOptions::default());
        assert_eq!((m.nq, m.nv, m.nbodies()), (8, 7, 2));
        assert!(close(m.total_mass(), 3.0));
        assert_eq!(m.gravity, [0.0, 0.0, -9.81]);
    }

    /// A 100 000-link chain: nothing may recurse on depth.
    #[test]
    fn deep_chain_loads_iteratively() {
        let n = 100_000;
        let mut s = String::with_capacity(n * 300);
        s += "<robot name=\"chain\">\n";
        for i in 0..=n {
            s += &format!(
                "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"0.1\"/><inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"/></inertial></link>\n"
            );
        }
        for i in 0..n {
            // Alternate axes and fixed joints so that merging is exercised.
            let (ty, axis) = match i % 3 {
                0 => ("revolute", "0 1 0"),
                1 => ("fixed", "1 0 0"),
                _ => ("prismatic", "0 0 1"),
            };
            s += &format!(
                "<joint name=\"j{i:06}\" type=\"{ty}\"><parent link=\"l{i}\"/><child link=\"l{}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"{axis}\"/></joint>\n",
                i + 1
            );
        }
        s += "</robot>\n";
        let m = parse_ok(&s, &LoadOptions::default());
        let movable = (0..n).filter(|i| i % 3 != 1).count();
        assert_eq!(m.nbodies(), movable + 1);
        assert_eq!(m.nv, movable + 6);
        assert_eq!(m.bodies[m.nbodies() - 1].parent, Some(m.nbodies() - 2));
        assert_eq!(m.frames.len(), 2 * (n + 1));
    }

    #[test]
    fn near_massless_subtree_loads_with_warning() {
        let xml = robot(&format!(
            "{}{}{}{}{}",
            link("base"),
            link("arm"),
            r#"<link name="sensor"><inertial><origin xyz="0.1 0 0"/><mass value="1e-9"/><inertia ixx="1e-15" ixy="0" ixz="0" iyy="1e-15" iyz="0" izz="1e-15"/></inertial></link>"#,
            joint("j1", "revolute", "base", "arm", r#"<axis xyz="0 0 1"/>"#),
            joint("j2", "revolute", "arm", "sensor", r#"<axis xyz="0 0 1"/>"#),
        ));
        let m = parse_ok(&xml, &LoadOptions::default());
        assert_eq!(m.nv, 8);
        assert!(
            m.warnings
                .iter()
                .any(|w| w.contains("\"j2\"") && w.contains("near-massless")),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn massless_subtree_is_singular() {
        // The same robot with the sensor truly massless: M has a zero row.
        let xml = robot(&format!(
            "{}{}{}{}{}",
            link("base"),
            link("arm"),
            r#"<link name="sensor"/>"#,
            joint("j1", "revolute", "base", "arm", r#"<axis xyz="0 0 1"/>"#),
            joint("j2", "revolute", "arm", "sensor", r#"<axis xyz="0 0 1"/>"#),
        ));
        let e = parse_err(&xml, &LoadOptions::default());
        assert_eq!(e.element, "joint \"j2\"");
        assert!(e.reason.contains("zero inertia about its axis"), "{e}");
        // A point mass on the axis (no rotational inertia) is just as singular,
        // even with the axis unaligned with the frame (rounding).
        let xml = xml.replace(
            r#"<link name="sensor"/>"#,
            r#"<link name="sensor"><inertial><origin xyz="0.3 0.3 0.3"/><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
        ).replace(r#"<axis xyz="0 0 1"/></joint>
</robot>"#, r#"<axis xyz="1 1 1"/></joint>
</robot>"#);
        let e = parse_err(&xml, &LoadOptions::default());
        assert_eq!(e.element, "joint \"j2\"", "{e}");
    }

    #[test]
    fn coaxial_joints_with_massless_link_are_singular() {
        // j1 and j2 share an axis with a massless link between: the subtree of
        // j1 has inertia about the axis (M_11 > 0) but j2 can carry all of it.
        let xml = robot(&format!(
            "{}{}{}{}{}",
            link("base"),
            r#"<link name="mid"/>"#,
            link("tip"),
            joint("j1", "revolute", "base", "mid", r#"<axis xyz="0 0 1"/>"#),
            joint(
                "j2",
                "continuous",
                "mid",
                "tip",
                r#"<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>"#
            ),
        ));
        let e = parse_err(&xml, &LoadOptions::default());
        assert_eq!(e.element, "joint \"j1\"");
        assert!(e.reason.contains("not resisted"), "{e}");
    }

    #[test]
    fn errors_carry_lines() {
        let xml = "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"revolute\">\n<parent link=\"a\"/><child link=\"zz\"/>\n</joint>\n</robot>";
        let e = parse_err(xml, &LoadOptions::default());
        assert_eq!(e.line, Some(4));
        assert_eq!(
            e.to_string(),
            "test.urdf:4: joint \"j\" <child>: unknown child link \"zz\" (no <link> has that name)"
        );
    }

    #[test]
    fn merged_body_check_is_independent_of_links() {
        // Exercise check_body_inertia directly on a synthetic body whose
        // links pass (no slack involved) but whose stored inertia was made
        // inconsistent: the body is checked on its own numbers.
        let links = vec![
            LinkData {
                name: "a".into(),
                line: 1,
                inertial_line: None,
                inertia: BodyInertia::ZERO,
                defects: InertiaDefects::of(&[[0.0; 3]; 3]),
            },
            LinkData {
                name: "b".into(),
                line: 2,
                inertial_line: None,
                inertia: BodyInertia::ZERO,
                defects: InertiaDefects::of(&[[0.0; 3]; 3]),
            },
        ];
        let body = Body {
            joint_name: "j".into(),
            link_name: "a".into(),
            parent: None,
            placement: Pose::IDENTITY,
            kind: JointKind::FreeFlyer,
            inertia: BodyInertia {
                mass: 1.0,
                h: [0.0; 3],
                inertia_o: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]],
            },
            idx_q: 0,
            idx_v: 0,
            mimic: None,
            limits: Limits::default(),
        };
        let cx = Cx { file: "t.urdf" };
        let mut w = Vec::new();
        let e = check_body_inertia(
            &body,
            &[0, 1],
            &links,
            None,
            Policy {
                slack: 0.0,
                lenient: false,
            },
            &cx,
            &mut w,
        );
        assert!(e.is_err_and(|e| e.reason.contains("triangle")));
    }

    #[test]
    fn inertial_conversion_uses_rotated_frame() {
        // I_o = R I_c Rᵀ − m [c]×[c]×, h = m c, checked element-wise.
        let xml = robot(&format!(
            "{}{}{}",
            link("base"),
            r#"<link name="a"><inertial><origin xyz="0.1 -0.2 0.3" rpy="0.5 -0.3 0.2"/><mass value="1.5"/><inertia ixx="0.04" ixy="0.001" ixz="-0.002" iyy="0.05" iyz="0.003" izz="0.06"/></inertial></link>"#,
            joint("j", "revolute", "base", "a", ""),
        ));
        let m = parse_ok(&xml, &fixed());
        let b = &m.bodies[0].inertia;
        let r = rpy_to_rot([0.5, -0.3, 0.2]);
        let ic = [[0.04, 0.001, -0.002], [0.001, 0.05, 0.003], [-0.002, 0.003, 0.06]];
        let c = [0.1, -0.2, 0.3];
        let ric = mat_mul(&mat_mul(&r, &ic), &transpose(&r));
        let sc = mat_mul(&skew(&c), &skew(&c));
        for i in 0..3 {
            assert!(close(b.h[i], 1.5 * c[i]));
            for j in 0..3 {
                assert!((b.inertia_o[i][j] - (ric[i][j] - 1.5 * sc[i][j])).abs() < 1e-15);
            }
        }
        let _ = mat_vec(&r, &c);
    }

    #[test]
    fn coupled_mimic_with_massless_follower_only_warns() {
        // The follower finger is massless: singular on its own (an error when
        // uncoupled) but it moves with its master when coupled.
        let xml = gripper()
            .replace(r#"<link name="right">"#, r#"<link name="right_unused">"#)
            .replace("</robot>", "<link name=\"right\"/>\n</robot>");
        let xml = xml.replace(&link("right_unused"), "");
        let e = parse_err(&xml, &LoadOptions::default());
        assert_eq!(e.element, "joint \"a_right\"", "{e}");
        let m = parse_ok(
            &xml,
            &LoadOptions {
                couple_mimic: true,
                ..LoadOptions::default()
            },
        );
        assert_eq!(m.nv, 8);
        assert!(
            m.warnings
                .iter()
                .any(|w| w.contains("\"a_right\"") && w.contains("mimic coupling")),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn mimic_on_fixed_joint_is_ignored() {
        let xml = robot(&format!(
            "{}{}{}{}",
            link("base"),
            link("a"),
            link("b"),
            joint("j", "revolute", "base", "a", "") + &joint("f", "fixed", "a", "b", r#"<mimic joint="j"/>"#),
        ));
        let m = parse_ok(
            &xml,
            &LoadOptions {
                couple_mimic: true,
                ..LoadOptions::default()
            },
        );
        assert_eq!(m.nv, 7);
        assert!(
            m.warnings.iter().any(|w| w.contains("joint \"f\" <mimic>: ignored")),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn visuals_are_checked_but_not_given_to_urdf_rs() {
        // icub's <texture/> has no filename: urdfdom accepts it, urdf-rs
        // would not. A global <material> too.
        let xml = robot(&format!(
            "<material name=\"m\"><texture/></material>\n<link name=\"base\">{UNIT}<visual><geometry><mesh filename=\"x.stl\"/></geometry><material name=\"metal\"><texture/></material></visual><collision><geometry><sphere radius=\"0.1\"/></geometry></collision></link>\n"
        ));
        let m = parse_ok(&xml, &LoadOptions::default());
        assert_eq!(m.nbodies(), 1);
    }

    #[test]
    fn unreadable_file_is_an_error() {
        let e = match load("/nonexistent/robot.urdf", &LoadOptions::default()) {
            Ok(_) => panic!("loaded a missing file"),
            Err(e) => e,
        };
        assert_eq!(
            (e.file.as_str(), e.element.as_str(), e.line),
            ("/nonexistent/robot.urdf", "file", None)
        );
    }

    #[test]
    fn urdf_1_2_absent_limits_are_none() {
        // urdf-rs fills ±inf for absent URDF 1.2 limits: they are absent, not
        // errors, and not "inf".
        let xml = format!(
            "<robot name=\"r\" version=\"1.2\">\n{}{}{}</robot>\n",
            link("base"),
            link("a"),
            joint("j", "prismatic", "base", "a", r#"<limit upper="0.5"/>"#)
        );
        let m = parse_ok(&xml, &fixed());
        assert_eq!(
            m.bodies[0].limits,
            Limits {
                lower: None,
                upper: Some(0.5),
                velocity: None,
                effort: None
            }
        );
    }

    #[test]
    fn hyq_like_degenerate_feet_warn_only() {
        let xml = robot(&format!(
            "{}{}{}{}",
            r#"<link name="trunk"><inertial><mass value="60"/><inertia ixx="1.5" ixy="0" ixz="0" iyy="8.5" iyz="0" izz="9.2"/></inertial></link>"#,
            link("leg"),
            r#"<link name="foot"><inertial><mass value="1e-6"/><inertia ixx="1e-6" ixy="1e-6" ixz="1e-6" iyy="1e-6" iyz="1e-6" izz="1e-6"/></inertial></link>"#,
            joint("knee", "revolute", "trunk", "leg", r#"<axis xyz="0 1 0"/>"#)
                + &joint("foot_fixed", "fixed", "leg", "foot", r#"<origin xyz="0 0 -0.3"/>"#),
        ));
        let m = parse_ok(&xml, &LoadOptions::default());
        assert!(
            m.warnings
                .iter()
                .any(|w| w.contains("link \"foot\"") && w.contains("triangle")),
            "{:?}",
            m.warnings
        );
    }
}
