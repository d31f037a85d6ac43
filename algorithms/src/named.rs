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

/// Parses `name` (case-insensitively, surrounding spaces ignored) into a [`Named`] value; the
/// error names the unknown value and lists the known ones, the default marked.
pub fn parse_named<T: Named>(name: &str) -> Result<T, String> {
    let wanted = name.trim().to_ascii_lowercase();
    T::ALL.iter().copied().find(|v| v.name() == wanted).ok_or_else(|| {
        let known: Vec<String> = T::ALL
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i == 0 && T::FIRST_IS_DEFAULT {
                    format!("{} (default)", v.name())
                } else {
                    v.name().to_owned()
                }
            })
            .collect();
        format!("unknown {} {name:?}; known: {}", T::KIND, known.join(", "))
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
            Err("unknown colour \"green\"; known: red (default), blue".to_owned())
        );
    }
}
