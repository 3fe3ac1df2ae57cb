//! The paper's reported numbers (its text; MODEL.md §10) and the side-by-side table of
//! `drilltwin simulate` ([`table`]): metric | paper | drilltwin, per BHA.

use super::analysis::{BhaSummary, FrequencyPeak};
use crate::config_file::Bha;

/// The paper's reported numbers (its text; MODEL.md §10).
pub mod numbers {
    /// Conventional: bit speed 0 – 244.2 rpm.
    pub const CONV_BIT_RPM: (f64, f64) = (0.0, 244.2);
    /// Conventional bit axial force, kN.
    pub const CONV_WOB_KN: (f64, f64) = (139.2, 146.5);
    /// Composite bit axial force, kN.
    pub const COMP_WOB_KN: (f64, f64) = (170.0, 200.9);
    /// Conventional wellhead torque, kN·m.
    pub const CONV_SURF_TORQUE_KNM: (f64, f64) = (11.3, 25.5);
    /// Composite wellhead torque, kN·m.
    pub const COMP_SURF_TORQUE_KNM: (f64, f64) = (14.8, 15.6);
    /// Bit torque "amplitude", kN·m (conventional, composite).
    pub const BIT_TORQUE_AMPLITUDE_KNM: (f64, f64) = (11.9, 4.9);
    /// First stick, conventional, s.
    pub const CONV_FIRST_STICK_S: f64 = 23.0;
}

fn range(r: (f64, f64)) -> String {
    format!("{:.1} – {:.1}", r.0, r.1)
}

/// The side-by-side table: metric | paper conventional | drilltwin conventional | paper composite |
/// drilltwin composite, from the summary of each BHA that was run.
pub fn table(runs: &[(Bha, &BhaSummary)]) -> String {
    let find = |b: Bha| runs.iter().find(|r| r.0 == b).map(|r| r.1);
    let conv = find(Bha::Conventional);
    let comp = find(Bha::Composite);
    let f = |s: Option<&BhaSummary>, g: &dyn Fn(&BhaSummary) -> String| {
        s.map(g).unwrap_or_else(|| "(not run)".into())
    };
    let mut lines: Vec<[String; 5]> = Vec::new();
    let mut add = |m: &str, pc: String, dc: String, pk: String, dk: String| {
        lines.push([m.into(), pc, dc, pk, dk])
    };
    add(
        "bit speed min – max, rpm",
        range(numbers::CONV_BIT_RPM),
        f(conv, &|s| range((s.bit_rpm_min, s.bit_rpm_max))),
        "≈ wellhead, settles".into(),
        f(comp, &|s| range((s.bit_rpm_min, s.bit_rpm_max))),
    );
    add(
        "bit speed mean, rpm",
        "–".into(),
        f(conv, &|s| format!("{:.1}", s.bit_rpm_mean)),
        "–".into(),
        f(comp, &|s| format!("{:.1}", s.bit_rpm_mean)),
    );
    add(
        "bit axial force min – max, kN",
        range(numbers::CONV_WOB_KN),
        f(conv, &|s| range((s.wob_min_kn, s.wob_max_kn))),
        range(numbers::COMP_WOB_KN),
        f(comp, &|s| range((s.wob_min_kn, s.wob_max_kn))),
    );
    add(
        "wellhead torque min – max, kN·m",
        range(numbers::CONV_SURF_TORQUE_KNM),
        f(conv, &|s| {
            range((s.surface_torque_min_knm, s.surface_torque_max_knm))
        }),
        range(numbers::COMP_SURF_TORQUE_KNM),
        f(comp, &|s| {
            range((s.surface_torque_min_knm, s.surface_torque_max_knm))
        }),
    );
    add(
        "bit torque amplitude (max−min)/2 [p-p], kN·m",
        format!("{:.1}", numbers::BIT_TORQUE_AMPLITUDE_KNM.0),
        f(conv, &|s| {
            format!(
                "{:.2} [{:.2}]",
                s.bit_torque_amplitude_knm, s.bit_torque_peak_to_peak_knm
            )
        }),
        format!("{:.1}", numbers::BIT_TORQUE_AMPLITUDE_KNM.1),
        f(comp, &|s| {
            format!(
                "{:.2} [{:.2}]",
                s.bit_torque_amplitude_knm, s.bit_torque_peak_to_peak_knm
            )
        }),
    );
    let first = |s: &BhaSummary| {
        s.first_stick_time_s
            .map(|t| format!("{t:.1}"))
            .unwrap_or_else(|| "never".into())
    };
    add(
        "first stick after spin-up, s",
        format!("≈ {:.0}", numbers::CONV_FIRST_STICK_S),
        f(conv, &first),
        "never".into(),
        f(comp, &first),
    );
    add(
        "stick time fraction",
        "> 0".into(),
        f(conv, &|s| format!("{:.3}", s.stick_time_fraction)),
        "0 (stick–slip gone)".into(),
        f(comp, &|s| format!("{:.3}", s.stick_time_fraction)),
    );
    add(
        "stick–slip severity (max−min)/(2·mean)",
        "≈ 1.0".into(),
        f(conv, &|s| format!("{:.2}", s.stick_slip_severity)),
        "→ 0".into(),
        f(comp, &|s| format!("{:.2}", s.stick_slip_severity)),
    );
    let period = |s: &BhaSummary| {
        s.stick_slip_period_s
            .map(|p| format!("{p:.2}"))
            .unwrap_or_else(|| "–".into())
    };
    add(
        "stick–slip period, s",
        "–".into(),
        f(conv, &period),
        "–".into(),
        f(comp, &period),
    );
    let peaks = |v: &[FrequencyPeak]| {
        v.iter()
            .take(3)
            .map(|p| format!("{:.2}", p.freq_hz))
            .collect::<Vec<_>>()
            .join(", ")
    };
    add(
        "bit force dominant frequencies, Hz",
        "low".into(),
        f(conv, &|s| peaks(&s.wob_spectrum_peaks_kn)),
        "10 + harmonics".into(),
        f(comp, &|s| peaks(&s.wob_spectrum_peaks_kn)),
    );
    add(
        "bit speed dominant frequencies, Hz",
        "low".into(),
        f(conv, &|s| peaks(&s.bit_rpm_spectrum_peaks_rpm)),
        "10 + harmonics".into(),
        f(comp, &|s| peaks(&s.bit_rpm_spectrum_peaks_rpm)),
    );
    let header = [
        "metric",
        "paper conventional",
        "drilltwin conventional",
        "paper composite",
        "drilltwin composite",
    ];
    let mut w = [0usize; 5];
    for row in lines
        .iter()
        .map(|l| l.each_ref().map(|s| s.as_str()))
        .chain(std::iter::once(header))
    {
        for (i, c) in row.iter().enumerate() {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let fmt_row = |cells: [&str; 5]| {
        let mut s = String::from("|");
        for (i, c) in cells.iter().enumerate() {
            s.push_str(&format!(" {}{} |", c, " ".repeat(w[i] - c.chars().count())));
        }
        s
    };
    let mut out = fmt_row(header);
    out.push('\n');
    out.push_str(&fmt_row(
        w.map(|n| "-".repeat(n)).each_ref().map(|s| s.as_str()),
    ));
    for l in &lines {
        out.push('\n');
        out.push_str(&fmt_row(l.each_ref().map(|s| s.as_str())));
    }
    out
}
