//! The catalogue's own invariants.

use super::*;

fn names(defs: Vec<ParamDef>) -> Vec<String> {
    defs.into_iter().map(|d| d.name).collect()
}

fn key_names(keys: &[Key]) -> Vec<String> {
    keys.iter().map(|k| k.name().into_owned()).collect()
}

#[test]
fn every_catalogue_entry_has_a_typed_key_and_back() {
    assert_eq!(key_names(Key::ALL), names(catalogue()));
    for k in [1, 2, 11] {
        assert_eq!(key_names(&robot_gains_keys(k)), names(robot_gains_defs(k)));
        assert_eq!(key_names(&robot_plant_keys(k)), names(robot_plant_defs(k)));
        assert_eq!(key_names(&disturbance_keys(k)), names(disturbance_defs(k)));
    }
}

#[test]
fn no_two_keys_share_a_name() {
    let mut all = key_names(Key::ALL);
    all.extend(key_names(&robot_gains_keys(1)));
    all.extend(key_names(&robot_plant_keys(1)));
    all.extend(key_names(&disturbance_keys(1)));
    let n = all.len();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), n);
}

#[test]
fn table_fields_are_the_tables_keys() {
    let after_dot = |keys: Vec<Key>| -> Vec<String> {
        key_names(&keys)
            .into_iter()
            .map(|n| n.split_once('.').unwrap().1.to_string())
            .collect()
    };
    assert_eq!(
        table_fields("disturbance").unwrap(),
        after_dot(disturbance_keys(1))
    );
    assert_eq!(
        table_fields("robot_gains").unwrap(),
        after_dot(robot_gains_keys(1))
    );
    assert_eq!(table_fields("robot"), None);
}

#[test]
fn lookup_finds_fixed_and_table_keys() {
    assert_eq!(
        lookup("control.kp").unwrap().kind,
        Kind::Real(Bound::NonNeg)
    );
    assert_eq!(lookup("robot_gains12.kd").unwrap().name, "robot_gains12.kd");
    assert_eq!(
        lookup("disturbance3.robot").unwrap().kind,
        Kind::Int(1, 1024)
    );
    for missing in [
        "control.kq",
        "robot_gains.kp",
        "robot_gainsx.kp",
        "nosuch2.kp",
        "row",
    ] {
        assert!(lookup(missing).is_none(), "{missing}");
    }
}
