//! URDF import: against the DH model it was written from, the manufacturer's files, and bad input.

mod support;

use bravo7::kinematics::forward_kinematics;
use bravo7::model::dh::{rot_z, standard_transform, DhTable, RowKind};
use bravo7::model::urdf::{from_urdf_str, import_urdf_file, import_urdf_str};
use bravo7::random::Rng;
use bravo7::{Data, Error, Frame, Model};
use nalgebra::{IsometryMatrix3, Rotation3, Vector3};
use support::*;

fn origin_xml(t: &IsometryMatrix3<f64>) -> String {
    let (r, p, y) = t.rotation.euler_angles();
    let v = t.translation.vector;
    format!("<origin xyz=\"{:e} {:e} {:e}\" rpy=\"{r:e} {p:e} {y:e}\"/>", v.x, v.y, v.z)
}

/// A URDF for a standard-DH table with revolute rows and zero offsets: link i is the joint frame of
/// row i (before its constant part), its inertial (if any) the body placed by the row's constant part.
fn urdf_from_standard_dh(table: &DhTable, model: &Model) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"from_dh\">\n  <link name=\"L0\"/>\n");
    let mut previous = IsometryMatrix3::identity();
    for (i, row) in table.rows.iter().enumerate() {
        assert_eq!(row.kind, RowKind::Revolute);
        let constant = standard_transform(row.d, row.theta, row.a, row.alpha);
        let mut inertial = String::new();
        if let Some(b) = model.bodies().iter().find(|b| b.joint == Some(i)) {
            // Body data are in DH frame i = link i · constant.
            let at_com = constant * IsometryMatrix3::translation(b.inertia.com.x, b.inertia.com.y, b.inertia.com.z);
            let it = &b.inertia.inertia_com;
            inertial = format!(
                "<inertial>{}<mass value=\"{:e}\"/><inertia ixx=\"{:e}\" ixy=\"{:e}\" ixz=\"{:e}\" iyy=\"{:e}\" iyz=\"{:e}\" izz=\"{:e}\"/></inertial>",
                origin_xml(&at_com), b.inertia.mass, it[(0, 0)], it[(0, 1)], it[(0, 2)], it[(1, 1)], it[(1, 2)], it[(2, 2)]
            );
        }
        s += &format!("  <link name=\"L{}\">{inertial}</link>\n", i + 1);
        s += &format!(
            "  <joint name=\"j{}\" type=\"revolute\"><parent link=\"L{i}\"/><child link=\"L{}\"/>{}<axis xyz=\"0 0 1\"/><limit lower=\"-3.14159\" upper=\"3.14159\" effort=\"10\" velocity=\"1\"/></joint>\n",
            i + 1,
            i + 1,
            origin_xml(&previous)
        );
        previous = constant;
    }
    s += &format!(
        "  <link name=\"tip\"/>\n  <joint name=\"to_tip\" type=\"fixed\"><parent link=\"L{}\"/><child link=\"tip\"/>{}</joint>\n</robot>\n",
        table.rows.len(),
        origin_xml(&previous)
    );
    s
}

#[test]
fn urdf_written_from_the_thesis_dh_reproduces_its_fk_and_bodies() {
    let (_, table) = preset_tables().into_iter().next().unwrap();
    let dh_model = bravo7::model::presets::thesis().unwrap();
    let xml = urdf_from_standard_dh(&table, &dh_model);
    let urdf_model = from_urdf_str(&xml, None, None).unwrap();
    assert_eq!(urdf_model.dof(), 6);
    let (mut du, mut dd) = (Data::new(&urdf_model), Data::new(&dh_model));
    let mut rng = Rng::new(21);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let q = random_q(&dh_model, &mut rng);
        let tu = *forward_kinematics(&urdf_model, &mut du, &q).unwrap();
        let td = *forward_kinematics(&dh_model, &mut dd, &q).unwrap();
        worst = worst.max(max_abs_diff(&from_iso(&tu), &from_iso(&td)));
        for (i, qi) in q.iter().enumerate() {
            // URDF link i+1 is DH frame i turned by joint i+1: DH{i} · Rz(q_{i+1}).
            let lu = du.frame_pose(&urdf_model, Frame::Link(i));
            let dh_before = if i == 0 { dd.frame_pose(&dh_model, Frame::Base) } else { dd.frame_pose(&dh_model, Frame::Link(i - 1)) };
            worst = worst.max(max_abs_diff(&from_iso(&lu), &from_iso(&(dh_before * rot_z(*qi)))));
        }
    }
    assert!(worst < 1e-12, "max |FK_urdf - FK_dh| = {worst:e}");
    // Bodies: the same mass properties, expressed in the same (joint) frames.
    assert_eq!(urdf_model.bodies().len(), 6);
    for (bu, bd) in urdf_model.bodies().iter().zip(dh_model.bodies()) {
        assert_eq!(bu.joint, bd.joint);
        let j = bd.joint.unwrap();
        // DH body data are in DH frame j+1 = URDF link j+1 · constant part of row j+1.
        let row = &table.rows[j];
        let expected = bd.inertia.expressed_in(&standard_transform(row.d, row.theta, row.a, row.alpha));
        let got = bu.inertia;
        assert!((got.mass - expected.mass).abs() < 1e-15);
        assert!((got.com - expected.com).amax() < 1e-12, "{} vs {}", got.com, expected.com);
        assert!((got.inertia_com - expected.inertia_com).amax() < 1e-12);
    }
}

