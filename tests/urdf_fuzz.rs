//! The URDF reader against hostile input: a seeded mutation fuzzer over the project's fixtures, the
//! presets' own URDF export and (when present) the manufacturer's files, and targeted documents
//! for each resource attack (deep nesting, cycles, self-loops, 20 000 joints, duplicate names).
//!
//! Every import must return `Ok` or `Err` — never panic, overflow its stack, hang or allocate
//! without bound — and every model it returns must have finite kinematics.

mod support;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use bravo7::kinematics::forward_kinematics;
use bravo7::model::urdf::{import_urdf_str, UrdfImport};
use bravo7::random::Rng;
use bravo7::{Data, Error};

/// Mutants in all, spread round-robin over the seeds. Measured in the test profile (dev: opt-level
/// 1, dependencies optimised) on the project's 2-core machine: 100 000 take about 50 s of CPU
/// (0.5 ms each, most of it in the XML parsers), split over [`FUZZ_THREADS`] test functions that the
/// harness runs in parallel: about 47 s of wall time with another build running beside it, about
/// 26 s without.
const MUTANTS: usize = 100_000;

/// The fuzz run is split into this many #[test] functions (one per core of the project's machine).
const FUZZ_THREADS: usize = 2;

/// A seed document and the tip link that makes it import as it is.
struct Seed {
    name: String,
    text: String,
    tip: Option<String>,
}

fn seeds() -> Vec<Seed> {
    let mut out = Vec::new();
    let fixture = |name: &str, text: &str, tip: Option<&str>| Seed {
        name: format!("fixture {name}"),
        text: text.to_string(),
        tip: tip.map(str::to_string),
    };
    out.push(fixture("planar_2r", include_str!("fixtures/planar_2r.urdf"), None));
    out.push(fixture("mixed_joints", include_str!("fixtures/mixed_joints.urdf"), Some("tool")));
    out.push(fixture("unlimited_1_2", include_str!("fixtures/unlimited_1_2.urdf"), None));
    for model in support::presets() {
        out.push(Seed { name: format!("to_urdf of preset {}", model.name()), text: model.to_urdf(), tip: Some("tool".into()) });
    }
    for relative in [support::MK1_URDF, support::MK2_URDF] {
        if let Some(path) = support::reference_file(relative) {
            let text = std::fs::read_to_string(&path).unwrap();
            out.push(Seed { name: relative.to_string(), text, tip: Some("bravo_jaws_base_link".into()) });
        }
    }
    out
}

/// Values spliced in place of a number.
const NUMBERS: [&str; 30] = [
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "1e308",
    "-1e308",
    "1e309",
    "-0",
    "0",
    "-0.0",
    "4.9e-324",
    "1e-320",
    "1e999999",
    "123456789012345678901234567890",
    "1e9",
    "1.0000001e9",
    "-1e9",
    "0x10",
    "1_0",
    "",
    " ",
    "+5",
    ".5",
    "5.",
    "--1",
    "1e+",
    "1,5",
    "∞",
];

/// Fragments inserted at tag boundaries.
const FRAGMENTS: [&str; 22] = [
    "<!-- a -- b -->",
    "<!---->",
    "<![CDATA[x]]>",
    "<!DOCTYPE robot>",
    "<?pi x?>",
    "<?xml version='1.0'?>",
    "&amp;",
    "&bogus;",
    "&#0;",
    "&#x110000;",
    "</robot>",
    "<robot name='again'>",
    "<link name='extra'/>",
    "<link/>",
    "<joint name='extra_j' type='fixed'><parent link='extra'/><child link='extra'/></joint>",
    "<xacro:macro xmlns:xacro='http://ros.org/wiki/xacro' name='m'/>",
    "<p:link xmlns:p='u' name='ns'/>",
    "<gazebo><plugin/></gazebo>",
    "<link name='a\"b'/>",
    "<a b>c='1'/>",
    "<name>shadow</name>",
    "<origin xyz='1 2 3'/>",
];

const TYPES: [&str; 10] = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical", "Revolute", "", "revolute "];

const INTERESTING_BYTES: &[u8] = b"<>/\"'=&-!?[] \n\t;:#x0123456789.eE+";

fn below(rng: &mut Rng, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        (rng.next_u64() % n as u64) as usize
    }
}

fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[below(rng, items.len())]
}

