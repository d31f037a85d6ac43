//! How methods look in every figure and table of a report: one fixed colour each, from the
//! Okabe–Ito palette (distinguishable with the common colour-vision deficiencies, and in
//! greyscale by lightness), and the names the paper writes.

use plotters::style::RGBColor;

/// The colour of a method or a C2HRL pool agent (`td3`, `sac`, `ea`: the same learners as
/// the standalone methods, so the same colours). Grey for a name it does not know.
#[must_use]
pub fn colour(name: &str) -> RGBColor {
    match name {
        "c2hrl" => RGBColor(213, 94, 0),       // vermillion
        "c2hrl-hm" => RGBColor(204, 121, 167), // reddish purple
        "c2hrl-gc" => RGBColor(230, 159, 0),   // orange
        "cerl" => RGBColor(0, 158, 115),       // bluish green
        "sac" => RGBColor(0, 114, 178),        // blue
        "td3" => RGBColor(86, 180, 233),       // sky blue
        "ea" => RGBColor(0, 0, 0),             // black
        _ => RGBColor(128, 128, 128),
    }
}

/// A method's name as the paper writes it (`c2hrl-hm` → `C2HRL-HM`).
#[must_use]
pub fn display_name(name: &str) -> String {
    name.to_uppercase()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_and_agent_has_its_own_colour_and_the_paper_s_name() {
        let names = ["c2hrl", "c2hrl-hm", "c2hrl-gc", "cerl", "sac", "td3", "ea"];
        let mut colours: Vec<(u8, u8, u8)> =
            names.iter().map(|n| colour(n)).map(|c| (c.0, c.1, c.2)).collect();
        colours.sort_unstable();
        colours.dedup();
        assert_eq!(colours.len(), names.len(), "two methods share a colour");
        assert_eq!(display_name("c2hrl-gc"), "C2HRL-GC");
        assert_eq!(display_name("td3"), "TD3");
    }
}
