//! Cursive joining (Unicode's Arabic joining types): which neighbouring
//! clusters the script connects, so a joined run can be kept as one glyph.
//!
//! A letter joins the next one (in logical order) when it can join on its
//! left (dual-joining or join-causing) and the next can join on its right
//! (dual-, right-joining or join-causing); marks are transparent. So in
//! أرنب, أ and ر join nothing on their left and نب is one run.

/// Unicode joining type (ArabicShaping.txt), for the letters the engine
/// shapes; anything not listed is non-joining.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Joining {
    /// Joins on both sides (ب س م ...).
    Dual,
    /// Joins only the letter before it (ا د ذ ر ز و ة ...).
    Right,
    /// Joins both sides and makes its neighbours join (tatweel, ZWJ).
    Causing,
    /// Marks: neither join nor break a join.
    Transparent,
    /// Breaks joining (ء, Latin, digits, ZWNJ ...).
    None,
}

pub(crate) fn joining(c: char) -> Joining {
    use Joining::*;
    let u = c as u32;
    let within = |ranges: &[(u32, u32)]| ranges.iter().any(|&(a, b)| (a..=b).contains(&u));
    const DUAL: &[(u32, u32)] = &[
        (0x0620, 0x0620),
        (0x0626, 0x0626),
        (0x0628, 0x0628),
        (0x062A, 0x062E),
        (0x0633, 0x063F),
        (0x0641, 0x0647),
        (0x0649, 0x064A),
        (0x066E, 0x066F),
        (0x0678, 0x0687),
        (0x069A, 0x06BF),
        (0x06C1, 0x06C2),
        (0x06CC, 0x06CC),
        (0x06CE, 0x06CE),
        (0x06D0, 0x06D1),
        (0x06FA, 0x06FC),
        (0x06FF, 0x06FF),
        (0x0750, 0x0758),
        (0x075C, 0x076A),
        (0x076D, 0x0770),
        (0x0772, 0x0772),
        (0x0775, 0x0777),
        (0x077A, 0x077F),
    ];
    const RIGHT: &[(u32, u32)] = &[
        (0x0622, 0x0625),
        (0x0627, 0x0627),
        (0x0629, 0x0629),
        (0x062F, 0x0632),
        (0x0648, 0x0648),
        (0x0671, 0x0673),
        (0x0675, 0x0677),
        (0x0688, 0x0699),
        (0x06C0, 0x06C0),
        (0x06C3, 0x06CB),
        (0x06CD, 0x06CD),
        (0x06CF, 0x06CF),
        (0x06D2, 0x06D3),
        (0x06D5, 0x06D5),
        (0x06EE, 0x06EF),
        (0x0759, 0x075B),
        (0x076B, 0x076C),
        (0x0771, 0x0771),
        (0x0773, 0x0774),
        (0x0778, 0x0779),
    ];
    const TRANSPARENT: &[(u32, u32)] = &[
        (0x0610, 0x061A),
        (0x064B, 0x065F),
        (0x0670, 0x0670),
        (0x06D6, 0x06DC),
        (0x06DF, 0x06E4),
        (0x06E7, 0x06E8),
        (0x06EA, 0x06ED),
        (0x08D3, 0x08FF),
    ];
    if u == 0x0640 || u == 0x200D || u == 0x07FA {
        Causing
    } else if within(DUAL) {
        Dual
    } else if within(RIGHT) {
        Right
    } else if within(TRANSPARENT) {
        Transparent
    } else {
        None
    }
}

/// Whether a cluster ending with `left`'s last letter joins a cluster
/// starting with `right`'s first letter (marks skipped).
pub(crate) fn clusters_join(left: &str, right: &str) -> bool {
    let last = left.chars().rev().map(joining).find(|j| *j != Joining::Transparent);
    let first = right.chars().map(joining).find(|j| *j != Joining::Transparent);
    matches!(last, Some(Joining::Dual | Joining::Causing))
        && matches!(first, Some(Joining::Dual | Joining::Right | Joining::Causing))
}

/// The clusters (texts in logical order) grouped into joined runs: ranges
/// of cluster indices, each run's clusters joined one to the next.
pub(crate) fn joined_runs(texts: &[&str]) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..=texts.len() {
        if i == texts.len() || !clusters_join(texts[i - 1], texts[i]) {
            if start < i {
                runs.push(start..i);
            }
            start = i;
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs_of(word: &str) -> Vec<String> {
        let chars: Vec<String> = word.chars().map(String::from).collect();
        let texts: Vec<&str> = chars.iter().map(String::as_str).collect();
        joined_runs(&texts).into_iter().map(|r| texts[r].concat()).collect()
    }

    #[test]
    fn non_joining_letters_end_a_run() {
        assert_eq!(runs_of("أرنب"), ["أ", "ر", "نب"]);
        assert_eq!(runs_of("جمل"), ["جمل"]);
        assert_eq!(runs_of("قرش"), ["قر", "ش"]);
        assert_eq!(runs_of("حصان"), ["حصا", "ن"]);
        assert_eq!(runs_of("طائر"), ["طا", "ئر"]);
        assert_eq!(runs_of("قطة"), ["قطة"]);
        // Hamza joins nothing; a tatweel joins both sides.
        assert_eq!(runs_of("سماء"), ["سما", "ء"]);
        assert_eq!(runs_of("بـا"), ["بـا"]);
        // Latin never joins.
        assert_eq!(runs_of("CAT"), ["C", "A", "T"]);
    }

    #[test]
    fn marks_are_transparent() {
        // بَيت: the fatha rides on ب and the join to ي goes through it.
        assert!(clusters_join("بَ", "ي"));
        assert!(!clusters_join("دَ", "ي"));
        assert_eq!(joining('\u{064E}'), Joining::Transparent);
    }
}
