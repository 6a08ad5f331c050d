//! Parameters of the arrest model (MODEL.md), their validation and the closed-form quantities
//! derived from them. Pure Rust: no FMI words here.

use super::math;
use std::fmt;

/// Declares [`Params`] with each parameter written once (its doc, field name, type and
/// default) and derives from that list the `Default` implementation, the field names
/// ([`Params::FIELDS`]) and the visitors over the fields that the state codec uses.
macro_rules! declare_params {
    (
        $(#[$attr:meta])*
        pub struct Params {
            $( $(#[$field_attr:meta])* $field:ident: $ty:ty = $default:expr, )*
        }
    ) => {
        $(#[$attr])*
        pub struct Params {
            $( $(#[$field_attr])* pub $field: $ty, )*
        }

        impl Default for Params {
            /// The calibrated defaults of docs/MODEL.md.
            fn default() -> Params {
                Params {
                    $( $field: $default, )*
                }
            }
        }

        impl Params {
            /// The field names, in declaration order.
            pub const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];

            /// Each field's name and value, in declaration order.
            pub fn visit(&self, mut f: impl FnMut(&'static str, ParamValue)) {
                $( f(stringify!($field), ParamType::value(self.$field)); )*
            }

            /// Each field's name and place, in declaration order, until `f` fails.
            pub fn try_visit_mut<E>(
                &mut self,
                mut f: impl FnMut(&'static str, ParamSlot<'_>) -> Result<(), E>,
            ) -> Result<(), E> {
                $( f(stringify!($field), ParamType::slot(&mut self.$field))?; )*
                Ok(())
            }
        }
    };
}

/// The value of one parameter: a real number or a count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Count(u32),
}

impl ParamValue {
    /// The value as a real number (a count exactly).
    pub fn as_f64(self) -> f64 {
        match self {
            ParamValue::Real(x) => x,
            ParamValue::Count(n) => n as f64,
        }
    }
}

/// The place of one parameter in [`Params`], to be written.
#[derive(Debug)]
pub enum ParamSlot<'a> {
    Real(&'a mut f64),
    Count(&'a mut u32),
}

/// The types a parameter field can have (`f64` and `u32`).
pub trait ParamType: Copy {
    fn value(self) -> ParamValue;
    fn slot(&mut self) -> ParamSlot<'_>;
}

impl ParamType for f64 {
    fn value(self) -> ParamValue {
        ParamValue::Real(self)
    }
    fn slot(&mut self) -> ParamSlot<'_> {
        ParamSlot::Real(self)
    }
}

impl ParamType for u32 {
    fn value(self) -> ParamValue {
        ParamValue::Count(self)
    }
    fn slot(&mut self) -> ParamSlot<'_> {
        ParamSlot::Count(self)
    }
}

declare_params! {
    /// Every constant of the arrest model, with the calibrated defaults of docs/MODEL.md. Units are SI
    /// except `shaft_angle_deg`.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Params {
        /// Tramcar mass m \[kg\].
        mass: f64 = 3000.0,
        /// Car velocity at t = 0, downhill positive \[m/s\].
        initial_velocity: f64 = 5.0,
        /// Car position at t = 0 (door at 0, downhill positive) \[m\]; must be <= 0.
        start_position: f64 = 0.0,
        /// Shaft inclination \[deg\].
        shaft_angle_deg: f64 = 20.0,
        /// Travelling-resistance coefficient f \[1\].
        travel_resistance: f64 = 0.015,
        /// Gravitational acceleration g \[m/s²\].
        gravity: f64 = 9.81,
        /// Door mass m_d \[kg\].
        door_mass: f64 = 200.0,
        /// Number N of absorbers (one rope each).
        absorber_count: u32 = 2,
        /// Roller radius r \[m\].
        roller_radius: f64 = 0.20,
        /// Roller moment of inertia J \[kg·m²\].
        roller_inertia: f64 = 3.0,
        /// Number n of friction surfaces per absorber.
        friction_surfaces: u32 = 4,
        /// Kinetic friction coefficient μk \[1\].
        friction_coefficient: f64 = 0.30,
        /// μs/μk >= 1 \[1\].
        static_friction_ratio: f64 = 1.2,
        /// Mean friction radius r_f \[m\].
        friction_radius: f64 = 0.10,
        /// Disc-spring clamp force F_p per absorber \[N\].
        spring_preload: f64 = 23_700.0,
        /// Plate heat capacity per absorber \[J/K\].
        heat_capacity: f64 = 9200.0,
        /// Ambient (initial plate) temperature \[K\].
        ambient_temperature: f64 = 293.15,
        /// Friction fade coefficient β \[1/K\].
        friction_fade: f64 = 0.0,
        /// Rope pretension T0 \[N\].
        rope_preload: f64 = 1000.0,
        /// Rope axial stiffness EA \[N\].
        rope_axial_stiffness: f64 = 12.75e6,
        /// Initial free span l0 \[m\].
        rope_free_length: f64 = 15.0,
        /// Rope damping c \[N·s/m\].
        rope_damping: f64 = 2000.0,
        /// Rope linear density ρ \[kg/m\].
        rope_linear_density: f64 = 1.2,
        /// Rope reserve on the roller \[m\].
        rope_reserve: f64 = 20.0,
        /// Rope breaking force \[N\].
        rope_breaking_force: f64 = 180_000.0,
    }
}

/// A parameter value the model refuses, with the allowed values. It names parameters by their
/// field names in [`Params`]; [`ParamError::message`] renders them in a caller's words.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The refused parameter: its field name in [`Params`] (or `tolerance`).
    pub parameter: &'static str,
    pub value: f64,
    /// The allowed values.
    pub allowed: Allowed,
}

/// The values a parameter may take.
#[derive(Clone, Debug, PartialEq)]
pub enum Allowed {
    /// A fixed range, in words (e.g. "> 0 kg", "in [0, 90) deg").
    Range(&'static str),
    /// Greater than another parameter (its field name, its value and the unit).
    Above {
        parameter: &'static str,
        value: f64,
        unit: &'static str,
    },
}

impl From<&'static str> for Allowed {
    fn from(range: &'static str) -> Allowed {
        Allowed::Range(range)
    }
}

impl ParamError {
    /// The message, with every parameter it mentions named by `name` (given the field name).
    pub fn message(&self, name: impl Fn(&'static str) -> &'static str) -> String {
        let allowed = match &self.allowed {
            Allowed::Range(range) => range.to_string(),
            Allowed::Above {
                parameter,
                value,
                unit,
            } => format!("> {} = {value} {unit}", name(parameter)),
        };
        format!(
            "parameter {} = {} is not allowed: it must be {allowed}",
            name(self.parameter),
            self.value
        )
    }
}

impl fmt::Display for ParamError {
    /// The message with the field names of [`Params`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(|field| field))
    }
}

impl std::error::Error for ParamError {}

fn check(
    parameter: &'static str,
    value: f64,
    ok: bool,
    allowed: impl Into<Allowed>,
) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError {
            parameter,
            value,
            allowed: allowed.into(),
        })
    }
}

