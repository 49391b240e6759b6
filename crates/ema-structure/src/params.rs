//! Parameters of the structure (`[structure]`) and of the external load (`[load]`).

use ema_solver::ParameterError;
use ema_solver::number_parameter;
use ema_solver::params::{Field, Range, Section};

/// The stiffnesses of a joint or contact of an actuator, N/m: 100 N/m to 1e14 N/m, decades
/// beyond the softest bushing and the stiffest steel contact.
pub const STIFFNESS_RANGE_N_M: (f64, f64) = (1e2, 1e14);
/// The masses of an actuator's parts, kg: 1 mg to 100 t.
pub const MASS_RANGE_KG: (f64, f64) = (1e-6, 1e5);
/// The largest damping coefficient, N·s/m.
pub const MAX_DAMPING_N_S_M: f64 = 1e12;
use serde::{Deserialize, Serialize};

/// Masses, stiffnesses and damping of the structural chain; TOML section `[structure]`, keys
/// `structure.<field>`. All SI; each field's unit, range and meaning are declared once, in
/// [`Section::FIELDS`].
///
/// Missing keys take their default (the article's values); unknown keys are an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StructureParameters {
    /// Nut mass mn.
    pub nut_mass: f64,
    /// Nut–rod connection stiffness knr (the article's K_Z3).
    pub nut_rod_stiffness: f64,
    /// Nut–rod connection damping cnr.
    pub nut_rod_damping: f64,
    /// Output rod mass mr.
    pub rod_mass: f64,
    /// Anchorage stiffness Ka between housing and airframe (K_Z1).
    pub anchorage_stiffness: f64,
    /// Anchorage damping Ca.
    pub anchorage_damping: f64,
    /// Housing mass mh.
    pub housing_mass: f64,
    /// Transmission stiffness Kts between rod and control surface (K_Z2).
    pub transmission_stiffness: f64,
    /// Transmission damping Cts.
    pub transmission_damping: f64,
    /// Control-surface inertia J about its hinge.
    pub surface_inertia: f64,
    /// Lever arm from the hinge to the rod's attachment (surface angle = xs / arm).
    pub surface_arm: f64,
    /// Aerodynamic hinge stiffness k_aero, referred to the rod travel.
    pub aero_stiffness: f64,
}

impl Default for StructureParameters {
    fn default() -> Self {
        Self {
            nut_mass: 3.0,
            nut_rod_stiffness: 1e8,
            nut_rod_damping: 8944.0,
            rod_mass: 5.0,
            anchorage_stiffness: 1.4e7,
            anchorage_damping: 334.0,
            housing_mass: 20.0,
            transmission_stiffness: 1.4e7,
            transmission_damping: 3347.0,
            surface_inertia: 20.0,
            surface_arm: 0.1,
            aero_stiffness: 1e5,
        }
    }
}

impl StructureParameters {
    /// The surface's inertia referred to the rod travel, `ms = J / arm²`, kg (2000 kg for the
    /// defaults: the article's control-surface mass).
    pub fn surface_mass(&self) -> f64 {
        self.surface_inertia / (self.surface_arm * self.surface_arm)
    }

    /// Checks every field against its declaration ([`Section::FIELDS`]): its sign rule and its
    /// physically meaningful range ([`STIFFNESS_RANGE_N_M`], [`MASS_RANGE_KG`], damping ≤
    /// [`MAX_DAMPING_N_S_M`]); the error names the first bad key (`structure.<field>`).
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()
    }
}

