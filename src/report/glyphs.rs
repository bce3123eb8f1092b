//! A 3 × 5 pixel font for numbers (digits, `.`, `-`, `+`, `e`): the only text drawn inside
//! figures, so no font file or font library is needed. Each glyph is five rows of three bits,
//! most significant bit on the left; drawn at an integer `scale`.

/// Glyph rows for one character, or `None` for characters the font lacks (drawn as a gap).
fn rows(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        '-' => [0b000, 0b000, 0b111, 0b000, 0b000],
        '+' => [0b000, 0b010, 0b111, 0b010, 0b000],
        'e' => [0b000, 0b111, 0b111, 0b100, 0b111],
        _ => return None,
    })
}

/// Width in pixels of `text` at `scale` (3 columns plus 1 of spacing per character).
pub fn text_width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32 * 4).saturating_sub(1) * scale
}

/// Height in pixels of a line of text at `scale`.
pub fn text_height(scale: u32) -> u32 {
    5 * scale
}

/// Call `fill(x, y, size)` for every lit pixel block of `text` with its top-left at `(x, y)`.
pub fn draw_text(text: &str, x: i32, y: i32, scale: u32, mut fill: impl FnMut(i32, i32, i32)) {
    let s = scale as i32;
    for (k, c) in text.chars().enumerate() {
        let Some(r) = rows(c) else { continue };
        let x0 = x + k as i32 * 4 * s;
        for (j, bits) in r.iter().enumerate() {
            for i in 0..3 {
                if bits & (0b100 >> i) != 0 {
                    fill(x0 + i * s, y + j as i32 * s, s);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_are_distinct_and_sized() {
        let glyphs: Vec<[u8; 5]> = "0123456789".chars().map(|c| rows(c).unwrap()).collect();
        for i in 0..10 {
            for j in 0..i {
                assert_ne!(glyphs[i], glyphs[j], "{i} and {j} look alike");
            }
        }
        let mut lit = 0;
        draw_text("8", 0, 0, 2, |x, y, s| {
            assert!((0..6).contains(&x) && (0..10).contains(&y) && s == 2);
            lit += 1;
        });
        assert_eq!(lit, 13);
        assert_eq!(text_width("10.5", 2), 30);
    }
}
