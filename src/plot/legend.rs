//! The legend's layout: a strip as wide as its longest name, the names wrapped only when
//! that would take more than a share of the panel.

/// Space left of a name for its swatch, and right of it.
pub const SWATCH_W: u32 = 30;
const RIGHT_PAD: u32 = 8;
/// Height of one line of the legend.
pub const LINE_H: i32 = 20;

/// The strip's width and each entry's lines, for names of widths `measure` (pixels) in a
/// strip of `least` pixels at least and `most` at most.
pub fn layout(
    names: &[String],
    measure: impl Fn(&str) -> u32,
    least: u32,
    most: u32,
) -> (u32, Vec<Vec<String>>) {
    let room = most.saturating_sub(SWATCH_W + RIGHT_PAD).max(1);
    let lines: Vec<Vec<String>> = names.iter().map(|n| wrap(n, &measure, room)).collect();
    let widest = lines
        .iter()
        .flatten()
        .map(|l| measure(l))
        .max()
        .unwrap_or(0);
    let width = (widest + SWATCH_W + RIGHT_PAD).clamp(least, most.max(least));
    (width, lines)
}

/// `name` in lines of at most `room` pixels, broken between words (a word wider than
/// the room between characters).
fn wrap(name: &str, measure: &impl Fn(&str) -> u32, room: u32) -> Vec<String> {
    if measure(name) <= room {
        return vec![name.to_string()];
    }
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in name.split(' ') {
        let joined = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if measure(&joined) <= room {
            line = joined;
            continue;
        }
        if !line.is_empty() {
            lines.push(std::mem::take(&mut line));
        }
        // the word alone, cut between characters where it is wider than the room
        for c in word.chars() {
            let mut longer = line.clone();
            longer.push(c);
            if !line.is_empty() && measure(&longer) > room {
                lines.push(std::mem::take(&mut line));
                line.push(c);
            } else {
                line = longer;
            }
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 7 px a character.
    fn m(s: &str) -> u32 {
        7 * s.chars().count() as u32
    }

    #[test]
    fn the_strip_is_as_wide_as_the_longest_name() {
        let names = ["a".to_string(), "Kalman (steady state) tuned".to_string()];
        let (w, lines) = layout(&names, m, 170, 360);
        assert_eq!(w, 7 * 27 + SWATCH_W + RIGHT_PAD);
        assert_eq!(lines[1], ["Kalman (steady state) tuned"]);
        // short names keep the least width
        assert_eq!(layout(&names[..1], m, 170, 360).0, 170);
    }

    #[test]
    fn a_name_wider_than_the_most_is_wrapped_between_words() {
        let long = "sampled stream through the discrete update, A = 0.001, second run".to_string();
        let (w, lines) = layout(std::slice::from_ref(&long), m, 170, 200);
        assert!((170..=200).contains(&w), "{w}");
        let room = 200 - SWATCH_W - RIGHT_PAD;
        assert!(lines[0].len() > 1);
        assert!(lines[0].iter().all(|l| m(l) <= room), "{:?}", lines[0]);
        assert_eq!(lines[0].join(" "), long, "nothing lost");
        // a single word wider than the room is cut between characters
        let word = "x".repeat(40);
        let (_, lines) = layout(std::slice::from_ref(&word), m, 170, 200);
        assert!(lines[0].iter().all(|l| m(l) <= room));
        assert_eq!(lines[0].concat(), word);
    }
}
