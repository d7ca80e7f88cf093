//! A bounded fuzz pass inside `cargo test`: the fuzz targets' entry points
//! (`fuzz_entry.rs`, shared with `fuzz/`) on generated inputs and on mutations of
//! real ones, a few seconds in all. The long runs are `scripts/fuzz.sh SECONDS`.

#[path = "fuzz_entry.rs"]
mod entry;

use proptest::prelude::*;

const BMP1: &str = include_str!("../../../vehicles/bmp1.toml");
const RIG: &str = include_str!("../../../data/damper-rig/rig_3hz_30mm.csv");

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// `text` with a few bytes replaced, inserted or removed at generated places.
fn mutated(text: &'static str) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0..3u8), 1..6).prop_map(move |edits| {
        let mut b = text.as_bytes().to_vec();
        for (at, byte, op) in edits {
            let i = at.index(b.len().max(1)).min(b.len());
            match op {
                0 if i < b.len() => b[i] = byte,
                1 => b.insert(i, byte),
                _ if i < b.len() => {
                    b.remove(i);
                }
                _ => {}
            }
        }
        b
    })
}

/// Text made of the characters these formats are built of.
fn csv_like() -> impl Strategy<Value = Vec<u8>> {
    "(x|z|t|acc|force|displacement|time_ms|force_kN|[-0-9.eE]{1,6}|,|\n|\"| |nan|inf){0,60}"
        .prop_map(String::into_bytes)
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn vehicle_files_and_overrides(toml in mutated(BMP1), set in "[a-z_.]{0,24}=[-0-9.e\\[\\],a-z]{0,12}") {
        let mut data = toml;
        data.push(0);
        data.extend_from_slice(set.as_bytes());
        entry::vehicle_toml(&data);
    }

    #[test]
    fn road_specs(length in any::<u8>(),
                  spec in "(flat|sine|random|iso8608|step|ramp|bump|file)(:((amplitude|wavelength|rho|sigma|seed|dx|class|height|at|length)=[-A-H0-9.e]{0,8},?){0,4})?") {
        let mut data = vec![length];
        data.extend_from_slice(spec.as_bytes());
        entry::road_spec(&data);
    }

    #[test]
    fn road_files(data in csv_like()) {
        let mut d = b"x,z\n".to_vec();
        d.extend(data);
        entry::road_file(&d);
    }

    #[test]
    fn comfort_records(data in csv_like()) {
        let mut d = b"t,acc\n0,0\n0.01,1\n".to_vec();
        d.extend(data);
        entry::comfort_record(&d);
    }


    #[test]
    fn set_values(data in proptest::collection::vec(any::<u8>(), 0..40)) {
        entry::set_values(&data);
    }

    #[test]
    fn rig_records_from_scratch(data in csv_like()) {
        entry::rig_record(&data);
    }
}

proptest! {
    // A whole rig record takes milliseconds to analyse: fewer cases.
    #![proptest_config(config(40))]

    #[test]
    fn rig_records(data in mutated(RIG)) {
        entry::rig_record(&data);
    }
}