#[test]
fn arbitrary_axes_prismatic_and_continuous_joints_follow_the_urdf_formulas() {
    let axis = Vector3::new(1.0, 2.0, -2.0) / 3.0;
    let xml = r#"<robot name="mixed">
      <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="r" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.9"/><axis xyz="1 2 -2"/>
        <limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
      <joint name="p" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.05 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
        <limit lower="-0.1" upper="0.2" effort="50" velocity="0.5"/></joint>
      <joint name="k" type="continuous"><parent link="c"/><child link="d"/>
        <origin xyz="0.02 0 0.1" rpy="1.0 0.5 -0.25"/><axis xyz="0 0 -1"/></joint>
    </robot>"#;
    let model = from_urdf_str(xml, None, None).unwrap();
    assert!(model.joints()[2].continuous && model.joints()[2].limits.upper.is_infinite());
    let mut data = Data::new(&model);
    let rpy = |r: f64, p: f64, y: f64| {
        Rotation3::from_axis_angle(&Vector3::z_axis(), y)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), r)
    };
    let iso = |t: Vector3<f64>, r: Rotation3<f64>| IsometryMatrix3::from_parts(t.into(), r);
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let q = [rng.uniform(-2.0, 2.0), rng.uniform(-0.1, 0.2), rng.uniform(-7.0, 7.0)];
        let expected = iso(Vector3::new(0.1, 0.2, 0.3), rpy(0.3, -0.2, 0.9))
            * iso(Vector3::zeros(), Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q[0]))
            * iso(Vector3::new(0.0, 0.05, 0.0), Rotation3::identity())
            * iso(Vector3::new(0.0, -q[1], 0.0), Rotation3::identity())
            * iso(Vector3::new(0.02, 0.0, 0.1), rpy(1.0, 0.5, -0.25))
            * iso(Vector3::zeros(), Rotation3::from_axis_angle(&Vector3::z_axis(), -q[2]));
        let got = forward_kinematics(&model, &mut data, &q).unwrap();
        assert!(max_abs_diff(&from_iso(got), &from_iso(&expected)) < 1e-12);
    }
}

#[test]
fn the_manufacturers_urdfs_load_with_notes() {
    let (Some(mk1_path), Some(mk2_path)) = (support::reference_file(support::MK1_URDF), support::reference_file(support::MK2_URDF)) else {
        return;
    };
    for path in [&mk1_path, &mk2_path] {
        let import = import_urdf_file(path, Some("base_link"), Some("bravo_jaws_base_link")).unwrap();
        assert_eq!(import.model.dof(), 6);
        assert!(import.model.bodies().is_empty(), "the manufacturer's URDFs carry no inertials");
        assert!(import.notes.iter().any(|n| n.contains("bravo_joint") && n.contains("repeated identical <origin>")), "{:?}", import.notes);
        // Down to the push rod the prismatic jaw joint is part of the chain.
        let with_jaw = import_urdf_file(path, None, Some("bravo_push_rod")).unwrap();
        assert_eq!(with_jaw.model.dof(), 7);
        // Without a tip the leaves are listed.
        let e = import_urdf_file(path, None, None).unwrap_err().to_string();
        assert!(e.contains("several leaf links") && e.contains("bravo_push_rod"), "{e}");
    }
    let mk1 = import_urdf_file(&mk1_path, None, Some("bravo_jaws_base_link")).unwrap();
    assert!(mk1.notes.iter().any(|n| n.contains("bravo_axis_g") && n.contains("velocity=\"0\"")), "{:?}", mk1.notes);
}

fn urdf_error(xml: &str, tip: Option<&str>) -> String {
    match import_urdf_str(xml, None, tip) {
        Err(e @ Error::Urdf(_)) => e.to_string(),
        other => panic!("expected a URDF error, got {other:?}"),
    }
}

#[test]
fn bad_urdfs_are_clear_errors() {
    assert!(urdf_error("<robot name='x'><link name='a'>", None).contains("malformed"));
    let two = |extra: &str, joint_type: &str| {
        format!(
            "<robot name='x'><link name='a'/><link name='b'>{extra}</link><joint name='j' type='{joint_type}'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>"
        )
    };
    assert!(urdf_error(&two("", "floating"), None).contains("only revolute, continuous, prismatic and fixed"));
    let e = urdf_error(
        &two("<inertial><mass value='-1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial>", "revolute"),
        None,
    );
    assert!(e.contains("body b") && e.contains("mass must be > 0"), "{e}");
    assert!(urdf_error(&two("", "revolute"), Some("nope")).contains("tip_link 'nope' is not a link"));
    let dup = "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'><origin xyz='0 0 1'/><origin xyz='0 0 2'/><parent link='a'/><child link='b'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>";
    assert!(urdf_error(dup, None).contains("several <origin> elements that differ"));
    let fixed_only =
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint></robot>";
    assert!(urdf_error(fixed_only, None).contains("at least one moving joint"));
    let bad_limits = two("", "revolute").replace("lower='-1' upper='1'", "lower='1' upper='-1'");
    assert!(urdf_error(&bad_limits, None).contains("upper"), "{}", urdf_error(&bad_limits, None));
    let missing_link = "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='zz'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>";
    assert!(urdf_error(missing_link, None).contains("refers to link 'zz'"));
}

/// `two(extra in link b, joint body)`: links a, b and a revolute joint j between them.
fn two_links(link_b: &str, joint: &str) -> String {
    format!("<robot name='x'><link name='a'/><link name='b'>{link_b}</link><joint name='j' type='revolute'><parent link='a'/><child link='b'/>{joint}</joint></robot>")
}

const LIMIT: &str = "<limit lower='-1' upper='1' effort='1' velocity='1'/>";
const INERTIA: &str = "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/>";

