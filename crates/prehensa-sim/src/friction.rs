//! Friction coefficients per pair of surface materials: a static coefficient that decides
//! sticking and a dynamic one that sets the force while sliding (stick–slip, thesis annex A.2).
//!
//! The bundled table holds the engine's dry material pairs (metals and rubber, handbook values);
//! the skin rows belong to the hand (`prehensa_hand::friction`). See `docs/contact.md`.

/// The coefficients of one material pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrictionCoefficients {
    /// Largest tangential/normal force ratio that still sticks.
    pub static_mu: f64,
    /// Tangential/normal force ratio while sliding (≤ `static_mu`).
    pub dynamic_mu: f64,
}

impl FrictionCoefficients {
    /// One coefficient for both sticking and sliding.
    pub fn same(mu: f64) -> Self {
        Self { static_mu: mu, dynamic_mu: mu }
    }
}

/// A refused friction entry.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("friction '{a}'–'{b}': {what}")]
pub struct FrictionError {
    /// First material.
    pub a: String,
    /// Second material.
    pub b: String,
    /// What is wrong.
    pub what: String,
}

/// Symmetric table of coefficients by material name, with a fallback for unlisted pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionTable {
    entries: Vec<(String, String, FrictionCoefficients)>,
    /// Used for pairs the table does not list.
    pub fallback: FrictionCoefficients,
}

impl Default for FrictionTable {
    fn default() -> Self {
        Self::standard()
    }
}

impl FrictionTable {
    /// An empty table where every pair uses `fallback`.
    pub fn uniform(fallback: FrictionCoefficients) -> Self {
        Self { entries: Vec::new(), fallback }
    }

    /// The bundled table of dry material pairs (sources in the module docs).
    pub fn standard() -> Self {
        let mut t = Self::uniform(FrictionCoefficients { static_mu: 0.5, dynamic_mu: 0.4 });
        t.set_rows(&[("rubber", "steel", 0.8, 0.7), ("rubber", "rubber", 1.0, 0.9), ("steel", "steel", 0.74, 0.57), ("aluminium", "steel", 0.61, 0.47)]);
        t
    }

    /// Adds bundled rows `(a, b, static, dynamic)`; they must be valid.
    pub fn set_rows(&mut self, rows: &[(&str, &str, f64, f64)]) {
        for &(a, b, s, d) in rows {
            self.set(a, b, FrictionCoefficients { static_mu: s, dynamic_mu: d }).expect("bundled values are valid");
        }
    }

    /// Sets the coefficients of a pair (either order), refusing negative, non-finite or
    /// dynamic-above-static values.
    pub fn set(&mut self, a: &str, b: &str, c: FrictionCoefficients) -> Result<(), FrictionError> {
        let err = |what: &str| FrictionError { a: a.into(), b: b.into(), what: what.into() };
        if !(c.static_mu.is_finite() && c.dynamic_mu.is_finite()) || c.static_mu < 0.0 || c.dynamic_mu < 0.0 {
            return Err(err("coefficients must be finite and ≥ 0"));
        }
        if c.dynamic_mu > c.static_mu {
            return Err(err("the dynamic coefficient must not exceed the static one"));
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        match self.entries.iter_mut().find(|(x, y, _)| x == a && y == b) {
            Some(e) => e.2 = c,
            None => self.entries.push((a.into(), b.into(), c)),
        }
        Ok(())
    }

    /// The coefficients of a pair (either order), or the fallback.
    pub fn get(&self, a: &str, b: &str) -> FrictionCoefficients {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.entries.iter().find(|(x, y, _)| x == a && y == b).map(|e| e.2).unwrap_or(self.fallback)
    }

    /// The listed pairs.
    pub fn entries(&self) -> impl Iterator<Item = (&str, &str, FrictionCoefficients)> {
        self.entries.iter().map(|(a, b, c)| (a.as_str(), b.as_str(), *c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_lookup_and_fallback() {
        let t = FrictionTable::standard();
        assert_eq!(t.get("steel", "rubber"), t.get("rubber", "steel"));
        assert_eq!(t.get("rubber", "steel").static_mu, 0.8);
        assert_eq!(t.get("wood", "glass"), t.fallback);
    }

    #[test]
    fn refuses_bad_values() {
        let mut t = FrictionTable::standard();
        assert!(t.set("a", "b", FrictionCoefficients { static_mu: 0.3, dynamic_mu: 0.4 }).is_err());
        assert!(t.set("a", "b", FrictionCoefficients::same(f64::NAN)).is_err());
        assert!(t.set("a", "b", FrictionCoefficients::same(-0.1)).is_err());
        t.set("b", "a", FrictionCoefficients::same(0.2)).unwrap();
        assert_eq!(t.get("a", "b").static_mu, 0.2);
    }
}
