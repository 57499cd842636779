//! Pass 3 of the URDF reader (not the writer: that is `model::urdf_export`): the checked tree
//! rewritten as the canonical document urdf-rs then reads.

use super::tree::child_elements;

/// Appends `text` escaped for an XML attribute value or text (`& < > " '` and control characters).
pub(crate) fn write_escaped(out: &mut String, text: &str) {
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Attribute-value normalisation would turn these into spaces.
            c if (c as u32) < 0x20 => out.push_str(&format!("&#{};", c as u32)),
            c => out.push(c),
        }
    }
}

/// Writes element `e` with its plain (non-namespaced) attributes, sorted, and of its children
/// those that `keep` selects (by name, given the parent's name), recursively.
pub(super) fn write_xml(e: &xml::Element, keep: &dyn Fn(&str, &str) -> bool, out: &mut String) {
    out.push('<');
    out.push_str(&e.name);
    let mut attributes: Vec<(&str, &str)> = e
        .attributes
        .iter()
        .filter(|((name, ns), _)| ns.is_none() && name != "xmlns")
        .map(|((name, _), value)| (name.as_str(), value.as_str()))
        .collect();
    attributes.sort_unstable();
    for (name, value) in attributes {
        out.push(' ');
        out.push_str(name);
        out.push_str("=\"");
        write_escaped(out, value);
        out.push('"');
    }
    let mut children = child_elements(e).filter(|c| keep(&e.name, &c.name)).peekable();
    if children.peek().is_none() {
        out.push_str("/>");
        return;
    }
    out.push('>');
    for c in children {
        write_xml(c, keep, out);
    }
    out.push_str("</");
    out.push_str(&e.name);
    out.push('>');
}

/// The part of a URDF the model is built from: links with their inertials and collisions, joints
/// with their origin, ends, axis, limit and mimic. (Visuals, materials, transmissions, Gazebo
/// extensions and text are not read.)
pub(super) fn write_kinematic_urdf(root: &xml::Element, out: &mut String) {
    let keep = |parent: &str, child: &str| match parent {
        "robot" => matches!(child, "link" | "joint"),
        "link" => matches!(child, "inertial" | "collision"),
        "collision" => matches!(child, "origin" | "geometry"),
        "geometry" => matches!(child, "box" | "cylinder" | "sphere" | "mesh" | "capsule"),
        "inertial" => matches!(child, "origin" | "mass" | "inertia"),
        "joint" => matches!(child, "origin" | "parent" | "child" | "axis" | "limit" | "mimic"),
        _ => false,
    };
    write_xml(root, &keep, out);
}