#[test]
fn non_finite_absurd_and_malformed_numbers_are_refused_where_they_stand() {
    let origin = |xyz: &str| two_links("", &format!("<origin xyz='{xyz}'/>{LIMIT}"));
    let cases = [
        (origin("0 0 nan"), "joint 'j' <origin xyz=\"0 0 nan\">: nan is not a finite number"),
        (origin("0 0 inf"), "joint 'j' <origin xyz=\"0 0 inf\">: inf is not a finite number"),
        (origin("0 0 1e400"), "joint 'j' <origin xyz=\"0 0 1e400\">: 1e400 is not a finite number"),
        (
            origin("0 0 1e308"),
            "joint 'j' <origin xyz=\"0 0 1e308\">: 1e308 is out of range: every number must be within ±1e9 (MAX_MAGNITUDE)",
        ),
        // urdf-rs itself drops words silently ("0 foo 0 0" would read as 0 0 0).
        (origin("0 foo 0 0"), "joint 'j' <origin xyz=\"0 foo 0 0\">: 'foo' is not a number"),
        (origin("0 0"), "joint 'j' <origin xyz=\"0 0\">: expected 3 numbers, got 2"),
        (origin("1,2,3"), "joint 'j' <origin xyz=\"1,2,3\">: '1,2,3' is not a number"),
        (two_links("", &format!("<origin rpy='0 0 0 0'/>{LIMIT}")), "joint 'j' <origin rpy=\"0 0 0 0\">: expected 3 numbers, got more"),
        (two_links("", &format!("<axis xyz='0 NaN 1'/>{LIMIT}")), "joint 'j' <axis xyz=\"0 NaN 1\">: NaN is not a finite number"),
        (two_links("", &format!("<axis xyz='0 0 0'/>{LIMIT}")), "joint 'j': <axis xyz=\"0 0 0\"> must be a non-zero vector"),
        (
            two_links("", "<limit lower='-1' upper='nan' effort='1' velocity='1'/>"),
            "joint 'j' <limit upper=\"nan\">: nan is not a finite number",
        ),
        (
            two_links("", "<limit lower='-1e308' upper='1' effort='1' velocity='1'/>"),
            "joint 'j' <limit lower=\"-1e308\">: -1e308 is out of range: every number must be within ±1e9 (MAX_MAGNITUDE)",
        ),
        (
            two_links("", "<limit lower='-1' upper='1' effort='1' velocity='inf'/>"),
            "joint 'j' <limit velocity=\"inf\">: inf is not a finite number",
        ),
        (
            two_links(&format!("<inertial><mass value='NaN'/>{INERTIA}</inertial>"), LIMIT),
            "link 'b' <inertial> <mass value=\"NaN\">: NaN is not a finite number",
        ),
        (
            two_links("<inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1e300'/></inertial>", LIMIT),
            "link 'b' <inertial> <inertia izz=\"1e300\">: 1e300 is out of range: every number must be within ±1e9 (MAX_MAGNITUDE)",
        ),
        (
            two_links(&format!("<inertial><origin xyz='0 0 0' rpy='0 -inf 0'/><mass value='1'/>{INERTIA}</inertial>"), LIMIT),
            "link 'b' <inertial> <origin rpy=\"0 -inf 0\">: -inf is not a finite number",
        ),
    ];
    for (xml, expected) in cases {
        assert_eq!(urdf_error(&xml, None), format!("URDF: {expected}"), "{xml}");
    }
    // Numbers within range are read; a model's translations are bounded further by the model's own
    // check (transform::MAX_TRANSLATION, 1 km).
    assert!(from_urdf_str(&origin("0 0 100"), None, None).is_ok());
    let far = urdf_error(&origin("0 0 1e9"), None);
    assert!(far.contains("MAX_TRANSLATION") || far.contains("MAX_BASE_TRANSLATION"), "{far}");
}

#[test]
fn missing_and_repeated_elements_and_attributes_are_refused_by_name() {
    let fixed = |body: &str| format!("<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='fixed'>{body}</joint></robot>");
    let cases = [
        (two_links("", ""), "joint 'j' is revolute and has no <limit> element (URDF requires one for revolute and prismatic joints)"),
        (two_links("", "<limit lower='-1' upper='1' effort='1'/>"), "joint 'j' <limit> has no velocity attribute"),
        (two_links("", "<limit lower='-1' upper='1' velocity='1'/>"), "joint 'j' <limit> has no effort attribute"),
        (two_links("", &format!("<axis/>{LIMIT}")), "joint 'j' <axis> has no xyz attribute"),
        (two_links("", &format!("{LIMIT}{LIMIT}")), "joint 'j' has 2 <limit> elements, expected at most one"),
        (two_links("<inertial><mass value='1'/></inertial>", LIMIT), "link 'b' <inertial> has no <inertia> element"),
        (two_links(&format!("<inertial>{INERTIA}</inertial>"), LIMIT), "link 'b' <inertial> has no <mass> element"),
        (two_links("<inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0'/></inertial>", LIMIT), "link 'b' <inertial> <inertia> has no izz attribute"),
        (two_links(&format!("<inertial><mass/>{INERTIA}</inertial>"), LIMIT), "link 'b' <inertial> <mass> has no value attribute"),
        (
            two_links(&format!("<inertial><mass value='1'/>{INERTIA}</inertial><inertial><mass value='1'/>{INERTIA}</inertial>"), LIMIT),
            "link 'b' has 2 <inertial> elements, expected at most one",
        ),
        (fixed("<parent link='a'/>"), "joint 'j' has no <child> element"),
        (fixed("<parent link='a'/><child link='b'/><child link='b'/>"), "joint 'j' has 2 <child> elements, expected one"),
        (fixed("<parent/><child link='b'/>"), "joint 'j' <parent> has no link attribute"),
        (fixed("<parent link=''/><child link='b'/>"), "joint 'j' <parent> has an empty link"),
        ("<robot name='x'><link name='a'/><link name='b'/><joint name='j'><parent link='a'/><child link='b'/></joint></robot>".into(), "joint 'j' has no type attribute"),
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='Revolute'><parent link='a'/><child link='b'/></joint></robot>".into(),
            "joint 'j' has type 'Revolute'; expected one of revolute, continuous, prismatic, fixed, floating, planar, spherical",
        ),
        ("<robot><link name='a'/></robot>".into(), "<robot> has no name attribute"),
        ("<robot name='x'><link/></robot>".into(), "<link> #1 has no name attribute"),
        ("<urdf name='x'><link name='a'/></urdf>".into(), "the root element is <urdf>, expected <robot>"),
        ("<robot name='x' version='2.0'><link name='a'/></robot>".into(), "<robot version=\"2.0\">: expected URDF version 1.0, 1.1 or 1.2"),
        ("<robot name='x' version='one'><link name='a'/></robot>".into(), "<robot version=\"one\">: expected URDF version 1.0, 1.1 or 1.2"),
        (
            fixed("<parent link='a'/><child link='b'/><origin quat_xyzw='0 0 0 1'/>"),
            "joint 'j' <origin quat_xyzw>: quaternions need <robot version=\"1.1\"> or later (URDF 1.0 readers ignore them)",
        ),
        (
            fixed("<parent link='a'/><child link='b'/><origin quat_xyzw='0 0 0 0'/>").replace("name='x'", "name='x' version='1.1'"),
            "joint 'j' <origin quat_xyzw=\"0 0 0 0\">: the quaternion must be non-zero",
        ),
    ];
    for (xml, expected) in cases {
        assert_eq!(urdf_error(&xml, None), format!("URDF: {expected}"), "{xml}");
    }
}

