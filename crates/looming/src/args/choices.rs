//! Lists of choices in `--help`, generated from the code that accepts
//! them, so that the help can never omit one: the built-in scenarios
//! (`looming_sim::scenario::BUILTIN_NAMES`) and the built-in ground
//! textures (`looming_sim::camera::TextureKind::ALL`).

use clap::builder::PossibleValuesParser;
use looming_sim::camera::TextureKind;
use looming_sim::scenario::BUILTIN_NAMES;

/// The built-in textures' names, comma-separated.
pub fn texture_names() -> String {
    TextureKind::ALL.map(TextureKind::name).join(", ")
}

/// A parser that accepts exactly the built-in textures (and lists them in
/// `--help` and in its error).
pub fn texture_parser() -> PossibleValuesParser {
    PossibleValuesParser::new(TextureKind::ALL.map(TextureKind::name))
}

/// Help of `simulate`'s SCENARIO argument.
pub fn scenario_help() -> String {
    format!(
        "A built-in scenario ({}) or a scenario TOML file (examples/my-landing.toml to copy)",
        BUILTIN_NAMES.join(", ")
    )
}

/// Help of `render`'s --texture.
pub fn render_texture_help() -> String {
    format!(
        "Ground texture: a built-in ({}) or an image file (PNG/JPEG; write ./fine for a file named like a built-in)",
        texture_names()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_choice_is_listed() {
        for kind in TextureKind::ALL {
            assert!(texture_names().contains(kind.name()));
            assert!(render_texture_help().contains(kind.name()));
        }
        for name in BUILTIN_NAMES {
            assert!(scenario_help().contains(name));
        }
    }
}
