//! The reference EMA's right-hand side written by hand as one flat function.
//!
//! [`MonolithicEma`] evaluates exactly the equations of the model spec (section 3) over the
//! same 14-state layout as [`ema_system::Actuator`] (see [`STATE_NAMES`]), but with
//! no blocks, no ports and no traits in the way: every parameter is pre-computed into a plain
//! `f64` field at construction and one function computes all fourteen derivatives. It is the
//! floor that the block-assembled `Actuator` is measured against.
//!
//! It is kept honest: the same dead-zone contact with its no-pull clamp, the same
//! Coulomb/Stribeck/load-dependent friction with `tanh` regularisation, the same
//! four-quadrant gear blend, the same clamping anti-windup of both integrators, the same force
//! feedback, velocity feed-forward and position-sensor selection, and the same command
//! handling ([`Command::value_and_rate`]).
//!
//! Every floating-point operation is done in the same order as in the blocks. That matters
//! more than it looks: the contact deflection `δ = xh + r·θm − xn` is a micrometre-sized
//! difference of positions that reach 75 mm, so computing `r·θm` as `r·θm` instead of the
//! blocks' `(l/2π)·(θm/N)` changes `δ` by a few ulp of 75 mm, i.e. up to ~1e-11 of `δ` itself,
//! and the derivatives would then agree only to ~1e-11 rather than to rounding. The only
//! shortcut taken is the one that is exact: `tanh(ωm/ε)`, which the friction and the gear
//! both need, is computed once.

use ema_control::PositionSensor;
use ema_solver::system::OdeSystem;
use ema_system::{Command, EmaError, EmaParameters};

/// Number of states of the reference EMA.
pub const STATE_COUNT: usize = 14;

/// The oracle's own state layout, written out by hand: the declared model must allocate the
/// same (the cross-check compares the names).
pub const STATE_NAMES: [&str; STATE_COUNT] = [
    "motor_current",
    "motor_angle",
    "motor_speed",
    "housing_position",
    "housing_velocity",
    "nut_position",
    "nut_velocity",
    "rod_position",
    "rod_velocity",
    "surface_position",
    "surface_velocity",
    "speed_integrator",
    "current_integrator",
    "filtered_force",
];

/// Indices into [`STATE_NAMES`] that the bench's metrics read.
pub mod layout {
    /// Motor current.
    pub const CURRENT: usize = 0;
    /// Motor speed.
    pub const MOTOR_SPEED: usize = 2;
    /// Rod position.
    pub const ROD_POSITION: usize = 7;
    /// Surface position.
    pub const SURFACE_POSITION: usize = 9;
}

/// The reference EMA as one flat right-hand side; a drop-in [`OdeSystem`] twin of
/// [`ema_system::Actuator`] (with its default clearance contact model).
#[derive(Debug, Clone)]
pub struct MonolithicEma {
    command: Command,
    // Motor.
    resistance: f64,
    inductance: f64,
    back_emf_constant: f64,
    torque_constant: f64,
    rotor_inertia: f64,
    viscous_friction: f64,
    // Gear and screw.
    gear_ratio: f64,
    gear_efficiency: f64,
    /// Nut travel per screw radian, l/2π, m/rad.
    travel_per_screw_radian: f64,
    /// Nut travel per motor radian, r = l/(2π N), m/rad (the resolver's scale).
    travel_per_motor_radian: f64,
    // Contact and friction.
    contact_stiffness: f64,
    contact_damping: f64,
    half_gap: f64,
    coulomb_torque: f64,
    stribeck_torque: f64,
    stribeck_speed: f64,
    load_friction_c: f64,
    load_friction_d: f64,
    sign_regularization_speed: f64,
    // Structure.
    housing_mass: f64,
    nut_mass: f64,
    rod_mass: f64,
    surface_mass: f64,
    anchorage_stiffness: f64,
    anchorage_damping: f64,
    nut_rod_stiffness: f64,
    nut_rod_damping: f64,
    transmission_stiffness: f64,
    transmission_damping: f64,
    aero_stiffness: f64,
    external_force: f64,
    // Controller.
    position_gain: f64,
    speed_kp: f64,
    speed_ki: f64,
    current_kp: f64,
    current_ki: f64,
    voltage_limit: f64,
    current_limit: f64,
    lvdt_feedback: bool,
    velocity_feedforward: bool,
    force_feedback: bool,
    /// Current per newton of filtered force, r/(η·Kt), A/N.
    force_to_current: f64,
    /// 2π·f_F, rad/s.
    force_filter_angular_frequency: f64,
}