#[test]
fn documents_that_other_readers_would_read_differently_are_refused() {
    let ok = "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='continuous'><parent link='a'/><child link='b'/></joint></robot>";
    assert_eq!(from_urdf_str(ok, None, None).unwrap().dof(), 1);
    let cases = [
        // RustyXML stops after the first root element and skips stray text: both are refused.
        (format!("{ok}<robot name='y'/>"), "malformed XML: a second top-level element at line 1; a URDF document has one <robot> element"),
        (format!("{ok}\ntrailing"), "malformed XML: text outside the root element at line 2"),
        (format!("junk{ok}"), "malformed XML: text outside the root element at line 1"),
        // Names RustyXML accepts but another XML parser would split into other elements.
        (ok.replace("<link name='a'/>", "<link name='a' b>c='1'/>"), "malformed XML: <link b>c=...> is not a valid attribute name"),
        // Namespaced elements are not URDF: an unexpanded xacro file says so.
        (
            ok.replace("<robot name='x'>", "<robot name='x' xmlns:xacro='http://ros.org/wiki/xacro'><xacro:include filename='arm.xacro'/>"),
            "element <include> is in the XML namespace 'http://ros.org/wiki/xacro'; URDF elements have none (is this an unexpanded xacro file?)",
        ),
        // More than 250 ']' in a row in CDATA overflow RustyXML's counter (a panic in debug builds).
        (ok.replace("<link name='a'/>", &format!("<link name='a'><![CDATA[{}]]></link>", "]".repeat(300))), "malformed XML: more than 250 ']' in a row inside CDATA at line 1"),
    ];
    for (xml, expected) in cases {
        assert_eq!(urdf_error(&xml, None), format!("URDF: {expected}"), "{xml}");
    }
    // A namespace declaration that makes urdf-rs's own printer panic ("No namespace prefix bound")
    // is dropped with the other namespace declarations, as are foreign attributes.
    let rebinds = ok.replace("<robot name='x'>", "<robot name='x' xmlns:xmlns='v' xmlns:p='u' p:name='other'>");
    assert_eq!(from_urdf_str(&rebinds, None, None).unwrap().name(), "x");
    // Elements URDF does not define are not read, not even one that serde would take for the
    // joint's name attribute.
    let shadow = ok.replace("<parent link='a'/>", "<parent link='a'/><name>other</name>");
    assert_eq!(from_urdf_str(&shadow, None, None).unwrap().joints()[0].name, "j");
    // Visuals, collisions and extensions are not read, so their content cannot make it fail.
    let decorated = ok.replace(
        "<link name='b'/>",
        "<link name='b'><visual><geometry><box size='1 2'/></geometry></visual></link><gazebo reference='b'><x/></gazebo>",
    );
    assert_eq!(from_urdf_str(&decorated, None, None).unwrap().dof(), 1);
}

#[test]
fn the_hand_written_fixtures_read_as_written() {
    // planar_2r: the tip at (0.5 c1 + 0.4 c12, 0.5 s1 + 0.4 s12, 0.1), per its header comment.
    let planar = from_urdf_str(include_str!("fixtures/planar_2r.urdf"), None, None).unwrap();
    assert_eq!(planar.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["shoulder", "elbow"]);
    assert_eq!((planar.joints()[1].limits.lower, planar.joints()[1].limits.effort), (-2.8, 20.0));
    assert_eq!(planar.bodies().len(), 2);
    assert_eq!(planar.total_mass(), 3.5);
    let mut data = Data::new(&planar);
    let mut rng = Rng::new(5);
    for _ in 0..100 {
        let q = random_q(&planar, &mut rng);
        let tip = forward_kinematics(&planar, &mut data, &q).unwrap().translation.vector;
        let expected = Vector3::new(0.5 * q[0].cos() + 0.4 * (q[0] + q[1]).cos(), 0.5 * q[0].sin() + 0.4 * (q[0] + q[1]).sin(), 0.1);
        assert!((tip - expected).amax() < 1e-14, "{tip} vs {expected}");
    }
    // mixed_joints: four moving joints; the fingers hang off the chain; the repeated origin noted.
    let mixed = import_urdf_str(include_str!("fixtures/mixed_joints.urdf"), None, Some("tool")).unwrap();
    let names: Vec<&str> = mixed.model.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["turret_joint", "lift", "shoulder", "wrist_joint"]);
    assert!(mixed.model.joints()[0].continuous);
    assert_eq!(mixed.model.bodies().len(), 4, "the fingers' inertials are not on the chain");
    assert!(mixed.notes.iter().any(|n| n.contains("mount_joint") && n.contains("repeated identical <origin>")), "{:?}", mixed.notes);
    assert!(mixed.notes.iter().any(|n| n.contains("finger_left") && n.contains("not part of the model")), "{:?}", mixed.notes);
    // The tool frame at q = 0: mount (0 0 0.1, yaw 90°), lift origin (0 0 0.1), shoulder
    // (0.05 0 0.3), wrist (0.3 0 0, rpy 0.3 -0.2 0.1), flange (0.05 0 0, 45° about y), tool (0 0 0.08).
    let mut data = Data::new(&mixed.model);
    let tool = *forward_kinematics(&mixed.model, &mut data, &[0.0; 4]).unwrap();
    let rpy = |r: f64, p: f64, y: f64| {
        Rotation3::from_axis_angle(&Vector3::z_axis(), y)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), p)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), r)
    };
    let iso = |t: [f64; 3], r: Rotation3<f64>| IsometryMatrix3::from_parts(Vector3::from(t).into(), r);
    let expected = iso([0.0, 0.0, 0.1], rpy(0.0, 0.0, std::f64::consts::FRAC_PI_2))
        * iso([0.0, 0.0, 0.1], Rotation3::identity())
        * iso([0.05, 0.0, 0.3], Rotation3::identity())
        * iso([0.3, 0.0, 0.0], rpy(0.3, -0.2, 0.1))
        * iso([0.05, 0.0, 0.0], Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_4))
        * iso([0.0, 0.0, 0.08], Rotation3::identity());
    assert!(max_abs_diff(&from_iso(&tool), &from_iso(&expected)) < 1e-12);
    // unlimited_1_2: URDF 1.2 reads left-out limits as none.
    let unlimited = from_urdf_str(include_str!("fixtures/unlimited_1_2.urdf"), None, None).unwrap();
    let l = unlimited.joints()[0].limits;
    assert!(l.lower == f64::NEG_INFINITY && l.upper == f64::INFINITY && l.velocity == f64::INFINITY && l.effort == 12.0, "{l:?}");
    let l = unlimited.joints()[1].limits;
    assert!(l.lower == -0.2 && l.upper == 0.2 && l.velocity == f64::INFINITY && l.effort == f64::INFINITY, "{l:?}");
}

