//! The presets shipped in the repository's `vehicles/` directory, embedded in the binary.

/// (name, TOML text) of every preset, in the order `roughtraj vehicle list` shows them.
pub const PRESETS: [(&str, &str); 4] = [
    ("rocky7", include_str!("../../../vehicles/rocky7.toml")),
    ("osr", include_str!("../../../vehicles/osr.toml")),
    (
        "curiosity",
        include_str!("../../../vehicles/curiosity.toml"),
    ),
    ("husky", include_str!("../../../vehicles/husky.toml")),
];

/// The presets' names.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

/// A preset's TOML text.
pub fn text(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