impl MonolithicEma {
    /// Pre-computes every parameter of validated `parameters`; the system follows `command`.
    ///
    /// # Errors
    /// [`EmaError`] when the parameters do not validate (the same check as
    /// [`ema_system::Actuator::new`]).
    pub fn new(parameters: &EmaParameters, command: Command) -> Result<Self, EmaError> {
        parameters.validate()?;
        let p = parameters;
        let r = p.travel_per_motor_radian();
        Ok(Self {
            command,
            resistance: p.motor.resistance,
            inductance: p.motor.inductance,
            back_emf_constant: p.motor.back_emf_constant,
            torque_constant: p.motor.torque_constant,
            rotor_inertia: p.motor.rotor_inertia,
            viscous_friction: p.motor.viscous_friction,
            gear_ratio: p.gear.ratio,
            gear_efficiency: p.gear.efficiency,
            travel_per_screw_radian: p.prsm.lead / core::f64::consts::TAU,
            travel_per_motor_radian: r,
            contact_stiffness: p.prsm.contact_stiffness,
            contact_damping: p.prsm.contact_damping,
            half_gap: (0.5 * p.prsm.clearance).max(0.0),
            coulomb_torque: p.prsm.coulomb_torque,
            stribeck_torque: p.prsm.stribeck_torque,
            stribeck_speed: p.prsm.stribeck_speed,
            load_friction_c: p.prsm.load_friction_c,
            load_friction_d: p.prsm.load_friction_d,
            sign_regularization_speed: p.prsm.sign_regularization_speed,
            housing_mass: p.structure.housing_mass,
            nut_mass: p.structure.nut_mass,
            rod_mass: p.structure.rod_mass,
            surface_mass: p.structure.surface_mass(),
            anchorage_stiffness: p.structure.anchorage_stiffness,
            anchorage_damping: p.structure.anchorage_damping,
            nut_rod_stiffness: p.structure.nut_rod_stiffness,
            nut_rod_damping: p.structure.nut_rod_damping,
            transmission_stiffness: p.structure.transmission_stiffness,
            transmission_damping: p.structure.transmission_damping,
            aero_stiffness: p.structure.aero_stiffness,
            external_force: p.load.external_force,
            position_gain: p.controller.position_gain,
            speed_kp: p.controller.speed_kp,
            speed_ki: p.controller.speed_ki,
            current_kp: p.controller.current_kp,
            current_ki: p.controller.current_ki,
            voltage_limit: p.controller.voltage_limit,
            current_limit: p.controller.current_limit,
            lvdt_feedback: p.controller.position_sensor == PositionSensor::Lvdt,
            velocity_feedforward: p.controller.velocity_feedforward,
            force_feedback: p.controller.force_feedback,
            force_to_current: r / (p.gear.efficiency * p.motor.torque_constant),
            force_filter_angular_frequency: p.controller.force_filter_angular_frequency(),
        })
    }

    /// The command it follows.
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// The initial state: everything at rest at zero.
    pub fn initial_state(&self) -> [f64; STATE_COUNT] {
        [0.0; STATE_COUNT]
    }