#[test]
fn names_with_markup_characters_survive_to_urdf_and_back() {
    use bravo7::model::{Body, Inertia, JointKind, JointLimits, JointSpec, ModelBuilder};
    use nalgebra::{Matrix3, Translation3, Unit};
    let model_name = "arm \"one\" <two> & 'three' -- --> <!-- end";
    let joint_names =
        ["j\"1\"", "<j2>", "j&3;&amp;", "j'4'", "--j5-->", "tool_fixed", "frame1_fixed", "tab\tand\nnew line", "θ₁ <![CDATA[x]]>"];
    let mut rng = Rng::new(77);
    let mut b = ModelBuilder::new(model_name);
    for (i, name) in joint_names.iter().enumerate() {
        let axis = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let turn = Unit::new_normalize(Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
        let pre = IsometryMatrix3::from_parts(
            Translation3::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)),
            Rotation3::from_axis_angle(&turn, rng.uniform(-3.0, 3.0)),
        );
        let kind = if i % 3 == 2 { JointKind::Prismatic } else { JointKind::Revolute };
        let limits = JointLimits { lower: -1.5, upper: 1.5, velocity: 2.0, effort: 10.0 };
        b = b.joint(JointSpec { name: name.to_string(), kind, axis, continuous: false, limits }, pre, IsometryMatrix3::identity());
        let inertia = Inertia::new(1.0, Vector3::new(0.01, 0.02, 0.03), Matrix3::from_diagonal(&Vector3::new(0.01, 0.012, 0.015)));
        b = b.body(Body {
            name: format!("body <{i}> & \"{name}\" --"),
            joint: Some(i),
            inertia,
            volume: 0.0,
            center_of_buoyancy: Vector3::zeros(),
            hydrodynamics: None,
        });
    }
    let model = b.tool(IsometryMatrix3::translation(0.0, 0.0, 0.1)).build().unwrap();
    let xml = model.to_urdf();
    // No name leaks into a comment, and the markup of the names is escaped.
    assert!(!xml.contains("<!-- end") && !xml.contains("<j2>") && !xml.contains("--j5-->"), "{xml}");
    let back = from_urdf_str(&xml, Some("base_link"), Some("tool")).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    assert_eq!(back.name(), model_name);
    let names: Vec<&str> = back.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, joint_names);
    let (mut d1, mut d2) = (Data::new(&model), Data::new(&back));
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let q = random_q(&model, &mut rng);
        let t1 = *forward_kinematics(&model, &mut d1, &q).unwrap();
        let t2 = *forward_kinematics(&back, &mut d2, &q).unwrap();
        worst = worst.max(max_abs_diff(&from_iso(&t1), &from_iso(&t2)));
    }
    assert!(worst < 1e-12, "max |FK - FK(to_urdf)| = {worst:e}");
    // A model without a name is written as "unnamed" (a URDF robot needs a name).
    let unnamed = model.clone().with_name("");
    assert_eq!(from_urdf_str(&unnamed.to_urdf(), Some("base_link"), Some("tool")).unwrap().name(), "unnamed");
}

// Collision geometry: to_urdf writes it, from_urdf reads it.

const PRESETS: [&str; 6] = ["thesis", "bravo7", "bravo7_mk2", "bravo7_mk2_ft", "bravo5_mk2", "alpha5"];

/// Every object's world pose at `q` (frame pose after FK times its placement), by name.
fn world_objects(model: &Model, data: &mut Data, q: &[f64]) -> Vec<(String, IsometryMatrix3<f64>, bravo7::collision::Shape)> {
    forward_kinematics(model, data, q).unwrap();
    model.collision_geometry().objects().iter().map(|o| (o.name.clone(), data.frame_pose(model, o.frame) * o.placement, o.shape)).collect()
}