impl Section for StructureParameters {
    const NAME: &'static str = "structure";
    // The plausible ranges: magnitudes beyond any actuator's, by decades: past them the modes
    // and steps leave floating point's range.
    const FIELDS: &'static [Field<Self>] = &[
        number_parameter!(
            nut_mass,
            "kg",
            Range::POSITIVE.plausible(MASS_RANGE_KG.0, MASS_RANGE_KG.1),
            "nut mass mn"
        ),
        number_parameter!(
            nut_rod_stiffness,
            "N/m",
            Range::POSITIVE.plausible(STIFFNESS_RANGE_N_M.0, STIFFNESS_RANGE_N_M.1),
            "nut-rod connection stiffness knr (article's K_Z3)"
        ),
        number_parameter!(
            nut_rod_damping,
            "N·s/m",
            Range::NON_NEGATIVE.plausible(0.0, MAX_DAMPING_N_S_M),
            "nut-rod connection damping cnr"
        ),
        number_parameter!(
            rod_mass,
            "kg",
            Range::POSITIVE.plausible(MASS_RANGE_KG.0, MASS_RANGE_KG.1),
            "output rod mass mr"
        ),
        number_parameter!(
            anchorage_stiffness,
            "N/m",
            Range::POSITIVE.plausible(STIFFNESS_RANGE_N_M.0, STIFFNESS_RANGE_N_M.1),
            "housing-airframe anchorage stiffness Ka (K_Z1)"
        ),
        number_parameter!(
            anchorage_damping,
            "N·s/m",
            Range::NON_NEGATIVE.plausible(0.0, MAX_DAMPING_N_S_M),
            "anchorage damping Ca"
        ),
        number_parameter!(
            housing_mass,
            "kg",
            Range::POSITIVE.plausible(MASS_RANGE_KG.0, MASS_RANGE_KG.1),
            "housing mass mh"
        ),
        number_parameter!(
            transmission_stiffness,
            "N/m",
            Range::POSITIVE.plausible(STIFFNESS_RANGE_N_M.0, STIFFNESS_RANGE_N_M.1),
            "rod-surface transmission stiffness Kts (K_Z2)"
        ),
        number_parameter!(
            transmission_damping,
            "N·s/m",
            Range::NON_NEGATIVE.plausible(0.0, MAX_DAMPING_N_S_M),
            "transmission damping Cts"
        ),
        number_parameter!(
            surface_inertia,
            "kg·m²",
            Range::POSITIVE.plausible(1e-8, 1e6),
            "control-surface inertia J about the hinge"
        ),
        number_parameter!(
            surface_arm,
            "m",
            Range::POSITIVE.plausible(1e-4, 10.0),
            "lever arm, surface angle = xs / arm (mass = J / arm²)"
        ),
        number_parameter!(
            aero_stiffness,
            "N/m",
            Range::NON_NEGATIVE.plausible(0.0, STIFFNESS_RANGE_N_M.1),
            "aerodynamic hinge stiffness k_aero at the rod"
        ),
    ];
}

/// The external load; TOML section `[load]`, key `load.external_force`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadParameters {
    /// Constant external hinge force F_ext at the rod, N (positive resists extension, as the
    /// aerodynamic stiffness term does). Default 0.
    pub external_force: f64,
}

impl LoadParameters {
    /// Checks that `load.external_force` is finite ([`Section::FIELDS`]).
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()
    }
}