    /// `dx/dt` at `time` for the 14 states `x` (the command is read from [`Self::command`]).
    #[inline]
    pub fn derivatives(&self, time: f64, x: &[f64; STATE_COUNT], dx: &mut [f64; STATE_COUNT]) {
        let (position_command, command_rate) = self.command.value_and_rate(time);
        let [
            current,
            angle,
            speed,
            xh,
            vh,
            xn,
            vn,
            xr,
            vr,
            xs,
            vs,
            zv,
            zi,
            zf,
        ] = *x;

        // Contact through the clearance: δ = xh + (l/2π)(θm/N) − xn, in the blocks' order.
        let delta = xh + self.travel_per_screw_radian * (angle / self.gear_ratio) - xn;
        let delta_rate = vh + self.travel_per_screw_radian * (speed / self.gear_ratio) - vn;
        let alpha = self.half_gap;
        let contact_force = if delta > alpha {
            (self.contact_stiffness * (delta - alpha) + self.contact_damping * delta_rate).max(0.0)
        } else if delta < -alpha {
            (self.contact_stiffness * (delta + alpha) + self.contact_damping * delta_rate).min(0.0)
        } else {
            0.0
        };

        // Spring-dampers and the hinge load.
        let nut_rod_force = self.nut_rod_stiffness * (xn - xr) + self.nut_rod_damping * (vn - vr);
        let transmission_force =
            self.transmission_stiffness * (xr - xs) + self.transmission_damping * (vr - vs);
        let anchorage_force = self.anchorage_stiffness * xh + self.anchorage_damping * vh;
        let aerodynamic_force = self.aero_stiffness * xs + self.external_force;

        // Screw torque, friction and gear (one tanh for both regularised speed signs).
        let screw_torque = self.travel_per_screw_radian * contact_force;
        let speed_sign = (speed / self.sign_regularization_speed).tanh();
        let bracket = self.coulomb_torque
            + self.stribeck_torque * (-(speed / self.stribeck_speed).abs()).exp()
            + screw_torque.abs()
                * (self.load_friction_c
                    + self.load_friction_d * (strict_sign(screw_torque) * speed_sign));
        let friction_torque = bracket * speed_sign;
        let screw_demand = screw_torque + friction_torque;
        let s = strict_sign(screw_demand) * speed_sign;
        let eta = self.gear_efficiency;
        let motor_load_torque =
            screw_demand / self.gear_ratio * (0.5 * (1.0 + s) / eta + 0.5 * (1.0 - s) * eta);

        // Position loop.
        let measured = if self.lvdt_feedback {
            xr - xh
        } else {
            self.travel_per_motor_radian * angle
        };
        let mut speed_demand = self.position_gain * (position_command - measured);
        if self.velocity_feedforward {
            speed_demand += command_rate / self.travel_per_motor_radian;
        }

        // Speed loop → current demand, clamping anti-windup.
        let speed_error = speed_demand - speed;
        let mut current_pre = self.speed_kp * speed_error + zv;
        if self.force_feedback {
            current_pre += zf * self.force_to_current;
        }
        let imax = self.current_limit;
        let current_demand = current_pre.clamp(-imax, imax);
        let zv_rate = self.speed_ki * speed_error;
        let zv_rate =
            if (current_pre > imax && zv_rate > 0.0) || (current_pre < -imax && zv_rate < 0.0) {
                0.0
            } else {
                zv_rate
            };

        // Current loop → voltage, clamping anti-windup.
        let current_error = current_demand - current;
        let voltage_pre = self.current_kp * current_error + zi;
        let vmax = self.voltage_limit;
        let voltage = voltage_pre.clamp(-vmax, vmax);
        let zi_rate = self.current_ki * current_error;
        let zi_rate =
            if (voltage_pre > vmax && zi_rate > 0.0) || (voltage_pre < -vmax && zi_rate < 0.0) {
                0.0
            } else {
                zi_rate
            };

        // Force filter.
        let zf_rate = if self.force_feedback {
            (transmission_force - zf) * self.force_filter_angular_frequency
        } else {
            0.0
        };

        *dx = [
            (voltage - self.resistance * current - self.back_emf_constant * speed)
                / self.inductance,
            speed,
            (self.torque_constant * current - self.viscous_friction * speed - motor_load_torque)
                / self.rotor_inertia,
            vh,
            (-anchorage_force - contact_force) / self.housing_mass,
            vn,
            (contact_force - nut_rod_force) / self.nut_mass,
            vr,
            (nut_rod_force - transmission_force) / self.rod_mass,
            vs,
            (transmission_force - aerodynamic_force) / self.surface_mass,
            zv_rate,
            zi_rate,
            zf_rate,
        ];
    }
}