/// The largest difference between the world poses (4 × 4 entries, m and unitless) of the objects
/// of `a` and the objects of `b` with the same names, over `states` random configurations; panics
/// when the names or shapes differ.
fn worst_pose_difference(a: &Model, b: &Model, states: usize, seed: u64) -> f64 {
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut rng = Rng::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..states {
        let q = random_q(a, &mut rng);
        let (oa, ob) = (world_objects(a, &mut da, &q), world_objects(b, &mut db, &q));
        assert_eq!(oa.len(), ob.len());
        for (name, pose, shape) in &oa {
            let Some((_, other, other_shape)) = ob.iter().find(|(n, _, _)| n == name) else { panic!("'{name}' was not read back") };
            assert_eq!(shape, other_shape, "{name}");
            worst = worst.max(max_abs_diff(&from_iso(pose), &from_iso(other)));
        }
    }
    worst
}

#[test]
fn every_presets_collision_objects_survive_to_urdf_and_back() {
    for name in PRESETS {
        let model = bravo7::model::presets::by_name(name).unwrap().unwrap();
        let xml = model.to_urdf();
        assert_eq!(xml.matches("<collision ").count(), model.collision_geometry().len(), "{name}");
        let back = bravo7::model::urdf::import_urdf_str(&xml, Some("base_link"), Some("tool")).unwrap();
        assert!(back.notes.iter().all(|n| !n.contains("collision")), "{name}: {:?}", back.notes);
        // The placements are written as they are (full digits, rpy that rebuild the rotation to
        // rounding), composed onto the frames by the reader: measured within 1.5e-15.
        let worst = worst_pose_difference(&model, &back.model, 200, 5);
        let (mut d0, mut d1) = (Data::new(&model), Data::new(&back.model));
        let mut rng = Rng::new(5);
        let mut fk: f64 = 0.0;
        for _ in 0..200 {
            let q = random_q(&model, &mut rng);
            let (t0, t1) = (*forward_kinematics(&model, &mut d0, &q).unwrap(), *forward_kinematics(&back.model, &mut d1, &q).unwrap());
            fk = fk.max(max_abs_diff(&from_iso(&t0), &from_iso(&t1)));
        }
        eprintln!("{name}: objects' world poses within {worst:e}, tool FK within {fk:e}");
        assert!(worst < 1e-12, "{name}: world poses of the objects differ by {worst:e} (tool FK by {fk:e})");
        // The same allowed pairs, by name (the URDF groups the objects by frame, so indices may move).
        let named = |m: &Model| -> std::collections::BTreeSet<(String, String)> {
            let g = m.collision_geometry();
            let objects = g.objects();
            g.allowed_pairs()
                .iter()
                .map(|&(i, j)| {
                    let (a, b) = (objects[i].name.clone(), objects[j].name.clone());
                    if a < b {
                        (a, b)
                    } else {
                        (b, a)
                    }
                })
                .collect()
        };
        assert_eq!(named(&model), named(&back.model), "{name}");
        // Negative check: one object moved by 1 µm in the written file is seen.
        let moved = model.collision_geometry().objects()[0].placement.translation.vector.x;
        let needle = format!("xyz=\"{moved} ");
        assert!(xml.contains(&needle), "{name}: {needle}");
        let shifted = xml.replacen(&needle, &format!("xyz=\"{} ", moved + 1e-6), 1);
        let shifted = from_urdf_str(&shifted, Some("base_link"), Some("tool")).unwrap();
        assert!(worst_pose_difference(&model, &shifted, 1, 5) > 0.9e-6, "{name}");
    }
}

/// A three-joint arm with a sphere on the base, a box on link 0, a capsule on link 2 and on the
/// tool, and the shapes URDF cannot hold: a half-space and a tank wall on the world, a half-space on
/// link 1.
fn arm_with_every_shape() -> Model {
    use bravo7::collision::Shape;
    use bravo7::model::{CollisionGeometry, CollisionObject, JointKind, JointLimits, JointSpec, ModelBuilder};
    use nalgebra::{Translation3, Unit};
    let mut rng = Rng::new(31);
    let mut turn = || {
        let axis = Unit::new_normalize(Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
        IsometryMatrix3::from_parts(
            Translation3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)),
            Rotation3::from_axis_angle(&axis, rng.uniform(-3.0, 3.0)),
        )
    };
    let mut b = ModelBuilder::new("shapes").base(turn());
    for i in 0..3 {
        let limits = JointLimits { lower: -2.0, upper: 2.0, velocity: 1.0, effort: 1.0 };
        let spec = JointSpec { name: format!("j{i}"), kind: JointKind::Revolute, axis: Vector3::z(), continuous: false, limits };
        b = b.joint(spec, turn(), turn());
    }
    let model = b.tool(turn()).build().unwrap();
    let mut g = CollisionGeometry::new(3);
    let objects = [
        ("ball", Frame::Base, Shape::sphere(0.05).unwrap()),
        ("crate <1>", Frame::Link(0), Shape::cuboid([0.1, 0.2, 0.3]).unwrap()),
        ("floor", Frame::Link(1), Shape::half_space().unwrap()),
        ("forearm", Frame::Link(2), Shape::capsule(0.04, 0.25).unwrap()),
        ("jaw", Frame::Tool, Shape::capsule(0.02, 0.05).unwrap()),
        ("tank floor", Frame::World, Shape::half_space().unwrap()),
        ("tank", Frame::World, Shape::tank_wall(1.5).unwrap()),
    ];
    for (name, frame, shape) in objects {
        g.add(CollisionObject { name: name.into(), frame, placement: turn(), shape }).unwrap();
    }
    g.allow_same_and_adjacent_frames();
    model.with_collision_geometry(g).unwrap()
}