/// `above!(p.field, unit)`: greater than parameter `p.field` (in `unit`).
macro_rules! above {
    ($p:ident . $field:ident, $unit:expr) => {
        Allowed::Above {
            parameter: stringify!($field),
            value: ParamType::value($p.$field).as_f64(),
            unit: $unit,
        }
    };
}

/// `check!(p.field, ok, allowed)`: refuse `p.field` unless it is finite and `ok`, naming the
/// field from the field itself (a misspelt name does not compile).
macro_rules! check {
    ($p:ident . $field:ident, $ok:expr, $allowed:expr) => {
        check(
            stringify!($field),
            ParamType::value($p.$field).as_f64(),
            $ok,
            $allowed,
        )
    };
}

impl Params {
    /// Reject non-finite or physically meaningless values, naming the parameter and the range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let p = self;
        check!(p.mass, p.mass > 0.0, "> 0 kg")?;
        check!(p.initial_velocity, true, "finite")?;
        check!(
            p.start_position,
            p.start_position <= 0.0,
            "<= 0 m (the car starts at or above the door)"
        )?;
        check!(
            p.shaft_angle_deg,
            (0.0..90.0).contains(&p.shaft_angle_deg),
            "in [0, 90) deg"
        )?;
        check!(p.travel_resistance, p.travel_resistance >= 0.0, ">= 0")?;
        check!(p.gravity, p.gravity > 0.0, "> 0 m/s2")?;
        check!(p.door_mass, p.door_mass >= 0.0, ">= 0 kg")?;
        check!(p.absorber_count, p.absorber_count >= 1, ">= 1")?;
        check!(p.roller_radius, p.roller_radius > 0.0, "> 0 m")?;
        check!(p.roller_inertia, p.roller_inertia > 0.0, "> 0 kg.m2")?;
        check!(p.friction_surfaces, p.friction_surfaces >= 1, ">= 1")?;
        check!(
            p.friction_coefficient,
            p.friction_coefficient >= 0.0,
            ">= 0"
        )?;
        check!(
            p.static_friction_ratio,
            p.static_friction_ratio >= 1.0,
            ">= 1 (static friction is not below kinetic friction)"
        )?;
        check!(p.friction_radius, p.friction_radius > 0.0, "> 0 m")?;
        check!(p.spring_preload, p.spring_preload >= 0.0, ">= 0 N")?;
        check!(p.heat_capacity, p.heat_capacity > 0.0, "> 0 J/K")?;
        check!(
            p.ambient_temperature,
            p.ambient_temperature >= 0.0,
            ">= 0 K"
        )?;
        check!(p.friction_fade, p.friction_fade >= 0.0, ">= 0 1/K")?;
        check!(p.rope_preload, p.rope_preload >= 0.0, ">= 0 N")?;
        check!(
            p.rope_axial_stiffness,
            p.rope_axial_stiffness > 0.0,
            "> 0 N"
        )?;
        check!(p.rope_free_length, p.rope_free_length > 0.0, "> 0 m")?;
        check!(p.rope_damping, p.rope_damping >= 0.0, ">= 0 N.s/m")?;
        check!(
            p.rope_linear_density,
            p.rope_linear_density >= 0.0,
            ">= 0 kg/m"
        )?;
        check!(p.rope_reserve, p.rope_reserve >= 0.0, ">= 0 m")?;
        check!(
            p.rope_breaking_force,
            p.rope_breaking_force > p.rope_preload,
            above!(p.rope_preload, "N")
        )?;
        Ok(())
    }

    /// Shaft angle α in radians.
    pub fn shaft_angle(&self) -> f64 {
        self.shaft_angle_deg.to_radians()
    }
    /// Number N of absorbers as a float.
    pub fn n(&self) -> f64 {
        self.absorber_count as f64
    }
    /// Mass of car and door after the impact, M = m + m_d \[kg\].
    pub fn combined_mass(&self) -> f64 {
        self.mass + self.door_mass
    }
    /// Net slope factor s_e = sin α − f cos α.
    pub fn slope_factor(&self) -> f64 {
        let a = self.shaft_angle();
        math::sin(a) - self.travel_resistance * math::cos(a)
    }
    /// Kinetic braking force of one absorber at the rope, F_k = n μk F_p r_f / r \[N\].
    pub fn braking_force(&self) -> f64 {
        self.friction_surfaces as f64
            * self.friction_coefficient
            * self.spring_preload
            * self.friction_radius
            / self.roller_radius
    }
    /// Break-away force of one absorber, F_s = (μs/μk) F_k \[N\].
    pub fn breakaway_force(&self) -> f64 {
        self.static_friction_ratio * self.braking_force()
    }
    /// Initial span stiffness k0 = EA / l0 \[N/m\].
    pub fn rope_stiffness(&self) -> f64 {
        self.rope_axial_stiffness / self.rope_free_length
    }
    /// Unstretched offset e0 = T0 l0 / EA \[m\]: the rope tension at x = p = 0 is exactly T0.
    pub fn rope_offset(&self) -> f64 {
        self.rope_preload * self.rope_free_length / self.rope_axial_stiffness
    }
    /// Net downhill drive on car and door, M g s_e \[N\].
    pub fn gravity_drive(&self) -> f64 {
        self.combined_mass() * self.gravity * self.slope_factor()
    }
    /// Velocity of car and door just after a plastic impact at `v_before` (momentum kept).
    pub fn velocity_after_impact(&self, v_before: f64) -> f64 {
        self.mass * v_before / self.combined_mass()
    }

    /// Closed-form braking distance for start_position = 0 and no external force
    /// (MODEL.md): S ≈ [½ M v1² λ + N (F_k − T0)² / (2 k0)] / (N F_k − M g s_e),
    /// v1 = m v0 / M, λ = M / (M + N (J/r² + ρ l0 / 3)). Infinite when N F_k <= M g s_e.
    pub fn estimated_braking_distance(&self) -> f64 {
        let m_total = self.combined_mass();
        let n = self.n();
        let fk = self.braking_force();
        let net = n * fk - self.gravity_drive();
        if net <= 0.0 {
            return f64::INFINITY;
        }
        let v1 = self.velocity_after_impact(self.initial_velocity);
        let roller_mass = self.roller_inertia / (self.roller_radius * self.roller_radius);
        let lambda = m_total
            / (m_total
                + n * (roller_mass + self.rope_linear_density * self.rope_free_length / 3.0));
        let stretch = (fk - self.rope_preload).max(0.0);
        (0.5 * m_total * v1 * v1 * lambda + n * stretch * stretch / (2.0 * self.rope_stiffness()))
            / net
    }

    /// Door-arrival velocity of a car released from rest `run_up` metres above the door with no
    /// external force: v = sqrt(2 g L s_e) (0 when the track resistance holds it).
    pub fn run_up_velocity(&self, run_up: f64) -> f64 {
        (2.0 * self.gravity * run_up * self.slope_factor())
            .max(0.0)
            .sqrt()
    }
}

