//! Shader sources: the `shaders/` tree embedded at build time, `#include` expansion, and
//! compile errors mapped back to the file and line a person edits.

use std::collections::HashSet;
use std::fmt;

include!(concat!(env!("OUT_DIR"), "/shader_files.rs"));

/// Looks up an embedded shader file by its path relative to `shaders/`.
pub fn shader_file(name: &str) -> Option<&'static str> {
    SHADER_FILES.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// Where one line of an expanded source came from.
#[derive(Clone, Debug, PartialEq)]
struct Origin {
    file: String,
    line: u32,
}

/// A shader source with its includes inlined, ready for the GLSL compiler.
#[derive(Clone, Debug)]
pub struct ExpandedSource {
    /// The GLSL text handed to the compiler.
    pub text: String,
    /// The name of the top-level file, for messages.
    pub name: String,
    origins: Vec<Origin>,
}

/// A shader that could not be made, located in the file a person edits.
#[derive(Clone, Debug, PartialEq)]
pub struct ShaderError {
    /// Path of the file relative to `shaders/` (or the name given to a custom source).
    pub file: String,
    /// 1-based line in that file; 0 when the compiler gave none.
    pub line: u32,
    /// The compiler's message, without its own location prefix.
    pub message: String,
}

impl fmt::Display for ShaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)
    }
}

impl std::error::Error for ShaderError {}

impl ExpandedSource {
    /// Expands the embedded file `name`, inserting `defines` (`#define KEY VALUE`) after `#version`.
    pub fn embedded(name: &str, defines: &[(&str, String)]) -> Result<Self, ShaderError> {
        let text = shader_file(name).ok_or_else(|| ShaderError {
            file: name.to_owned(),
            line: 0,
            message: "no such shader file is embedded in the library".to_owned(),
        })?;
        Self::from_text(name, text, defines)
    }

    /// Expands a source given as text; its `#include`s resolve against the embedded files.
    pub fn from_text(name: &str, text: &str, defines: &[(&str, String)]) -> Result<Self, ShaderError> {
        let mut out = ExpandedSource {
            text: String::new(),
            name: name.to_owned(),
            origins: Vec::new(),
        };
        let mut included = HashSet::new();
        out.append(name, text, defines, &mut included)?;
        Ok(out)
    }

    fn push_line(&mut self, text: &str, file: &str, line: u32) {
        self.text.push_str(text);
        self.text.push('\n');
        self.origins.push(Origin {
            file: file.to_owned(),
            line,
        });
    }

    fn append(
        &mut self,
        file: &str,
        text: &str,
        defines: &[(&str, String)],
        included: &mut HashSet<String>,
    ) -> Result<(), ShaderError> {
        for (index, raw) in text.lines().enumerate() {
            let line = index as u32 + 1;
            let trimmed = raw.trim_start();
            if trimmed.starts_with("#extension GL_GOOGLE_include_directive") {
                // Only glslangValidator needs it; the inlined text has no includes left.
                continue;
            }
            if let Some(rest) = trimmed.strip_prefix("#include") {
                let target = parse_include(rest).ok_or_else(|| ShaderError {
                    file: file.to_owned(),
                    line,
                    message: format!("malformed #include: {}", raw.trim()),
                })?;
                let path = resolve(file, target);
                // Every file is included once, as with `#pragma once`.
                if !included.insert(path.clone()) {
                    continue;
                }
                let body = shader_file(&path).ok_or_else(|| ShaderError {
                    file: file.to_owned(),
                    line,
                    message: format!("included file '{path}' is not embedded in the library"),
                })?;
                self.append(&path, body, &[], included)?;
                continue;
            }
            self.push_line(raw, file, line);
            if trimmed.starts_with("#version") {
                for (key, value) in defines {
                    self.push_line(&format!("#define {key} {value}"), file, line);
                }
            }
        }
        Ok(())
    }