#[test]
fn a_capsule_is_written_as_its_cylinder_and_two_end_spheres_and_unbounded_or_world_objects_are_named_in_comments() {
    use bravo7::collision::{signed_distance, Shape};
    let model = arm_with_every_shape();
    let xml = model.to_urdf();
    for k in [2, 5, 6] {
        assert!(xml.contains(&format!("<!-- collision object {k} (")), "object {k} is not reported:\n{xml}");
    }
    assert!(xml.contains("name=\"crate &lt;1&gt;\""), "{xml}");
    let back = from_urdf_str(&xml, Some("base_link"), Some("tool")).unwrap();
    let g = back.collision_geometry();
    let names: Vec<&str> = g.objects().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["ball", "crate <1>", "forearm/cylinder", "forearm/end0", "forearm/end1", "jaw/cylinder", "jaw/end0", "jaw/end1"]);
    // Each capsule is the union of its parts: outside it, its distance to a small probe ball is the
    // least of the parts' distances; inside, the probe's centre is inside a part.
    let (mut d0, mut d1) = (Data::new(&model), Data::new(&back));
    let mut rng = Rng::new(8);
    let probe = Shape::sphere(1e-3).unwrap();
    let mut outside = 0;
    for _ in 0..300 {
        let q = random_q(&model, &mut rng);
        let (original, read) = (world_objects(&model, &mut d0, &q), world_objects(&back, &mut d1, &q));
        for (capsule, first) in [(3, 2), (4, 5)] {
            let (_, pose, shape) = &original[capsule];
            let Shape::Capsule { radius, length } = *shape else { panic!() };
            let centre = pose
                * nalgebra::Point3::new(
                    rng.uniform(-2.0, 2.0) * radius,
                    rng.uniform(-2.0, 2.0) * radius,
                    rng.uniform(-1.0, 1.0) * (length + 2.0 * radius),
                );
            let at = IsometryMatrix3::translation(centre.x, centre.y, centre.z);
            let whole = signed_distance(shape, pose, &probe, &at).unwrap().distance;
            let parts = (first..first + 3)
                .map(|p| signed_distance(&read[p].2, &read[p].1, &probe, &at).unwrap().distance)
                .fold(f64::INFINITY, f64::min);
            if whole > 0.0 {
                outside += 1;
                assert!((whole - parts).abs() < 1e-12, "{whole} against {parts}");
            } else {
                assert!(parts <= 1e-12, "{whole} against {parts}");
            }
        }
    }
    assert!(outside > 100, "{outside}");
    // The parts of a capsule sit on its frame, its end spheres at ±length/2 along its segment.
    let (original, read) = (world_objects(&model, &mut d0, &[0.3, -0.2, 0.1]), world_objects(&back, &mut d1, &[0.3, -0.2, 0.1]));
    let (pose, end0, end1) = (original[3].1, read[3].1, read[4].1);
    assert!(max_abs_diff(&from_iso(&(pose * IsometryMatrix3::translation(0.0, 0.0, -0.125))), &from_iso(&end0)) < 1e-12);
    assert!(max_abs_diff(&from_iso(&(pose * IsometryMatrix3::translation(0.0, 0.0, 0.125))), &from_iso(&end1)) < 1e-12);
    assert_eq!(read[2].2, Shape::cylinder(0.04, 0.25).unwrap());
    assert_eq!(read[3].2, Shape::sphere(0.04).unwrap());
}

/// A two-joint URDF: a collision on a fixed child of the first moving link, a mesh, a finger off
/// the chain with a box, and `extra` inside link `l1`.
fn urdf_with_collisions(extra: &str) -> String {
    format!(
        r#"<robot name="c">
  <link name="base"><collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <link name="l1">{extra}<collision name="shell"><origin xyz="0 0 0.05"/><geometry><mesh filename="package://arm/shell.stl"/></geometry></collision></link>
  <link name="bracket"><collision name="pin"><origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <link name="finger"><collision><geometry><box size="0.01 0.01 0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="l1"/><child link="bracket"/><origin xyz="0.2 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="j2" type="revolute"><parent link="bracket"/><child link="l2"/><origin xyz="0 0.3 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="grip" type="prismatic"><parent link="l2"/><child link="finger"/><axis xyz="0 1 0"/><limit lower="0" upper="0.02" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

#[test]
fn from_urdf_reads_collision_primitives_onto_the_models_frames_and_notes_what_it_does_not_read() {
    use bravo7::collision::Shape;
    let import = import_urdf_str(&urdf_with_collisions(""), Some("base"), Some("l2")).unwrap();
    let (model, notes) = (&import.model, &import.notes);
    assert!(notes.iter().any(|n| n.contains("'l1'") && n.contains("package://arm/shell.stl") && n.contains("mesh")), "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("'finger'") && n.contains("<collision>")), "{notes:?}");
    let g = model.collision_geometry();
    let names: Vec<&str> = g.objects().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["base/0", "pin", "l2/0"]);
    assert_eq!(g.objects()[0].frame, Frame::Base);
    assert_eq!(g.objects()[1].frame, Frame::Link(0), "the bracket is fixed to l1, moved by joint 0");
    assert_eq!(g.objects()[2].frame, Frame::Link(1));
    assert_eq!(g.objects()[1].shape, Shape::cylinder(0.02, 0.1).unwrap());
    // The pin's world pose, by hand: Tz(0.1) Rz(q1) · bracket (0.2, 0, 0), Rz(π/2) · the collision origin.
    let mut data = Data::new(model);
    let q = [0.7, -0.4];
    forward_kinematics(model, &mut data, &q).unwrap();
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let at = |x: f64, y: f64, z: f64, r: Rotation3<f64>| IsometryMatrix3::from_parts(nalgebra::Translation3::new(x, y, z), r);
    let rpy = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.2)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
    let expected = at(0.0, 0.0, 0.1, rz(0.7)) * at(0.2, 0.0, 0.0, rz(std::f64::consts::FRAC_PI_2)) * at(0.01, 0.02, 0.03, rpy);
    let got = data.frame_pose(model, g.objects()[1].frame) * g.objects()[1].placement;
    assert!(max_abs_diff(&from_iso(&got), &from_iso(&expected)) < 1e-12, "{got:?}");
    // The sphere rides on l2: Tz(0.1) Rz(q1) Tx(0.2) Rz(π/2) Ty(0.3) Rx(q2).
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), -0.4);
    let expected = at(0.0, 0.0, 0.1, rz(0.7)) * at(0.2, 0.0, 0.0, rz(std::f64::consts::FRAC_PI_2)) * at(0.0, 0.3, 0.0, rx);
    let got = data.frame_pose(model, Frame::Link(1)) * g.objects()[2].placement;
    assert!(max_abs_diff(&from_iso(&got), &from_iso(&expected)) < 1e-12, "{got:?}");
    // The rule's allowed pairs: base–l1's pin (adjacent), pin–sphere (adjacent); base–sphere checked.
    assert_eq!(g.allowed_pairs(), &[(0, 1), (1, 2)]);
    // A name given twice is made unique, with a note.
    let twice = import_urdf_str(
        &urdf_with_collisions(r#"<collision name="pin"><geometry><sphere radius="0.01"/></geometry></collision>"#),
        Some("base"),
        Some("l2"),
    )
    .unwrap();
    let names: Vec<&str> = twice.model.collision_geometry().objects().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["base/0", "pin", "pin_", "l2/0"]);
    assert!(twice.notes.iter().any(|n| n.contains("'pin' is taken")), "{:?}", twice.notes);
}