impl MonolithicEma {
    /// The product `J·v` of the Jacobian `∂f/∂x` at `(time, x)` with `v`, written by hand from
    /// [`Self::derivatives`] line by line (each branch, clamp and sign differentiated as the
    /// branch taken at `x`): what a user gives a solver that asks for Jacobian–vector
    /// products. Checked against central differences in the tests.
    pub fn jacobian_vector(
        &self,
        time: f64,
        x: &[f64; STATE_COUNT],
        v: &[f64; STATE_COUNT],
        jv: &mut [f64; STATE_COUNT],
    ) {
        let (position_command, _) = self.command.value_and_rate(time);
        let [
            current,
            angle,
            speed,
            xh,
            vh,
            xn,
            vn,
            xr,
            vr,
            xs,
            vs,
            zv,
            zi,
            zf,
        ] = *x;
        let [
            d_current,
            d_angle,
            d_speed,
            d_xh,
            d_vh,
            d_xn,
            d_vn,
            d_xr,
            d_vr,
            d_xs,
            d_vs,
            d_zv,
            d_zi,
            d_zf,
        ] = *v;
        let l = self.travel_per_screw_radian;
        let n = self.gear_ratio;

        let delta = xh + l * (angle / n) - xn;
        let delta_rate = vh + l * (speed / n) - vn;
        let d_delta = d_xh + l * (d_angle / n) - d_xn;
        let d_delta_rate = d_vh + l * (d_speed / n) - d_vn;
        let alpha = self.half_gap;
        let (contact_force, d_contact) = {
            let pushing = |gap: f64| {
                let raw = self.contact_stiffness * gap + self.contact_damping * delta_rate;
                let d_raw = self.contact_stiffness * d_delta + self.contact_damping * d_delta_rate;
                (raw, d_raw)
            };
            if delta > alpha {
                let (raw, d_raw) = pushing(delta - alpha);
                if raw > 0.0 { (raw, d_raw) } else { (0.0, 0.0) }
            } else if delta < -alpha {
                let (raw, d_raw) = pushing(delta + alpha);
                if raw < 0.0 { (raw, d_raw) } else { (0.0, 0.0) }
            } else {
                (0.0, 0.0)
            }
        };

        let d_nut_rod =
            self.nut_rod_stiffness * (d_xn - d_xr) + self.nut_rod_damping * (d_vn - d_vr);
        let transmission_force =
            self.transmission_stiffness * (xr - xs) + self.transmission_damping * (vr - vs);
        let d_transmission =
            self.transmission_stiffness * (d_xr - d_xs) + self.transmission_damping * (d_vr - d_vs);
        let d_anchorage = self.anchorage_stiffness * d_xh + self.anchorage_damping * d_vh;
        let d_aerodynamic = self.aero_stiffness * d_xs;

        let screw_torque = l * contact_force;
        let d_screw = l * d_contact;
        let speed_sign = (speed / self.sign_regularization_speed).tanh();
        let d_sign = (1.0 - speed_sign * speed_sign) / self.sign_regularization_speed * d_speed;
        let decay = (-(speed / self.stribeck_speed).abs()).exp();
        let d_decay = -decay * strict_sign(speed) / self.stribeck_speed * d_speed;
        let screw_sign = strict_sign(screw_torque);
        let load = self.load_friction_c + self.load_friction_d * (screw_sign * speed_sign);
        let bracket =
            self.coulomb_torque + self.stribeck_torque * decay + screw_torque.abs() * load;
        let d_bracket = self.stribeck_torque * d_decay
            + screw_sign * d_screw * load
            + screw_torque.abs() * self.load_friction_d * screw_sign * d_sign;
        let friction_torque = bracket * speed_sign;
        let d_friction = d_bracket * speed_sign + bracket * d_sign;
        let screw_demand = screw_torque + friction_torque;
        let d_demand = d_screw + d_friction;
        let demand_sign = strict_sign(screw_demand);
        let s = demand_sign * speed_sign;
        let d_s = demand_sign * d_sign;
        let eta = self.gear_efficiency;
        let blend = 0.5 * (1.0 + s) / eta + 0.5 * (1.0 - s) * eta;
        let d_blend = 0.5 * (1.0 / eta - eta) * d_s;
        let d_motor_load = d_demand / n * blend + screw_demand / n * d_blend;

        let (measured, d_measured) = if self.lvdt_feedback {
            (xr - xh, d_xr - d_xh)
        } else {
            (
                self.travel_per_motor_radian * angle,
                self.travel_per_motor_radian * d_angle,
            )
        };
        let mut speed_demand = self.position_gain * (position_command - measured);
        if self.velocity_feedforward {
            speed_demand += self.command.value_and_rate(time).1 / self.travel_per_motor_radian;
        }
        let d_speed_demand = -self.position_gain * d_measured;

        let speed_error = speed_demand - speed;
        let d_speed_error = d_speed_demand - d_speed;
        let mut current_pre = self.speed_kp * speed_error + zv;
        let mut d_current_pre = self.speed_kp * d_speed_error + d_zv;
        if self.force_feedback {
            current_pre += zf * self.force_to_current;
            d_current_pre += d_zf * self.force_to_current;
        }
        let imax = self.current_limit;
        let current_demand = current_pre.clamp(-imax, imax);
        let d_current_demand = if current_pre > imax || current_pre < -imax {
            0.0
        } else {
            d_current_pre
        };
        let zv_rate = self.speed_ki * speed_error;
        let d_zv_rate =
            if (current_pre > imax && zv_rate > 0.0) || (current_pre < -imax && zv_rate < 0.0) {
                0.0
            } else {
                self.speed_ki * d_speed_error
            };

        let current_error = current_demand - current;
        let d_current_error = d_current_demand - d_current;
        let voltage_pre = self.current_kp * current_error + zi;
        let d_voltage_pre = self.current_kp * d_current_error + d_zi;
        let vmax = self.voltage_limit;
        let d_voltage = if voltage_pre > vmax || voltage_pre < -vmax {
            0.0
        } else {
            d_voltage_pre
        };
        let zi_rate = self.current_ki * current_error;
        let d_zi_rate =
            if (voltage_pre > vmax && zi_rate > 0.0) || (voltage_pre < -vmax && zi_rate < 0.0) {
                0.0
            } else {
                self.current_ki * d_current_error
            };
        let d_zf_rate = if self.force_feedback {
            (d_transmission - d_zf) * self.force_filter_angular_frequency
        } else {
            0.0
        };
        // Read so that the unused value of the filter input is not a warning when it is off.
        let _ = transmission_force;

        *jv = [
            (d_voltage - self.resistance * d_current - self.back_emf_constant * d_speed)
                / self.inductance,
            d_speed,
            (self.torque_constant * d_current - self.viscous_friction * d_speed - d_motor_load)
                / self.rotor_inertia,
            d_vh,
            (-d_anchorage - d_contact) / self.housing_mass,
            d_vn,
            (d_contact - d_nut_rod) / self.nut_mass,
            d_vr,
            (d_nut_rod - d_transmission) / self.rod_mass,
            d_vs,
            (d_transmission - d_aerodynamic) / self.surface_mass,
            d_zv_rate,
            d_zi_rate,
            d_zf_rate,
        ];
    }
}

