//! The generated prelude, read back by naga from the whole source the pipelines compile:
//! every struct's layout, the bindings, the codes and a law's case in each kernel.

use super::*;
use crate::engine::gpu::pipelines::source;
use crate::engine::gpu::variant::CAPACITIES;
use naga::{AddressSpace, StorageAccess, TypeInner};

fn module(capacity: u32) -> naga::Module {
    let src = source(capacity, true);
    naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)))
}

/// naga's layout of every shared struct equals Rust's: size, each field's name and offset,
/// and an alignment that divides the size (an array of it has Rust's stride).
#[test]
fn wgsl_layout_matches_rust() {
    let m = module(4);
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).expect("layout");
    for s in structs() {
        let (h, ty) = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(s.name))
            .unwrap_or_else(|| panic!("struct {} missing from the WGSL", s.name));
        let TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{} is not a struct", s.name);
        };
        assert_eq!(*span as usize, s.size, "size of {}", s.name);
        let align = layouter[h].alignment.round_up(1) as usize;
        assert_eq!(
            s.size % align,
            0,
            "{} (align {align}) has a stride other than Rust's",
            s.name
        );
        let names: Vec<_> = members.iter().map(|x| x.name.clone().unwrap()).collect();
        let rust: Vec<_> = s.members.iter().map(|x| x.name.to_string()).collect();
        assert_eq!(names, rust, "fields of {}", s.name);
        for (w, r) in members.iter().zip(&s.members) {
            assert_eq!(
                w.offset as usize, r.offset,
                "offset of {}.{}",
                s.name, r.name
            );
            assert_eq!(
                layouter[w.ty].size as usize, r.size,
                "size of {}.{}",
                s.name, r.name
            );
        }
    }
}

/// Every binding the WGSL declares is the table's, at its index, with its access.
#[test]
fn wgsl_bindings_match_the_table() {
    let m = module(16);
    let mut seen = 0;
    for (_, g) in m.global_variables.iter() {
        let Some(rb) = &g.binding else { continue };
        seen += 1;
        let b = &BINDINGS[rb.binding as usize];
        assert_eq!(rb.group, 0);
        assert_eq!(g.name.as_deref(), Some(b.name));
        let ok = match (&g.space, b.access) {
            (AddressSpace::Uniform, Access::Uniform) => true,
            (AddressSpace::Storage { access }, Access::Read) => *access == StorageAccess::LOAD,
            (AddressSpace::Storage { access }, Access::ReadWrite) => {
                access.contains(StorageAccess::LOAD | StorageAccess::STORE)
            }
            _ => false,
        };
        assert!(
            ok,
            "binding {} ({}) has access {:?}",
            rb.binding, b.name, g.space
        );
    }
    assert_eq!(seen, BINDINGS.len());
}

/// Each variant's source parses, with its capacity in MAX_ROBOTS.
#[test]
fn every_variant_parses_with_its_capacity() {
    for cap in CAPACITIES {
        let m = module(cap);
        let c = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some("MAX_ROBOTS"))
            .expect("MAX_ROBOTS");
        let naga::Expression::Literal(naga::Literal::U32(v)) = m.global_expressions[c.1.init]
        else {
            panic!("MAX_ROBOTS is not a literal");
        };
        assert_eq!(v, cap);
    }
}

/// The copy for readers is the prelude of the largest variant. `SYNCSWEEP_BLESS=1` rewrites it.
#[test]
fn shaders_prelude_copy_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/prelude.wgsl");
    let want = prelude(*CAPACITIES.last().unwrap());
    if std::env::var_os("SYNCSWEEP_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "shaders/prelude.wgsl is out of date with the Rust definitions: run \
         `SYNCSWEEP_BLESS=1 cargo test --release --lib prelude` and commit it"
    );
}

/// Every law has its case in the kernels' switch on the law (a new law must be written in
/// WGSL, not fall to the default, which makes the row diverge).
#[test]
fn every_law_has_its_case_in_control_wgsl() {
    let control = include_str!("../../../../shaders/control.wgsl");
    for law in Law::ALL {
        let case = format!("case LAW_{}:", law.name().to_uppercase());
        assert!(
            control.contains(&case),
            "shaders/control.wgsl::error_acceleration has no `{case}`"
        );
    }
}
