//! The typeface of the figures: DejaVu Sans, shipped in the source tree and compiled into the
//! binary, so drawing text needs no system fonts, fontconfig or freetype (plotters' `ab_glyph`
//! feature). Licence: `DejaVuSans-LICENSE.txt` beside the font file (Bitstream Vera licence;
//! DejaVu changes public domain).

use std::sync::Once;

use plotters::style::{FontStyle, register_font};

/// The family name under which the font is registered; every text style of the figures uses it.
pub const FAMILY: &str = "sans-serif";

/// The font file, DejaVu Sans 2.37.
static DEJAVU_SANS: &[u8] = include_bytes!("DejaVuSans.ttf");

static REGISTER: Once = Once::new();

/// Registers the font with plotters (once per process; later calls do nothing). Must run
/// before any text is measured or drawn.
pub fn register() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file compiled in; failure is a build defect.
        if register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_err() {
            panic!("the embedded DejaVu Sans font does not parse");
        }
    });
}
