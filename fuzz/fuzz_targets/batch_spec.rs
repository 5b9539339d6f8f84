//! The batch spec (`populace batch --spec FILE`) and the `--param NAME=START..END:STEP` axes on
//! arbitrary text: never a panic, never a batch larger than the cap, and a spec that passes
//! its check makes exactly the members it counted.
#![no_main]

use libfuzzer_sys::fuzz_target;
use populace::batch::{Range, Spec};

/// The cap the target checks against (the CLI's default is 100,000; smaller keeps runs fast).
const MAX: usize = 5_000;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = Range::parse(text);
    let Ok(spec) = Spec::from_json(text) else {
        return;
    };
    match spec.check(MAX) {
        Ok(n) => {
            assert!((1..=MAX).contains(&n), "{n} members passed the check");
            let members = spec.members(MAX).expect("a checked spec has its members");
            assert_eq!(members.len(), n, "the check counted {n}");
        }
        Err(_) => assert!(spec.members(MAX).is_err(), "members of a refused spec"),
    }
});
