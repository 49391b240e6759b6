//! A plain run's metrics as the commands print them in text (their JSON is the library's
//! [`ema_system::documents::RunSummary`]).

use ema_system::sanity::relative_error_undefined_reason;
use ema_system::{Metrics, RunReport, Scenario};

fn optional(value: Option<f64>, scale: f64, unit: &str) -> String {
    value.map_or_else(
        || "not reached".to_owned(),
        |v| format!("{:.4} {unit}", v * scale),
    )
}

pub(crate) fn report_text(scenario: Scenario, report: &RunReport) -> String {
    let mut text = format!("scenario {scenario}\n");
    match report.metrics {
        Metrics::Step(m) => {
            text += &format!("  overshoot            {:.3} %\n", m.overshoot_percent);
            text += &format!(
                "  residual p2p         {:.4} µm (1.5–2.0 s)\n",
                m.residual_p2p_m * 1e6
            );
            text += &format!(
                "  rise time (10–90 %)  {}\n",
                optional(m.rise_time_s, 1e3, "ms")
            );
            text += &format!(
                "  settling time (5 %)  {}\n",
                optional(m.settling_time_s, 1e3, "ms")
            );
        }
        Metrics::Profile(m) => {
            text += &format!("  max error            {:.4} mm\n", m.max_error_m * 1e3);
            text += &match relative_error_undefined_reason(&report.metrics) {
                Some(reason) => format!("  relative error       undefined: {reason}\n"),
                None => format!("  relative error       {:.3} %\n", m.relative_error * 100.0),
            };
            text += &format!("  RMS error            {:.4} mm\n", m.rms_error_m * 1e3);
            text += &format!("  peak current         {:.2} A\n", m.peak_current_a);
            text += &format!(
                "  peak speed           {:.1} rad/s ({:.0} rpm)\n",
                m.peak_speed_rad_s,
                m.peak_speed_rad_s * 60.0 / std::f64::consts::TAU
            );
        }
    }
    let s = report.statistics;
    text += &format!(
        "  solver               {} steps ({} rejected), {} rhs evaluations, {:.3} s wall\n",
        s.accepted_steps, s.rejected_steps, s.rhs_evaluations, report.wall_time_s
    );
    text
}