/// Byte offsets of every `<` that opens an element (not `</`, `<!`, `<?`).
fn element_starts(s: &[u8]) -> Vec<usize> {
    (0..s.len()).filter(|&i| s[i] == b'<' && s.get(i + 1).is_some_and(|c| c.is_ascii_alphabetic())).collect()
}

/// The byte range of the element that starts at `start` (a naive scan: good enough to cut and
/// copy whole elements of well-formed seeds).
fn element_extent(s: &[u8], start: usize) -> usize {
    let mut depth = 0i64;
    let mut i = start;
    while i < s.len() {
        if s[i] == b'<' {
            let close = s.get(i + 1) == Some(&b'/');
            let end = match s[i..].iter().position(|&c| c == b'>') {
                Some(e) => i + e,
                None => return s.len(),
            };
            let self_closing = s[end - 1] == b'/';
            if close {
                depth -= 1;
            } else if !self_closing && s.get(i + 1).is_some_and(|c| c.is_ascii_alphabetic()) {
                depth += 1;
            }
            i = end + 1;
            if depth <= 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    s.len()
}

/// Ranges of attribute values `attr="..."` (or single-quoted), inside the quotes.
fn attribute_values(s: &[u8], attr: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + attr.len() + 2 < s.len() {
        if &s[i..i + attr.len()] == attr
            && s[i + attr.len()] == b'='
            && matches!(s[i + attr.len() + 1], b'"' | b'\'')
            && (i == 0 || s[i - 1].is_ascii_whitespace())
        {
            let q = s[i + attr.len() + 1];
            let from = i + attr.len() + 2;
            if let Some(len) = s[from..].iter().position(|&c| c == q) {
                out.push((from, from + len));
                i = from + len;
                continue;
            }
        }
        i += 1;
    }
    out
}

/// The names given to `link` attributes (parent and child ends of joints) and link elements.
fn link_names(s: &[u8]) -> Vec<String> {
    attribute_values(s, b"link")
        .into_iter()
        .chain(attribute_values(s, b"name"))
        .map(|(a, b)| String::from_utf8_lossy(&s[a..b]).into_owned())
        .collect()
}

fn splice(s: &mut Vec<u8>, range: (usize, usize), with: &[u8]) {
    s.splice(range.0..range.1, with.iter().copied());
}

/// Applies one random mutation; returns its name (for the failure report).
fn mutate(rng: &mut Rng, s: &mut Vec<u8>) -> &'static str {
    let len = s.len();
    // Weights: byte-level mutations (0..=3) a fifth, truncation rare, the structural rest (which
    // keep more mutants readable, so that they reach the later checks) most of the time.
    const KINDS: [usize; 18] = [5, 5, 5, 5, 6, 6, 6, 8, 12, 12, 6, 5, 6, 5, 6, 4, 1, 6];
    let mut roll = below(rng, KINDS.iter().sum());
    let mut kind = 0;
    while roll >= KINDS[kind] {
        roll -= KINDS[kind];
        kind += 1;
    }
    match kind {
        0 => {
            if len > 0 {
                let i = below(rng, len);
                s[i] ^= 1 << below(rng, 8);
            }
            "flip a bit"
        }
        1 => {
            let i = below(rng, len + 1);
            let b = if rng.next_f64() < 0.5 { *pick(rng, INTERESTING_BYTES) } else { rng.next_u64() as u8 };
            s.insert(i, b);
            "insert a byte"
        }
        2 => {
            let i = below(rng, len + 1);
            let n = (1 + below(rng, 16)).min(len - i);
            s.drain(i..i + n);
            "delete bytes"
        }
        3 => {
            let i = below(rng, len + 1);
            let n = (1 + below(rng, 64)).min(len - i);
            let copy = s[i..i + n].to_vec();
            let at = below(rng, len + 1);
            splice(s, (at, at), &copy);
            "duplicate bytes"
        }
        4 | 5 => {
            let starts: Vec<usize> = element_starts(s).into_iter().filter(|&i| !s[i..].starts_with(b"<robot")).collect();
            if starts.is_empty() {
                return "no element to copy or cut";
            }
            let start = *pick(rng, &starts);
            let end = element_extent(s, start);
            if below(rng, 2) == 0 {
                let copy = s[start..end].to_vec();
                splice(s, (end, end), &copy);
                "duplicate an element"
            } else {
                s.drain(start..end);
                "delete an element"
            }
        }
        6 => {
            // Swap the parent and child of one joint.
            let parents = attribute_values(s, b"link");
            if parents.len() < 2 {
                return "no joint to swap";
            }
            let k = below(rng, parents.len() - 1);
            let (a, b) = (parents[k], parents[k + 1]);
            let (va, vb) = (s[a.0..a.1].to_vec(), s[b.0..b.1].to_vec());
            splice(s, b, &va);
            splice(s, a, &vb);
            "swap parent and child"
        }
        7 => {
            // Point a joint end at another link (cycles, self-loops, two parents, unknown links).
            let ends = attribute_values(s, b"link");
            let names = link_names(s);
            if ends.is_empty() || names.is_empty() {
                return "no joint end to redirect";
            }
            let at = *pick(rng, &ends);
            let name = pick(rng, &names).clone();
            splice(s, at, name.as_bytes());
            "redirect a joint end"
        }
        8 | 9 => {
            // Splice a hostile number into a numeric attribute.
            let mut values = Vec::new();
            for attr in
                [&b"xyz"[..], b"rpy", b"value", b"lower", b"upper", b"effort", b"velocity", b"ixx", b"iyy", b"izz", b"ixy", b"quat_xyzw"]
            {
                values.extend(attribute_values(s, attr));
            }
            if values.is_empty() {
                return "no number to splice";
            }
            let (a, b) = *pick(rng, &values);
            // Replace the whole value or one whitespace-separated token of it.
            let tokens: Vec<(usize, usize)> = {
                let mut t = Vec::new();
                let mut i = a;
                while i < b {
                    while i < b && s[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    let from = i;
                    while i < b && !s[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    if from < i {
                        t.push((from, i));
                    }
                }
                t
            };
            let range = if tokens.is_empty() || below(rng, 4) == 0 { (a, b) } else { *pick(rng, &tokens) };
            splice(s, range, pick(rng, &NUMBERS).as_bytes());
            "splice a number"
        }
        10 => {
            let starts = element_starts(s);
            let at = if starts.is_empty() { 0 } else { *pick(rng, &starts) };
            let depth = *pick(rng, &[2, 10, 40, 55, 59, 60, 61, 62, 63, 64, 65, 100, 1000, 20_000]);
            let mut nest = "<deep>".repeat(depth).into_bytes();
            nest.extend("</deep>".repeat(depth).into_bytes());
            splice(s, (at, at), &nest);
            "nest deeply"
        }
        11 => {
            let names = attribute_values(s, b"name");
            if names.is_empty() {
                return "no name to lengthen";
            }
            let at = *pick(rng, &names);
            let n = *pick(rng, &[0, 1, 1023, 1024, 1025, 100_000]);
            let c = *pick(rng, b"x -");
            splice(s, at, &vec![c; n]);
            "long or empty name"
        }
        12 => {
            // Close a cycle (or a self-loop) through a new joint.
            let names = link_names(s);
            let Some(end) = s.windows(8).rposition(|w| w == b"</robot>") else { return "no </robot>" };
            if names.is_empty() {
                return "no link for a cycle";
            }
            let (p, c) = (pick(rng, &names).clone(), pick(rng, &names).clone());
            let kind = pick(rng, &TYPES);
            let joint = format!(
                "<joint name='cycle{}' type='{kind}'><parent link='{p}'/><child link='{c}'/><limit effort='1' velocity='1'/></joint>",
                below(rng, 3)
            );
            splice(s, (end, end), joint.as_bytes());
            "add a joint (cycle)"
        }
        13 => {
            // Give an element another element's name (duplicate link or joint names).
            let names = attribute_values(s, b"name");
            if names.len() < 2 {
                return "no names to duplicate";
            }
            let (a, b) = (*pick(rng, &names), *pick(rng, &names));
            let v = s[b.0..b.1].to_vec();
            splice(s, a, &v);
            "duplicate a name"
        }
        14 => {
            let starts = element_starts(s);
            let at = if starts.is_empty() { 0 } else { *pick(rng, &starts) };
            let f = pick(rng, &FRAGMENTS);
            splice(s, (at, at), f.as_bytes());
            "insert a fragment"
        }
        15 => {
            let types = attribute_values(s, b"type");
            if types.is_empty() {
                return "no type to change";
            }
            let at = *pick(rng, &types);
            splice(s, at, pick(rng, &TYPES).as_bytes());
            "change a joint type"
        }
        16 => {
            let at = below(rng, len + 1);
            s.truncate(at);
            "truncate"
        }
        _ => {
            // Attributes RustyXML and other parsers read differently, namespaces, versions.
            let starts = element_starts(s);
            if starts.is_empty() {
                return "no element for an attribute";
            }
            let at = *pick(rng, &starts);
            let name_end = s[at..].iter().position(|c| c.is_ascii_whitespace() || *c == b'>' || *c == b'/').map_or(s.len(), |e| at + e);
            let attr = *pick(
                rng,
                &[
                    " xmlns:xmlns='v'",
                    " xmlns='urn:x'",
                    " xmlns:p='u' p:name='shadow'",
                    " version='1.2'",
                    " version='1.1'",
                    " version='banana'",
                    " version='7.0'",
                    " name='dup' name='dup'",
                    " name=unquoted",
                    " quat_xyzw='0 0 0 0'",
                    " quat_xyzw='0 0 0 1'",
                    " rpy='0 0 0' quat_xyzw='0 0 0 1'",
                ],
            );
            splice(s, (name_end, name_end), attr.as_bytes());
            "insert an attribute"
        }
    }
}

/// The sanity check of a model the reader accepted: 1..=MAX_DOF joints and finite kinematics at the
/// middle of the limits and at a few random configurations.
fn check_model(import: &UrdfImport, rng: &mut Rng) -> Result<(), String> {
    let model = &import.model;
    if model.dof() == 0 || model.dof() > bravo7::model::MAX_DOF {
        return Err(format!("model with {} joints", model.dof()));
    }
    let mut data = Data::new(model);
    let mut q = model.mid_range();
    for k in 0..4 {
        if k > 0 {
            model.random_configuration(rng, &mut q);
        }
        if !q.iter().all(|v| v.is_finite()) {
            return Err(format!("non-finite configuration {q:?}"));
        }
        let tool = forward_kinematics(model, &mut data, &q).map_err(|e| format!("FK failed at {q:?}: {e}"))?;
        if !tool.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(format!("non-finite FK at {q:?}: {tool}"));
        }
    }
    Ok(())
}

/// Fuzzes mutants `part, part + FUZZ_THREADS, ...` of the `MUTANTS`; panics listing every mutant
/// whose import panicked or returned an insane model.
fn fuzz(part: usize) {
    let seeds = seeds();
    for s in &seeds {
        let import = import_urdf_str(&s.text, None, s.tip.as_deref()).unwrap_or_else(|e| panic!("seed {} does not import: {e}", s.name));
        check_model(&import, &mut Rng::new(0)).unwrap_or_else(|e| panic!("seed {}: {e}", s.name));
    }
    let started = Instant::now();
    let mut failures = Vec::new();
    let (mut accepted, mut refused) = (0usize, 0usize);
    let mut index = part;
    while index < MUTANTS {
        let seed = &seeds[index % seeds.len()];
        // One generator per mutant: any mutant can be replayed from its index alone.
        let mut rng = Rng::new(0x5eed_0000 + index as u64);
        let mut bytes = seed.text.clone().into_bytes();
        let rounds = *pick(&mut rng, &[1, 1, 1, 1, 1, 1, 2, 2, 2, 3]);
        let applied: Vec<&str> = (0..rounds).map(|_| mutate(&mut rng, &mut bytes)).collect();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let names = link_names(text.as_bytes());
        let (base, tip) = match below(&mut rng, 10) {
            0 => (None, None),
            1 if !names.is_empty() => (Some(pick(&mut rng, &names).clone()), Some(pick(&mut rng, &names).clone())),
            _ => (None, seed.tip.clone()),
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| import_urdf_str(&text, base.as_deref(), tip.as_deref())));
        let report =
            |what: String| format!("mutant {index} of seed '{}' ({}; base {base:?}, tip {tip:?}): {what}", seed.name, applied.join(", "));
        match outcome {
            Err(_) => failures.push(report("the import panicked".into())),
            Ok(Ok(import)) => {
                accepted += 1;
                if let Err(e) = check_model(&import, &mut rng) {
                    failures.push(report(e));
                }
            }
            Ok(Err(Error::Urdf(message))) => {
                refused += 1;
                if message.is_empty() {
                    failures.push(report("empty error message".into()));
                }
            }
            Ok(Err(other)) => failures.push(report(format!("not a URDF error: {other:?}"))),
        }
        index += FUZZ_THREADS;
    }
    eprintln!(
        "urdf fuzz part {part}: {} mutants ({accepted} accepted, {refused} refused) of {} seeds in {:.1} s",
        accepted + refused + failures.len(),
        seeds.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{} of the mutants failed:\n{}", failures.len(), failures.join("\n"));
    // The mutations must leave a good share of the mutants readable, or the fuzzer only tests the
    // first checks.
    assert!(accepted * 10 > accepted + refused, "only {accepted} of {} mutants were accepted", accepted + refused);
}

#[test]
fn fuzz_part_0() {
    fuzz(0);
}

#[test]
fn fuzz_part_1() {
    fuzz(1);
}

// ---------------------------------------------------------------------------------------------------
// Targeted attacks

fn urdf_error(xml: &str, base: Option<&str>, tip: Option<&str>) -> String {
    match import_urdf_str(xml, base, tip) {
        Err(Error::Urdf(m)) => m,
        other => panic!("expected a URDF error, got {:?}", other.map(|i| i.model.dof())),
    }
}

/// A serial chain of `n` revolute joints `j1..jn` between links `l0..ln`.
fn chain(n: usize, extra: &str) -> String {
    let mut s = String::from("<robot name='chain'><link name='l0'/>");
    for i in 1..=n {
        s += &format!(
            "<link name='l{i}'/><joint name='j{i}' type='revolute'><parent link='l{}'/><child link='l{i}'/><origin xyz='0 0 0.1'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>",
            i - 1
        );
    }
    s + extra + "</robot>"
}

#[test]
fn deep_nesting_is_refused_before_any_parser_recurses() {
    let nest = |depth: usize| {
        // robot > gazebo > deep... : `depth` levels in all.
        let inner = depth - 2;
        format!("<gazebo>{}{}</gazebo>", "<deep>".repeat(inner), "</deep>".repeat(inner))
    };
    // 20 000 levels overflowed the parser's stack (SIGSEGV) before the limit.
    let e = urdf_error(&chain(2, &nest(20_000)), None, None);
    assert!(e.contains("elements nested more than 64 deep (MAX_DEPTH) at line 1"), "{e}");
    let e = urdf_error(&chain(2, &nest(65)), None, None);
    assert!(e.contains("nested more than 64 deep"), "{e}");
    // Exactly the limit is read (and the unknown element ignored, as URDF readers do).
    assert_eq!(import_urdf_str(&chain(2, &nest(64)), None, None).unwrap().model.dof(), 2);
    // Self-closing elements do not nest; comments, CDATA and attribute values that look like tags
    // do not either.
    let flat = format!(
        "<gazebo>{}</gazebo><!-- {} --><material name='m'><color rgba='0 0 0 1' x='{}'/></material>",
        "<e/>".repeat(10_000),
        "<a>".repeat(100),
        "&lt;a&gt;".repeat(100)
    );
    assert_eq!(import_urdf_str(&chain(2, &flat), None, None).unwrap().model.dof(), 2);
    // An attribute value holding `/>` does not close its element (as a naive scan would think).
    let sneaky = format!("<gazebo>{}{}</gazebo>", "<deep x='/>'>".repeat(100), "</deep>".repeat(100));
    assert!(urdf_error(&chain(2, &sneaky), None, None).contains("nested more than 64 deep"));
}

#[test]
fn cycles_and_self_loops_are_refused_by_name() {
    // A cycle through the base: a -> b -> c -> a.
    let cycle = "<robot name='x'><link name='a'/><link name='b'/><link name='c'/>\
        <joint name='ab' type='fixed'><parent link='a'/><child link='b'/></joint>\
        <joint name='bc' type='fixed'><parent link='b'/><child link='c'/></joint>\
        <joint name='ca' type='fixed'><parent link='c'/><child link='a'/></joint></robot>";
    for (base, tip) in [(Some("a"), Some("c")), (None, None), (Some("b"), None)] {
        let e = urdf_error(cycle, base, tip);
        assert!(e.contains("the joints form a cycle") && e.contains("URDF describes a tree"), "{e}");
        for name in ["a", "b", "c", "ab", "bc", "ca"] {
            assert!(e.contains(name), "{e}");
        }
    }
    // A cycle beside a proper chain: the root has a tree, b <-> c loop off on their own.
    let beside = chain(2, "<link name='b'/><link name='c'/><joint name='bc' type='fixed'><parent link='b'/><child link='c'/></joint><joint name='cb' type='fixed'><parent link='c'/><child link='b'/></joint>");
    let e = urdf_error(&beside, None, None);
    assert!(e.contains("the joints form a cycle") && e.contains("bc") && e.contains("cb"), "{e}");
    // A self-loop.
    let self_loop =
        chain(1, "<joint name='loop' type='revolute'><parent link='l1'/><child link='l1'/><limit effort='1' velocity='1'/></joint>");
    let e = urdf_error(&self_loop, Some("l0"), Some("l1"));
    assert_eq!(e, "joint 'loop' has link 'l1' as both parent and child");
    // Two parents.
    let two_parents = chain(2, "<joint name='again' type='fixed'><parent link='l0'/><child link='l2'/></joint>");
    let e = urdf_error(&two_parents, None, None);
    assert_eq!(e, "link 'l2' is the child of more than one joint ('j2' and 'again'); a link has at most one parent joint");
}

#[test]
fn huge_chains_are_refused_before_anything_is_sized_for_them() {
    let started = Instant::now();
    let e = urdf_error(&chain(20_000, ""), None, None);
    assert_eq!(e, "the file has 20001 links and 20000 joints; at most 10000 links (MAX_LINKS) and 10000 joints (MAX_JOINTS) are read");
    // Within the file limits but past MAX_DOF on the chain: refused before the model is built.
    let e = urdf_error(&chain(65, ""), None, None);
    assert_eq!(e, "the chain from 'l0' to 'l65' has 65 moving joints; a model has at most 64 (MAX_DOF)");
    assert_eq!(import_urdf_str(&chain(64, ""), None, None).unwrap().model.dof(), 64);
    // 9 999 fixed joints and one moving one: a legal file, read in linear time.
    let mut long = chain(1, "");
    let mut extra = String::new();
    for i in 2..=9_999 {
        extra += &format!(
            "<link name='l{i}'/><joint name='j{i}' type='fixed'><parent link='l{}'/><child link='l{i}'/><origin xyz='0 0 0.001'/></joint>",
            i - 1
        );
    }
    long = long.replace("</robot>", &(extra + "</robot>"));
    let import = import_urdf_str(&long, None, None).unwrap();
    assert_eq!(import.model.dof(), 1);
    let elapsed = started.elapsed().as_secs_f64();
    assert!(elapsed < 20.0, "took {elapsed} s");
}

#[test]
fn duplicate_and_empty_names_are_refused_by_name() {
    let e = urdf_error(&chain(2, "<link name='l1'/>"), None, None);
    assert_eq!(e, "link name 'l1' is used by two links (<link> #2 and #4 among the links)");
    let e = urdf_error(&chain(2, "<link name='x'/><joint name='j1' type='fixed'><parent link='l2'/><child link='x'/></joint>"), None, None);
    assert_eq!(e, "joint name 'j1' is used by two joints (<joint> #1 and #3 among the joints)");
    let e = urdf_error(&chain(1, "<link name=' '/>"), None, None);
    assert_eq!(e, "<link> #3 has an empty name");
    let e = urdf_error(&chain(1, "").replace("<robot name='chain'>", "<robot name=''>"), None, None);
    assert_eq!(e, "<robot> has an empty name");
    let e = urdf_error(&chain(1, "").replace("name='j1' ", ""), None, None);
    assert_eq!(e, "<joint> #1 has no name attribute");
    let long = "n".repeat(1025);
    let e = urdf_error(&chain(1, &format!("<link name='{long}'/>")), None, None);
    assert!(e.starts_with("<link> #3: name 'nnnn") && e.ends_with("is 1025 bytes long; at most 1024 (MAX_NAME_BYTES) are read"), "{e}");
}

#[test]
fn oversized_documents_and_files_are_refused_unread() {
    let big = format!("<robot name='x'><link name='a'/><!--{}--></robot>", " ".repeat(16 << 20));
    assert_eq!(big.len(), 16 * 1024 * 1024 + 47);
    let e = urdf_error(&big, None, None);
    assert_eq!(e, "document too large: 16777263 bytes, at most 16777216 bytes (MAX_DOCUMENT_BYTES) are read");
    let many = format!("<robot name='x'><link name='a'/><gazebo>{}</gazebo></robot>", "<e/>".repeat(300_000));
    let e = urdf_error(&many, None, None);
    assert!(e.starts_with("more than 250000 XML elements (MAX_ELEMENTS)"), "{e}");
    let dir = std::env::temp_dir().join(format!("bravo7-urdf-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.urdf");
    std::fs::write(&path, &big).unwrap();
    let e = bravo7::model::urdf::import_urdf_file(&path, None, None).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(e.contains("big.urdf is 16777263 bytes, at most 16777216 bytes (MAX_DOCUMENT_BYTES) are read"), "{e}");
}
