//! Generates the typed validation of every declared parameter (`src/params/table.rs`): one
//! check per field, so that a declared parameter whose field is missing or renamed fails to
//! compile.
use std::{env, fs, path::Path};

#[path = "src/params/table.rs"]
#[allow(dead_code)]
mod table;

use table::{Declaration, Kind, FLUID_PARAMETERS, SPAWNER_PARAMETERS};

/// The body of a `validated_against` over `table`'s fields of `value` (`table_name` is the
/// table's name in the crate).
fn checks(table: &[Declaration], table_name: &str) -> String {
    let mut code = String::new();
    for (i, d) in table.iter().enumerate() {
        let (f, decl) = (d.name, format!("&{table_name}[{i}]"));
        code.push_str(&match d.kind {
            Kind::Number => format!("check_number(&mut v.{f}, fallback.{f}, {decl}, S::DIM, &mut issues);\n"),
            Kind::Count => format!("check_count(&mut v.{f}, {decl}, S::DIM, &mut issues);\n"),
            Kind::Vector => format!("check_vector::<S>(&mut v.{f}, fallback.{f}, {decl}, &mut issues);\n"),
            // Any value is valid; the field is named so that it exists.
            Kind::Flag | Kind::Choice | Kind::Integer | Kind::Other => format!("let _ = v.{f};\n"),
        });
    }
    code
}

fn main() {
    let manifest = env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rerun-if-changed={manifest}/src/params/table.rs");
    let code = format!(
        "impl<S: Space> FluidParams<S> {{
    /// These parameters with every declared one in its range (non-finite values take
    /// `fallback`'s), and what was changed.
    pub fn validated_against(&self, fallback: &Self) -> (Self, Vec<Issue>) {{
        let (mut v, mut issues) = (*self, Vec::new());
        {}        (v, issues)
    }}
}}

impl<S: Space> SpawnerParams<S> {{
    /// These settings with every declared one in its range (non-finite values take
    /// `fallback`'s), and what was changed.
    pub fn validated_against(&self, fallback: &Self) -> (Self, Vec<Issue>) {{
        let (mut v, mut issues) = (*self, Vec::new());
        {}        (v, issues)
    }}
}}
",
        checks(FLUID_PARAMETERS, "FLUID_PARAMETERS"),
        checks(SPAWNER_PARAMETERS, "SPAWNER_PARAMETERS"),
    );
    fs::write(Path::new(&env::var("OUT_DIR").unwrap()).join("validation.rs"), code).unwrap();
}
