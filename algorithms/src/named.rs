//! Enums chosen by name in experiment files and on the command line (presets, methods), with
//! one parser whose error lists what is known.

/// An enum whose values have names.
pub trait Named: Copy + PartialEq + 'static {
    /// Every value (the default first, where there is one).
    const ALL: &'static [Self];
    /// Whether the first value is the default (presets: yes; methods: no).
    const FIRST_IS_DEFAULT: bool;
    /// What a value is, for messages: "TD3 preset", "method".
    const KIND: &'static str;
    /// The value's name.
    fn name(self) -> &'static str;
}

/// A name that is none of a [`Named`] enum's: the message names it and lists the known ones,
/// the default marked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} {name:?}; known: {}", known.join(", "))]
pub struct UnknownName {
    pub kind: &'static str,
    pub name: String,
    pub known: Vec<String>,
}

/// Parses `name` (case-insensitively, surrounding spaces ignored) into a [`Named`] value.
///
/// # Errors
/// [`UnknownName`] if it is none of `T`'s names.
pub fn parse_named<T: Named>(name: &str) -> Result<T, UnknownName> {
    let wanted = name.trim().to_ascii_lowercase();
    T::ALL.iter().copied().find(|v| v.name() == wanted).ok_or_else(|| UnknownName {
        kind: T::KIND,
        name: name.to_owned(),
        known: T::ALL
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i == 0 && T::FIRST_IS_DEFAULT {
                    format!("{} (default)", v.name())
                } else {
                    v.name().to_owned()
                }
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Colour {
        Red,
        Blue,
    }

    impl Named for Colour {
        const ALL: &'static [Self] = &[Self::Red, Self::Blue];
        const FIRST_IS_DEFAULT: bool = true;
        const KIND: &'static str = "colour";
        fn name(self) -> &'static str {
            match self {
                Self::Red => "red",
                Self::Blue => "blue",
            }
        }
    }

    #[test]
    fn names_parse_and_unknown_ones_list_the_known_with_the_default() {
        assert_eq!(parse_named::<Colour>(" Blue "), Ok(Colour::Blue));
        assert_eq!(
            parse_named::<Colour>("green"),
            Err(UnknownName {
                kind: "colour",
                name: "green".to_owned(),
                known: vec!["red (default)".to_owned(), "blue".to_owned()]
            })
        );
    }
}