    /// Maps the compiler's error text to the first error's file and line.
    pub fn locate_error(&self, compiler_output: &str) -> ShaderError {
        for text_line in compiler_output.lines() {
            let Some(rest) = text_line.split_once("ERROR:").map(|(_, r)| r.trim()) else {
                continue;
            };
            // glslang writes "ERROR: <string>:<line>: <message>".
            let mut parts = rest.splitn(3, ':');
            let (Some(_string), Some(line), Some(message)) = (parts.next(), parts.next(), parts.next()) else {
                continue;
            };
            let Ok(line) = line.trim().parse::<usize>() else {
                continue;
            };
            let origin = line
                .checked_sub(1)
                .and_then(|i| self.origins.get(i))
                .cloned()
                .unwrap_or(Origin {
                    file: self.name.clone(),
                    line: 0,
                });
            return ShaderError {
                file: origin.file,
                line: origin.line,
                message: message.trim().to_owned(),
            };
        }
        ShaderError {
            file: self.name.clone(),
            line: 0,
            message: compiler_output.trim().to_owned(),
        }
    }
}

fn parse_include(rest: &str) -> Option<&str> {
    let rest = rest.trim();
    rest.strip_prefix('"')?.strip_suffix('"')
}

/// Resolves an include path relative to the including file's folder.
fn resolve(from: &str, target: &str) -> String {
    let mut parts: Vec<&str> = from.split('/').collect();
    parts.pop();
    for piece in target.split('/') {
        match piece {
            "." | "" => {}
            ".." => {
                parts.pop();
            }
            other => parts.push(other),
        }
    }
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn includes_resolve_relative_and_once() {
        assert_eq!(resolve("fluid/10_predict.glsl", "../common.glsl"), "common.glsl");
        assert_eq!(
            resolve("smoke_test.glsl", "generated/layout.glsl"),
            "generated/layout.glsl"
        );
        let text = "#version 450\n#extension GL_GOOGLE_include_directive : require\n\
                    #include \"common.glsl\"\n#include \"common.glsl\"\nvoid main() {}\n";
        let src = ExpandedSource::from_text("probe.glsl", text, &[("FLAG", "1".into())]).unwrap();
        assert!(src.text.starts_with("#version 450\n#define FLAG 1\n"));
        assert_eq!(src.text.matches("float spiky2(").count(), 1, "common.glsl inlined once");
        assert!(!src.text.contains("#include"));
        assert!(!src.text.contains("GL_GOOGLE_include_directive"));
    }

    #[test]
    fn errors_map_to_the_included_file_and_line() {
        let text = "#version 450\n#include \"common.glsl\"\nvoid main() { undefined_call(); }\n";
        let src = ExpandedSource::from_text("probe.glsl", text, &[]).unwrap();
        let main_line = src.text.lines().position(|l| l.contains("undefined_call")).unwrap() + 1;
        let out = format!("ERROR: 0:{main_line}: 'undefined_call' : no matching overloaded function found\n");
        let err = src.locate_error(&out);
        assert_eq!((err.file.as_str(), err.line), ("probe.glsl", 3));
        assert!(err.message.contains("undefined_call"));

        let common_line = src.text.lines().position(|l| l.contains("float spiky2(")).unwrap() + 1;
        let err = src.locate_error(&format!("ERROR: 0:{common_line}: boom"));
        assert_eq!(err.file, "common.glsl");
        assert_eq!(
            shader_file("common.glsl")
                .unwrap()
                .lines()
                .nth(err.line as usize - 1)
                .map(|l| l.contains("float spiky2(")),
            Some(true)
        );
    }

    #[test]
    fn missing_files_are_reported() {
        let err = ExpandedSource::from_text("x.glsl", "#version 450\n#include \"nope.glsl\"\n", &[]).unwrap_err();
        assert_eq!((err.file.as_str(), err.line), ("x.glsl", 2));
        assert!(ExpandedSource::embedded("nope.glsl", &[]).is_err());
    }
}
