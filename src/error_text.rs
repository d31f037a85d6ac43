//! How the binary prints an error: the message and each cause once.
//!
//! The harness's errors include their source's text in their own message (so that a warning
//! line or a `meta.json` failure reads whole on its own) and also return that source from
//! `source()` (so that programs can walk the chain). Printing every link of the chain would
//! then say each cause twice; a cause the text already holds (at its end, or in the middle,
//! as in "not a safetensors file (…); c2hrl saves …") is left out.

/// `error` and its causes as one line, each cause once.
pub(crate) fn error_text(error: &anyhow::Error) -> String {
    let mut text = error.to_string();
    for cause in error.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harness's way: the source's text in the message, and the source in `source()`.
    #[derive(Debug)]
    struct Read {
        path: String,
        source: std::io::Error,
    }

    impl std::fmt::Display for Read {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "cannot read {}: {}", self.path, self.source)
        }
    }

    impl std::error::Error for Read {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.source)
        }
    }

    #[test]
    fn a_cause_the_message_already_holds_is_printed_once_and_a_context_is_kept() {
        let missing = || std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let error = anyhow::Error::new(Read { path: "a.toml".into(), source: missing() });
        assert_eq!(error_text(&error), "cannot read a.toml: no such file");
        let with_context = anyhow::Error::new(missing()).context("loading");
        assert_eq!(error_text(&with_context), "loading: no such file");
        // A cause in the middle of the message is not repeated either.
        let inside = anyhow::Error::new(Read { path: "a.toml".into(), source: missing() }).context("x");
        assert_eq!(error_text(&inside), "x: cannot read a.toml: no such file");
    }
}
