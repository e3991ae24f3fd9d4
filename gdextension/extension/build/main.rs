//! Embeds every file under `shaders/` into the library, so shaders behave the same in the editor,
//! in an exported game and in tests (no resource import, no `res://` path to get wrong), and
//! generates the user-facing classes from the parameter and class tables ([`classes`]).
use std::{env, fs, path::Path};

mod classes;

fn collect(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("readable dir entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(&path, root, out);
        } else if path.extension().is_some_and(|ext| ext == "glsl") {
            let name = path.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
            out.push((name, path.canonicalize().unwrap().to_string_lossy().into_owned()));
        }
    }
}

fn main() {
    // Read at run time: a build script compiled in another checkout keeps its env!() path.
    let manifest = env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&manifest).join("../../shaders");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut files = Vec::new();
    collect(&root, &root, &mut files);
    let mut code = String::from("/// Every shader source file, by its path relative to `shaders/`.\n");
    code.push_str("pub static SHADER_FILES: &[(&str, &str)] = &[\n");
    for (name, path) in &files {
        println!("cargo:rerun-if-changed={path}");
        code.push_str(&format!("    ({name:?}, include_str!({path:?})),\n"));
    }
    code.push_str("];\n");
    let out_dir = env::var("OUT_DIR").unwrap();
    fs::write(Path::new(&out_dir).join("shader_files.rs"), code).unwrap();
    for table in ["../core/src/params/table.rs", "src/nodes/class_table.rs"] {
        println!("cargo:rerun-if-changed={manifest}/{table}");
    }
    fs::write(Path::new(&out_dir).join("classes.rs"), classes::generate()).unwrap();
}