/// The strict sign with `sign(0) = 0` (as the spec's `sign(Tsc)`).
#[inline]
fn strict_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl OdeSystem for MonolithicEma {
    fn dimension(&self) -> usize {
        STATE_COUNT
    }

    fn state_names(&self) -> &[&'static str] {
        &STATE_NAMES
    }

    /// Writes `f(t, x)`; slices of another length than 14 get NaN derivatives (which a solver
    /// reports as a non-finite state) rather than a panic.
    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        match (
            <&[f64; STATE_COUNT]>::try_from(state),
            <&mut [f64; STATE_COUNT]>::try_from(&mut *derivative),
        ) {
            (Ok(x), Ok(dx)) => self.derivatives(time, x, dx),
            _ => derivative.fill(f64::NAN),
        }
    }

    /// The hand-written analytic Jacobian ([`MonolithicEma::jacobian_vector`] on each unit
    /// vector), row-major; `false` for slices of another size.
    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let (Ok(x), true) = (
            <&[f64; STATE_COUNT]>::try_from(state),
            out.len() == STATE_COUNT * STATE_COUNT,
        ) else {
            return false;
        };
        let mut unit = [0.0; STATE_COUNT];
        let mut column = [0.0; STATE_COUNT];
        for j in 0..STATE_COUNT {
            unit[j] = 1.0;
            self.jacobian_vector(time, x, &unit, &mut column);
            unit[j] = 0.0;
            for (i, &value) in column.iter().enumerate() {
                out[i * STATE_COUNT + j] = value;
            }
        }
        true
    }
}
