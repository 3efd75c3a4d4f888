//! Fuzz target: arbitrary bytes never panic the PDDL parser, the error
//! renderer or the static checks, and whatever parses round-trips through the
//! printer.

#![no_main]

use libfuzzer_sys::fuzz_target;
use momagraph_pddl::{PddlFile, check_domain, parse_bytes, parse_file};

fuzz_target!(|data: &[u8]| {
    match parse_bytes(data) {
        Ok(file) => {
            let printed = file.to_string();
            let again = match parse_file(&printed) {
                Ok(f) => f,
                Err(e) => panic!("printed form does not parse: {e}\n{printed}"),
            };
            assert!(again == file, "round trip changed the AST:\n{printed}");
            if let PddlFile::Domain(d) = &file {
                for diag in check_domain(d) {
                    let _ = diag.render(&String::from_utf8_lossy(data), "fuzz.pddl");
                }
            }
        }
        Err(e) => {
            let _ = e.render(&String::from_utf8_lossy(data), "fuzz.pddl");
        }
    }
});
