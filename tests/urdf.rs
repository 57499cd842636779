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