/// The two modes of the linearised braking system M q'' + K q = F with q = (x, p) and the rope
/// mass neglected: M = diag(M, N J / r²), K = N k [[1, −1], [−1, 1]].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes {
    /// Angular frequencies ω \[rad/s\], ascending (the first is the rigid braking mode, 0).
    pub omega: [f64; 2],
    /// Mode shapes (columns), mass-normalised: Φᵀ M Φ = I.
    pub shapes: [[f64; 2]; 2],
    /// The stuck-roller frequency, ω² = N k / M \[rad/s\].
    pub omega_stuck: f64,
}

/// Modal analysis at span stiffness `k` (per rope) through nalgebra's symmetric eigensolver.
pub fn modal_analysis(p: &Params, k: f64) -> Modes {
    use nalgebra::{Matrix2, SymmetricEigen};
    let n = p.n();
    let m1 = p.combined_mass();
    let m2 = n * p.roller_inertia / (p.roller_radius * p.roller_radius);
    let stiff = Matrix2::new(n * k, -n * k, -n * k, n * k);
    // Symmetric form M^-1/2 K M^-1/2 has the same eigenvalues ω².
    let s = Matrix2::new(1.0 / m1.sqrt(), 0.0, 0.0, 1.0 / m2.sqrt());
    let eig = SymmetricEigen::new(s * stiff * s);
    let mut order = [0usize, 1];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let mut omega = [0.0; 2];
    let mut shapes = [[0.0; 2]; 2];
    for (col, &i) in order.iter().enumerate() {
        omega[col] = eig.eigenvalues[i].max(0.0).sqrt();
        let phi = s * eig.eigenvectors.column(i);
        shapes[0][col] = phi[0];
        shapes[1][col] = phi[1];
    }
    Modes {
        omega,
        shapes,
        omega_stuck: (n * k / m1).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_give_the_braking_forces_of_model_md() {
        let p = Params::default();
        p.validate().unwrap();
        assert!((p.braking_force() - 14_220.0).abs() < 0.5);
        assert!((p.breakaway_force() - 17_064.0).abs() < 0.5);
        assert!((p.rope_stiffness() - 850_000.0).abs() < 1e-6);
        // tension at x = p = 0 is exactly T0
        assert!((p.rope_stiffness() * p.rope_offset() - p.rope_preload).abs() < 1e-9);
    }

    #[test]
    fn invalid_values_are_named() {
        let cases: Vec<(Params, &str)> = vec![
            (
                Params {
                    mass: 0.0,
                    ..Params::default()
                },
                "mass",
            ),
            (
                Params {
                    mass: f64::NAN,
                    ..Params::default()
                },
                "mass",
            ),
            (
                Params {
                    shaft_angle_deg: 90.0,
                    ..Params::default()
                },
                "shaft_angle_deg",
            ),
            (
                Params {
                    shaft_angle_deg: -1.0,
                    ..Params::default()
                },
                "shaft_angle_deg",
            ),
            (
                Params {
                    travel_resistance: -0.1,
                    ..Params::default()
                },
                "travel_resistance",
            ),
            (
                Params {
                    static_friction_ratio: 0.9,
                    ..Params::default()
                },
                "static_friction_ratio",
            ),
            (
                Params {
                    roller_radius: 0.0,
                    ..Params::default()
                },
                "roller_radius",
            ),
            (
                Params {
                    friction_radius: 0.0,
                    ..Params::default()
                },
                "friction_radius",
            ),
            (
                Params {
                    absorber_count: 0,
                    ..Params::default()
                },
                "absorber_count",
            ),
            (
                Params {
                    rope_damping: f64::INFINITY,
                    ..Params::default()
                },
                "rope_damping",
            ),
            (
                Params {
                    start_position: 1.0,
                    ..Params::default()
                },
                "start_position",
            ),
            (
                Params {
                    rope_breaking_force: 500.0,
                    ..Params::default()
                },
                "rope_breaking_force",
            ),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err();
            assert_eq!(e.parameter, name, "{e}");
            assert!(e.to_string().contains(name) && e.to_string().contains("must be"));
        }
    }

    #[test]
    fn estimated_distance_is_infinite_when_the_absorbers_cannot_hold() {
        let p = Params {
            shaft_angle_deg: 60.0,
            mass: 5000.0,
            ..Params::default()
        };
        assert!(p.n() * p.braking_force() <= p.gravity_drive());
        assert!(p.estimated_braking_distance().is_infinite());
        let q = Params {
            mass: 5000.0,
            initial_velocity: 7.0,
            ..Params::default()
        };
        let s = q.estimated_braking_distance();
        assert!((s - 9.8).abs() < 0.1, "{s}");
    }

    #[test]
    fn modal_frequencies_match_the_closed_forms() {
        for p in [
            Params::default(),
            Params {
                mass: 1000.0,
                absorber_count: 4,
                roller_inertia: 0.7,
                ..Params::default()
            },
        ] {
            let k = p.rope_stiffness();
            let modes = modal_analysis(&p, k);
            let n = p.n();
            let m = p.combined_mass();
            let r = p.roller_radius;
            let closed = (n * k * (1.0 / m + r * r / (n * p.roller_inertia))).sqrt();
            assert!(
                modes.omega[0].abs() < 1e-6 * closed,
                "rigid mode {}",
                modes.omega[0]
            );
            assert!((modes.omega[1] - closed).abs() < 1e-10 * closed);
            assert!((modes.omega_stuck - (n * k / m).sqrt()).abs() < 1e-12);
            // rigid mode moves car and roller together: equal components
            let (a, b) = (modes.shapes[0][0], modes.shapes[1][0]);
            assert!((a - b).abs() < 1e-9 * a.abs().max(b.abs()));
            // mass-normalised: phi^T M phi = 1 for the flexible mode
            let m2 = n * p.roller_inertia / (r * r);
            let (c, d) = (modes.shapes[0][1], modes.shapes[1][1]);
            assert!((m * c * c + m2 * d * d - 1.0).abs() < 1e-9);
        }
    }
}
