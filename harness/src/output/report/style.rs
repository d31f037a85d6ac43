//! How methods look in every figure and table of a report: one fixed colour each, from the
//! Okabe–Ito palette (distinguishable with the common colour-vision deficiencies, and in
//! greyscale by lightness), and the names the paper writes.

use plotters::style::RGBColor;

/// Colours for variants (`td3-repo2019`, `c2hrl[mu=0.1]`): Paul Tol's "muted" scheme, also
/// readable with colour-vision deficiencies, none of them a method's colour.
const VARIANT_COLOURS: [RGBColor; 8] = [
    RGBColor(204, 102, 119),
    RGBColor(221, 204, 119),
    RGBColor(17, 119, 51),
    RGBColor(136, 204, 238),
    RGBColor(136, 34, 85),
    RGBColor(68, 170, 153),
    RGBColor(153, 153, 51),
    RGBColor(170, 68, 153),
];

/// The fidelity experiments' configurations and the published references they are held
/// against, each a fixed colour of Paul Tol's "bright" scheme (readable with the common
/// colour-vision deficiencies), none a method's; the references are also drawn dashed.
const NAMED_COLOURS: [(&str, RGBColor); 9] = [
    ("td3-paper2018", RGBColor(68, 119, 170)),
    ("td3-repo2019", RGBColor(102, 204, 238)),
    ("td3-repo2023", RGBColor(0, 153, 136)),
    ("sac-spinup2018", RGBColor(238, 102, 119)),
    ("sac-spinup2020", RGBColor(170, 51, 119)),
    ("sac-tianshou", RGBColor(204, 187, 68)),
    ("TD3 paper", RGBColor(51, 51, 51)),
    ("Tianshou TD3", RGBColor(34, 136, 51)),
    ("Tianshou SAC", RGBColor(119, 119, 119)),
];

/// The colour of a method or a C2HRL pool agent (`td3`, `sac`, `ea`: the same learners as
/// the standalone methods, so the same colours), of a fidelity configuration or reference
/// ([`NAMED_COLOURS`]). Any other name (a variant) gets one of [`VARIANT_COLOURS`] by a hash
/// of the name, so a variant has the same colour in every figure and every report.
#[must_use]
pub fn colour(name: &str) -> RGBColor {
    if let Some((_, c)) = NAMED_COLOURS.iter().find(|(n, _)| *n == name) {
        return *c;
    }
    match name {
        "c2hrl" => RGBColor(213, 94, 0),       // vermillion
        "c2hrl-hm" => RGBColor(204, 121, 167), // reddish purple
        // Tol's indigo: Okabe-Ito's orange was too close to C2HRL's vermillion in Table 4's
        // curves, where the two are drawn together.
        "c2hrl-gc" => RGBColor(51, 34, 136),
        "cerl" => RGBColor(0, 158, 115), // bluish green
        "sac" => RGBColor(0, 114, 178),  // blue
        "td3" => RGBColor(86, 180, 233), // sky blue
        "ea" => RGBColor(0, 0, 0),       // black
        other => {
            // FNV-1a: fixed across runs and platforms, unlike std's hasher.
            let hash = other
                .bytes()
                .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
            VARIANT_COLOURS[(hash % VARIANT_COLOURS.len() as u64) as usize]
        }
    }
}

/// A method's name as the paper writes it (`c2hrl-hm` → `C2HRL-HM`, `ea` → `EA`); any other
/// name (a variant, `td3-repo2019`) as the experiment file spells it.
#[must_use]
pub fn display_name(name: &str) -> String {
    match name {
        "c2hrl" | "c2hrl-hm" | "c2hrl-gc" | "cerl" | "td3" | "sac" | "ea" => name.to_uppercase(),
        other => other.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_and_agent_has_its_own_colour_and_the_paper_s_name() {
        let names = ["c2hrl", "c2hrl-hm", "c2hrl-gc", "cerl", "sac", "td3", "ea"];
        let mut colours: Vec<(u8, u8, u8)> =
            names.iter().map(|n| colour(n)).map(|c| (c.0, c.1, c.2)).collect();
        let named = NAMED_COLOURS.iter().map(|(_, c)| (c.0, c.1, c.2));
        let variants = VARIANT_COLOURS.iter().map(|c| (c.0, c.1, c.2));
        let all: Vec<(u8, u8, u8)> = colours.iter().copied().chain(named).collect();
        colours = all.clone();
        colours.sort_unstable();
        colours.dedup();
        assert_eq!(colours.len(), all.len(), "two methods or named configurations share a colour");
        assert!(
            variants.into_iter().all(|v| !all.contains(&v)),
            "a hashed variant can take a method's colour"
        );
        assert_eq!(colour("td3-repo2019"), NAMED_COLOURS[1].1, "fixed, not hashed");
        assert_eq!(display_name("c2hrl-gc"), "C2HRL-GC");
        assert_eq!(display_name("td3"), "TD3");
        assert_eq!(display_name("td3-repo2019"), "td3-repo2019", "a variant keeps its file's name");
    }
}
