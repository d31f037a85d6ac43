//! How methods look in every figure and table of a report: one fixed colour each, from the
//! Okabe–Ito palette (distinguishable with the common colour-vision deficiencies, and in
//! greyscale by lightness), and the names the paper writes.

use plotters::style::RGBColor;

/// Colours for variants (`td3-repo2019`, `c2hrl[mu=0.1]`): Paul Tol's "muted" scheme, also
/// readable with colour-vision deficiencies, none of them a method's colour.
const VARIANT_COLOURS: [RGBColor; 9] = [
    RGBColor(204, 102, 119),
    RGBColor(51, 34, 136),
    RGBColor(221, 204, 119),
    RGBColor(17, 119, 51),
    RGBColor(136, 204, 238),
    RGBColor(136, 34, 85),
    RGBColor(68, 170, 153),
    RGBColor(153, 153, 51),
    RGBColor(170, 68, 153),
];

/// The colour of a method or a C2HRL pool agent (`td3`, `sac`, `ea`: the same learners as
/// the standalone methods, so the same colours). Any other name (a variant) gets one of
/// [`VARIANT_COLOURS`] by a hash of the name, so a variant has the same colour in every
/// figure and every report.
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
        other => {
            // FNV-1a: fixed across runs and platforms, unlike std's hasher.
            let hash = other
                .bytes()
                .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
            VARIANT_COLOURS[(hash % VARIANT_COLOURS.len() as u64) as usize]
        }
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