#[test]
fn bad_collision_elements_are_refused_naming_the_link() {
    for (extra, expected) in [
        (r#"<collision><geometry><sphere radius="-0.1"/></geometry></collision>"#, "link 'l1' <collision> #1: "),
        (r#"<collision><geometry><box size="0.1 0.2"/></geometry></collision>"#, "expected 3 numbers, got 2"),
        (r#"<collision><geometry><cylinder radius="0.1"/></geometry></collision>"#, "has no length attribute"),
        (r#"<collision><geometry><sphere radius="nan"/></geometry></collision>"#, "nan is not a finite number"),
        (
            r#"<collision><geometry><cone radius="1"/></geometry></collision>"#,
            "holds <cone>; expected one of box, cylinder, sphere, mesh, capsule",
        ),
        (r#"<collision><geometry><sphere radius="1"/><box size="1 1 1"/></geometry></collision>"#, "exactly one shape"),
        (
            r#"<collision><origin xyz="0 0 0"/><origin xyz="1 0 0"/><geometry><sphere radius="1"/></geometry></collision>"#,
            "several <origin>",
        ),
        (r#"<collision/>"#, "link 'l1' <collision> #1 has no <geometry> element"),
        (r#"<collision><geometry><mesh/></geometry></collision>"#, "has no filename attribute"),
    ] {
        let e = import_urdf_str(&urdf_with_collisions(extra), Some("base"), Some("l2")).unwrap_err().to_string();
        assert!(e.contains(expected) && e.contains("l1"), "{extra}: {e}");
    }
    // Negative check: the same element with a good radius reads.
    assert!(import_urdf_str(
        &urdf_with_collisions(r#"<collision><geometry><sphere radius="0.1"/></geometry></collision>"#),
        Some("base"),
        Some("l2")
    )
    .is_ok());
}

/// The manufacturer's URDFs read their `<collision>` primitives: per link on the chain, the same
/// number, kinds and sizes (exactly) as the preset derived from that file; within a link, the
/// objects' placements relative to each other agree to 1e-8 m (measured 1.3e-9 m: the DH/URDF spread
/// of docs/collision.md moves a link's objects together). The preset frames are DH frames, the URDF's
/// are its own: absolute placements are not comparable.
#[test]
fn the_manufacturers_urdfs_give_the_presets_primitives() {
    for (file, preset) in [(support::MK1_URDF, "bravo7"), (support::MK2_URDF, "bravo7_mk2")] {
        let Some(path) = support::reference_file(file) else { return };
        let import = import_urdf_file(&path, Some("base_link"), Some("bravo_jaws_base_link")).unwrap();
        let preset = bravo7::model::presets::by_name(preset).unwrap().unwrap();
        let (read, shipped) = (import.model.collision_geometry(), preset.collision_geometry());
        // Every read object is a preset object of the same name (link/index) and shape.
        for o in read.objects() {
            let Some(k) = shipped.index_of(&o.name) else { panic!("{file}: '{}' is not in the preset", o.name) };
            assert_eq!(o.shape, shipped.objects()[k].shape, "{file}: {}", o.name);
        }
        // The preset objects not read are the fingers', which hang off the chain (noted).
        let missing: Vec<&str> = shipped.objects().iter().map(|o| o.name.as_str()).filter(|n| read.index_of(n).is_none()).collect();
        assert!(!missing.is_empty() && missing.iter().all(|n| n.contains("finger")), "{file}: {missing:?}");
        for n in &missing {
            let link = n.split('/').next().unwrap();
            assert!(import.notes.iter().any(|note| note.contains(&format!("'{link}'")) && note.contains("<collision>")), "{file}: {link}");
        }
        // Relative placements within a URDF link.
        let mut worst: f64 = 0.0;
        let mut compared = 0;
        for a in read.objects() {
            for b in read.objects() {
                if a.name >= b.name || a.name.split('/').next() != b.name.split('/').next() {
                    continue;
                }
                let (pa, pb) =
                    (&shipped.objects()[shipped.index_of(&a.name).unwrap()], &shipped.objects()[shipped.index_of(&b.name).unwrap()]);
                if pa.frame != pb.frame {
                    continue;
                }
                let relative_read = a.placement.inverse() * b.placement;
                let relative_shipped = pa.placement.inverse() * pb.placement;
                worst = worst.max((relative_read.translation.vector - relative_shipped.translation.vector).norm());
                compared += 1;
            }
        }
        assert!(compared >= 20 && worst < 1e-8, "{file}: {compared} pairs, worst {worst:e} m");
        eprintln!("{file}: {} objects read, {compared} same-link pairs, relative placements within {worst:e} m", read.len());
    }
}