impl Section for LoadParameters {
    const NAME: &'static str = "load";
    const FIELDS: &'static [Field<Self>] = &[number_parameter!(
        external_force,
        "N",
        Range::FINITE,
        "constant external hinge force F_ext at the rod (positive resists extension)"
    )];
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn defaults_are_the_spec_values_and_valid() {
        let p = StructureParameters::default();
        assert_eq!(
            [
                p.nut_mass,
                p.nut_rod_stiffness,
                p.nut_rod_damping,
                p.rod_mass,
                p.anchorage_stiffness,
                p.anchorage_damping,
                p.housing_mass,
                p.transmission_stiffness,
                p.transmission_damping,
                p.surface_inertia,
                p.surface_arm,
                p.aero_stiffness
            ],
            [
                3.0, 1e8, 8944.0, 5.0, 1.4e7, 334.0, 20.0, 1.4e7, 3347.0, 20.0, 0.1, 1e5
            ]
        );
        assert_eq!(p.validate(), Ok(()));
        assert_relative_eq!(p.surface_mass(), 2000.0, max_relative = 1e-12);
        assert_eq!(LoadParameters::default().external_force, 0.0);
        assert_eq!(LoadParameters::default().validate(), Ok(()));
    }

    #[test]
    fn each_bad_field_names_its_key() {
        type Setter = fn(&mut StructureParameters, f64);
        let positive = [0.0, -1.0, f64::NAN, f64::INFINITY];
        let non_negative = [-1.0, f64::NAN, f64::INFINITY];
        // The key is spelt from the field's name, so that the two cannot disagree.
        macro_rules! field {
            ($field:ident, $bad:expr) => {
                (
                    concat!("structure.", stringify!($field)),
                    (|p: &mut StructureParameters, v: f64| p.$field = v) as Setter,
                    &$bad[..],
                )
            };
        }
        let cases: [(&str, Setter, &[f64]); 12] = [
            field!(nut_mass, positive),
            field!(nut_rod_stiffness, positive),
            field!(nut_rod_damping, non_negative),
            field!(rod_mass, positive),
            field!(anchorage_stiffness, positive),
            field!(anchorage_damping, non_negative),
            field!(housing_mass, positive),
            field!(transmission_stiffness, positive),
            field!(transmission_damping, non_negative),
            field!(surface_inertia, positive),
            field!(surface_arm, positive),
            field!(aero_stiffness, non_negative),
        ];
        for (key, set, bad_values) in cases {
            for &bad in bad_values {
                let mut p = StructureParameters::default();
                set(&mut p, bad);
                let err = p.validate().expect_err(key);
                assert_eq!(err.key, key, "value {bad}");
                assert!(err.to_string().contains(key));
            }
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = LoadParameters {
                external_force: bad,
            }
            .validate()
            .unwrap_err();
            assert_eq!(err.key, "load.external_force");
        }
        // Zero damping and a zero aerodynamic spring are allowed; a negative force is fine.
        let p = StructureParameters {
            nut_rod_damping: 0.0,
            anchorage_damping: 0.0,
            transmission_damping: 0.0,
            aero_stiffness: 0.0,
            ..StructureParameters::default()
        };
        assert_eq!(p.validate(), Ok(()));
        assert!(
            LoadParameters {
                external_force: -5e3
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    fn toml_round_trip_partial_file_and_unknown_keys() {
        let p = StructureParameters {
            anchorage_stiffness: 5e8,
            aero_stiffness: 0.0,
            ..StructureParameters::default()
        };
        let back: StructureParameters = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        let partial: StructureParameters = toml::from_str("rod_mass = 7.5\n").unwrap();
        assert_eq!(partial.rod_mass, 7.5);
        assert_eq!(partial.housing_mass, 20.0);
        let err = toml::from_str::<StructureParameters>("rod_mas = 7.5\n").unwrap_err();
        assert!(err.to_string().contains("rod_mas"), "{err}");

        let load = LoadParameters {
            external_force: -1234.5,
        };
        let back: LoadParameters = toml::from_str(&toml::to_string(&load).unwrap()).unwrap();
        assert_eq!(back, load);
        assert!(toml::from_str::<LoadParameters>("external_force = 1.0\nforce = 2.0").is_err());
    }

    #[test]
    fn declarations_list_every_serialized_field() {
        let table: toml::Table =
            toml::from_str(&toml::to_string(&StructureParameters::default()).unwrap()).unwrap();
        let mut serialized: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut declared: Vec<&str> = StructureParameters::declarations().map(|d| d.key).collect();
        serialized.sort_unstable();
        declared.sort_unstable();
        assert_eq!(declared, serialized);
        let load: Vec<&str> = LoadParameters::declarations().map(|d| d.key).collect();
        assert_eq!(load, ["external_force"]);
    }

    #[test]
    fn every_declared_range_is_enforced() {
        use ema_solver::params::declaration::unenforced;
        let failures = unenforced(StructureParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
        let failures = unenforced(LoadParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
    }
}
