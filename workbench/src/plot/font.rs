//! The one font every plot draws with: DejaVu Sans, embedded (licence beside it in
//! `assets/`), registered with plotters' pure-Rust glyph renderer once per process.

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// The family name plots ask for.
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font under [`FAMILY`]; later calls do nothing. Call before drawing
/// any text.
pub fn register() {
    static REGISTERED: OnceLock<()> = OnceLock::new();
    REGISTERED.get_or_init(|| {
        // The bytes are a valid TrueType font, checked by the test below.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS);
    });
}

#[cfg(test)]
mod tests {
    use plotters::prelude::*;

    #[test]
    fn the_embedded_font_draws_text() {
        super::register();
        let mut pixels = vec![255u8; 200 * 50 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (200, 50)).into_drawing_area();
            root.draw_text(
                "altitude (m)",
                &TextStyle::from((super::FAMILY, 20).into_font()).color(&BLACK),
                (5, 10),
            )
            .unwrap();
            root.present().unwrap();
        }
        let inked = pixels.iter().filter(|&&p| p < 128).count();
        assert!(
            inked > 100,
            "only {inked} dark subpixels: the text was not drawn"
        );
    }
}
