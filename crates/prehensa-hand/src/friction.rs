//! Friction of skin against the materials of a workstation, added to the engine's table of dry
//! material pairs.
//!
//! The values are in-vivo finger-pad measurements: Seo et al. 2009 (Ergonomics 52(5):609–616,
//! middle finger pad sliding on aluminium: mean 0.6, rubber: 0.9) and Buchholz, Frederick &
//! Armstrong 1988 (Ergonomics 31(3):317–325, palmar skin on aluminium 0.38 ± 0.13). Steel is
//! taken as aluminium (both smooth dry metal). See `docs/contact.md`.

use prehensa_sim::friction::FrictionTable;

/// The engine's table with the skin rows: what a scene with hands uses unless it says otherwise.
pub fn with_skin() -> FrictionTable {
    let mut t = FrictionTable::standard();
    t.set_rows(&[("skin", "aluminium", 0.6, 0.5), ("skin", "steel", 0.6, 0.5), ("skin", "rubber", 0.9, 0.8), ("skin", "skin", 0.6, 0.5)]);
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skin_rows_on_the_engine_table() {
        let t = with_skin();
        assert_eq!(t.get("steel", "skin"), t.get("skin", "steel"));
        assert_eq!(t.get("skin", "steel").static_mu, 0.6);
        assert_eq!(t.get("skin", "rubber").static_mu, 0.9);
        assert_eq!(t.get("rubber", "steel"), FrictionTable::standard().get("rubber", "steel"));
    }
}
