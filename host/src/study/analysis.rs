//! Spectra and summary metrics of a run: the numbers behind the paper's Figs. 7–13.
//!
//! Everything here is pure and deterministic: it takes uniformly sampled series (or the output
//! [`Row`]s of a run) and returns plain data. Spectra use a periodic Hann window after removing
//! the mean; non-finite samples are treated as the mean (they contribute nothing) so that a stray
//! NaN never poisons a whole spectrum. The per-run summary [`BhaSummary`] is what the comparison
//! of the conventional and the composite BHA is reported from.

use std::f64::consts::PI;

use drilltwin_shared::Health;
use rustfft::{FftPlanner, num_complex::Complex};
use serde::Serialize;

use crate::output::Row;

/// A single-sided spectrum: `amplitude[i]` belongs to `freq_hz[i]`, frequencies uniformly spaced
/// from 0 Hz to the Nyquist frequency. What `amplitude` means (amplitude or power density) is
/// given by the function that produced it.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Spectrum {
    /// Bin frequencies, Hz (bin 0 is 0 Hz).
    pub freq_hz: Vec<f64>,
    /// Value per bin: signal units for [`amplitude_spectrum`], units²/Hz for [`welch_psd`].
    pub amplitude: Vec<f64>,
}

impl Spectrum {
    /// Bin spacing, Hz (0 for fewer than two bins).
    pub fn resolution_hz(&self) -> f64 {
        match self.freq_hz.as_slice() {
            [a, b, ..] => b - a,
            _ => 0.0,
        }
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.freq_hz.len()
    }

    /// No bins at all (input too short or sampling rate invalid).
    pub fn is_empty(&self) -> bool {
        self.freq_hz.is_empty()
    }
}

/// Periodic ("DFT-even") Hann window of length `n`.
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
        .collect()
}

/// Mean of the finite values (0 if there are none).
fn finite_mean(x: &[f64]) -> f64 {
    let (sum, count) = x
        .iter()
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    if count == 0 { 0.0 } else { sum / count as f64 }
}

/// `x` minus its finite mean, times `window`, as complex FFT input; non-finite samples become 0.
fn windowed(x: &[f64], window: &[f64]) -> Vec<Complex<f64>> {
    let mean = finite_mean(x);
    x.iter()
        .zip(window)
        .map(|(v, w)| {
            let d = if v.is_finite() { v - mean } else { 0.0 };
            Complex::new(d * w, 0.0)
        })
        .collect()
}

/// Factor folding the negative frequencies onto bin `k` of an `n`-point DFT: 1 for the DC and
/// (even `n`) Nyquist bins, which have no mirror image, 2 otherwise.
fn one_sided(k: usize, n: usize) -> f64 {
    if k == 0 || 2 * k == n { 1.0 } else { 2.0 }
}

fn valid_rate(fs_hz: f64) -> bool {
    fs_hz.is_finite() && fs_hz > 0.0
}

/// Single-sided amplitude spectrum of `x` sampled at `fs_hz`.
///
/// The mean is removed and a periodic Hann window applied; the result is amplitude-corrected
/// (divided by the window's coherent gain) so that a sine of amplitude `A` whose frequency falls
/// on a bin gives `A` at that bin (off-bin the Hann scalloping loss is at most 15 %; use
/// [`dominant_frequencies`] for interpolated peaks). Bins run from 0 Hz to `fs_hz / 2`, spaced
/// `fs_hz / x.len()`. Returns an empty spectrum for fewer than two samples or an invalid rate.
pub fn amplitude_spectrum(x: &[f64], fs_hz: f64) -> Spectrum {
    let n = x.len();
    if n < 2 || !valid_rate(fs_hz) {
        return Spectrum::default();
    }
    let window = hann(n);
    let gain: f64 = window.iter().sum();
    let mut buf = windowed(x, &window);
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let half = n / 2;
    let (freq_hz, amplitude) = (0..=half)
        .map(|k| {
            (
                k as f64 * fs_hz / n as f64,
                one_sided(k, n) * buf[k].norm() / gain,
            )
        })
        .unzip();
    Spectrum { freq_hz, amplitude }
}

/// Welch power spectral density of `x` sampled at `fs_hz`, in (units of `x`)²/Hz.
///
/// Segments of `segment_len` samples (clamped to `x.len()`) overlap by 50 %; each has its own
/// mean removed and a periodic Hann window applied; the periodograms are averaged and scaled so
/// that the PSD integrated over frequency (sum × bin width) equals the variance of `x`
/// (Parseval). Single-sided: bins run from 0 Hz to `fs_hz / 2`, spaced `fs_hz / segment_len`.
/// Returns an empty spectrum for segments shorter than two samples or an invalid rate.
pub fn welch_psd(x: &[f64], fs_hz: f64, segment_len: usize) -> Spectrum {
    let len = segment_len.min(x.len());
    if len < 2 || !valid_rate(fs_hz) {
        return Spectrum::default();
    }
    let window = hann(len);
    let power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(len);
    let step = (len / 2).max(1);
    let half = len / 2;
    let mut acc = vec![0.0; half + 1];
    let mut segments = 0usize;
    let mut start = 0;
    while start + len <= x.len() {
        let mut buf = windowed(&x[start..start + len], &window);
        fft.process(&mut buf);
        for (a, c) in acc.iter_mut().zip(&buf) {
            *a += c.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let scale = 1.0 / (fs_hz * power * segments as f64);
    let (freq_hz, amplitude) = acc
        .iter()
        .enumerate()
        .map(|(k, a)| (k as f64 * fs_hz / len as f64, one_sided(k, len) * a * scale))
        .unzip();
    Spectrum { freq_hz, amplitude }
}

/// The `k` strongest local maxima of `spec` at or above `min_hz`, strongest first, as
/// `(frequency Hz, value)`.
///
/// A local maximum is a bin strictly above its left neighbour and not below its right one (the
/// first and last bins never qualify). Its frequency and value are refined by fitting a parabola
/// through the bin and its neighbours, on the logarithm of the values when all three are positive
/// (accurate for Hann-windowed peaks) and on the values themselves otherwise. A peak closer than
/// `min_separation_hz` to an already chosen, stronger one is skipped.
pub fn dominant_frequencies(
    spec: &Spectrum,
    k: usize,
    min_hz: f64,
    min_separation_hz: f64,
) -> Vec<(f64, f64)> {
    let f = &spec.freq_hz;
    let a = &spec.amplitude;
    let n = f.len().min(a.len());
    let mut candidates: Vec<(f64, f64)> = (1..n.saturating_sub(1))
        .filter(|&i| a[i].is_finite() && a[i] > a[i - 1] && a[i] >= a[i + 1] && f[i] >= min_hz)
        .map(|i| {
            let (l, c, r) = (a[i - 1], a[i], a[i + 1]);
            let use_log = l > 0.0 && c > 0.0 && r > 0.0;
            let (al, ac, ar) = if use_log {
                (l.ln(), c.ln(), r.ln())
            } else {
                (l, c, r)
            };
            let denom = al - 2.0 * ac + ar;
            let p = if denom.abs() > f64::EPSILON * ac.abs().max(1.0) && denom.is_finite() {
                (0.5 * (al - ar) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            let peak = ac - 0.25 * (al - ar) * p;
            let value = if use_log { peak.exp() } else { peak };
            let df = 0.5 * (f[i + 1] - f[i - 1]);
            (f[i] + p * df, value)
        })
        .collect();
    candidates.sort_by(|x, y| y.1.total_cmp(&x.1));
    let mut chosen: Vec<(f64, f64)> = Vec::new();
    for c in candidates {
        if chosen.len() >= k {
            break;
        }
        if chosen
            .iter()
            .all(|p| (p.0 - c.0).abs() >= min_separation_hz)
        {
            chosen.push(c);
        }
    }
    chosen
}

/// One spectral peak of a summarised series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrequencyPeak {
    /// Interpolated peak frequency, Hz.
    pub freq_hz: f64,
    /// Interpolated amplitude, in the units named by the field holding this peak.
    pub amplitude: f64,
}

/// Summary metrics of one run (one BHA), over the rows at or after the settling time.
///
/// Statistics of an empty window are NaN (`serde_json` writes them as `null`); non-finite
/// samples are skipped by the min/max/mean statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BhaSummary {
    /// Settling time: rows with `t_s` below it are ignored, s.
    pub settle_s: f64,
    /// Rows in the summarised window.
    pub samples: usize,
    /// Span of the window, s.
    pub duration_s: f64,
    /// Sampling rate estimated from `t_s` (assumed uniform), Hz; NaN for fewer than two rows.
    pub sample_rate_hz: f64,
    /// Mean top-drive speed, rpm.
    pub surface_rpm_mean: f64,
    /// Minimum bit speed, rpm.
    pub bit_rpm_min: f64,
    /// Maximum bit speed, rpm.
    pub bit_rpm_max: f64,
    /// Mean bit speed, rpm.
    pub bit_rpm_mean: f64,
    /// Fraction of samples with the bit stuck (`stuck == 1`), 0–1.
    pub stick_time_fraction: f64,
    /// First time the bit sticks after it has first exceeded 10 % of the mean surface speed
    /// (so the spin-up from rest does not count), s. Looked for over the whole run, not only
    /// the settled window, because it describes the onset of stick–slip. `None` if it never
    /// sticks.
    pub first_stick_time_s: Option<f64>,
    /// Stick–slip severity (max − min) / (2 · mean) of the bit speed, dimensionless.
    pub stick_slip_severity: f64,
    /// Minimum bit axial force (WOB at the bit), kN.
    pub wob_min_kn: f64,
    /// Maximum bit axial force, kN.
    pub wob_max_kn: f64,
    /// Mean bit axial force, kN.
    pub wob_mean_kn: f64,
    /// Minimum surface torque, kN·m.
    pub surface_torque_min_knm: f64,
    /// Maximum surface torque, kN·m.
    pub surface_torque_max_knm: f64,
    /// Minimum bit torque, kN·m.
    pub bit_torque_min_knm: f64,
    /// Maximum bit torque, kN·m.
    pub bit_torque_max_knm: f64,
    /// Bit torque amplitude, defined here as half the peak-to-peak range (max − min) / 2, kN·m.
    /// The paper's "torque amplitude at the drill bit" (11.9 → 4.9 kN·m) does not say whether it
    /// is half-range or peak-to-peak; compare with [`Self::bit_torque_peak_to_peak_knm`] too.
    pub bit_torque_amplitude_knm: f64,
    /// Bit torque peak-to-peak range max − min, kN·m.
    pub bit_torque_peak_to_peak_knm: f64,
    /// Minimum hook load, kN.
    pub hookload_min_kn: f64,
    /// Maximum hook load, kN.
    pub hookload_max_kn: f64,
    /// Up to five strongest peaks of the bit axial force amplitude spectrum (amplitude in kN).
    pub wob_spectrum_peaks_kn: Vec<FrequencyPeak>,
    /// Up to five strongest peaks of the bit speed amplitude spectrum (amplitude in rpm).
    pub bit_rpm_spectrum_peaks_rpm: Vec<FrequencyPeak>,
    /// Stick–slip period, s: the inverse of the strongest bit-speed spectral peak below 1 Hz,
    /// given only when stick–slip is present (some sample stuck, or severity ≥ 1).
    pub stick_slip_period_s: Option<f64>,
    /// Largest number of solver sweeps in one step.
    pub max_sweeps: u32,
    /// Median number of solver sweeps per step.
    pub median_sweeps: f64,
    /// Steps whose health flags say the solver did not converge (`Health::NOT_CONVERGED`).
    pub unconverged_steps: usize,
}

/// Min, max and mean of the finite values (NaN for none).
fn stats(values: impl Iterator<Item = f64>) -> (f64, f64, f64) {
    let (mut lo, mut hi, mut sum, mut count) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
        sum += v;
        count += 1;
    }
    if count == 0 {
        (f64::NAN, f64::NAN, f64::NAN)
    } else {
        (lo, hi, sum / count as f64)
    }
}

/// Sampling rate of uniformly sampled rows, from the first and last time stamps.
fn sample_rate(rows: &[Row]) -> Option<f64> {
    match rows {
        [first, .., last] => {
            let span = last.t_s - first.t_s;
            let fs = (rows.len() - 1) as f64 / span;
            (span > 0.0 && fs.is_finite()).then_some(fs)
        }
        _ => None,
    }
}

fn peaks_of(x: &[f64], fs_hz: Option<f64>, k: usize) -> (Spectrum, Vec<FrequencyPeak>) {
    let Some(fs) = fs_hz else {
        return (Spectrum::default(), Vec::new());
    };
    let spec = amplitude_spectrum(x, fs);
    let df = spec.resolution_hz();
    // Skip the two lowest bins (Hann leakage of residual trend) and keep peaks a main lobe apart.
    let peaks = dominant_frequencies(&spec, k, 2.0 * df, 3.0 * df)
        .into_iter()
        .map(|(freq_hz, amplitude)| FrequencyPeak { freq_hz, amplitude })
        .collect();
    (spec, peaks)
}

fn median(mut v: Vec<u32>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_unstable();
    let m = v.len() / 2;
    if 2 * m < v.len() {
        f64::from(v[m])
    } else {
        0.5 * (f64::from(v[m - 1]) + f64::from(v[m]))
    }
}

/// Summarise one run over the rows with `t_s ≥ settle_s` (see [`BhaSummary`] for each field).
/// Never panics; an empty window gives NaN statistics and no peaks.
pub fn summarize(rows: &[Row], settle_s: f64) -> BhaSummary {
    let window: Vec<Row> = rows.iter().filter(|r| r.t_s >= settle_s).copied().collect();
    let w = window.as_slice();
    let fs = sample_rate(w);
    let duration_s = match w {
        [first, .., last] => last.t_s - first.t_s,
        _ => 0.0,
    };

    let (_, _, surface_rpm_mean) = stats(w.iter().map(|r| r.surface_rpm));
    let (bit_rpm_min, bit_rpm_max, bit_rpm_mean) = stats(w.iter().map(|r| r.bit_rpm));
    let (wob_min_kn, wob_max_kn, wob_mean_kn) = stats(w.iter().map(|r| r.bit_force_kn));
    let (surface_torque_min_knm, surface_torque_max_knm, _) =
        stats(w.iter().map(|r| r.surface_torque_knm));
    let (bit_torque_min_knm, bit_torque_max_knm, _) = stats(w.iter().map(|r| r.bit_torque_knm));
    let (hookload_min_kn, hookload_max_kn, _) = stats(w.iter().map(|r| r.hookload_kn));

    let stuck_count = w.iter().filter(|r| r.stuck_flag == 1).count();
    let stick_time_fraction = if w.is_empty() {
        f64::NAN
    } else {
        stuck_count as f64 / w.len() as f64
    };

    let first_stick_time_s = if surface_rpm_mean.is_finite() {
        let threshold = 0.1 * surface_rpm_mean.abs();
        rows.iter()
            .position(|r| r.bit_rpm > threshold)
            .and_then(|start| rows[start..].iter().find(|r| r.stuck_flag == 1))
            .map(|r| r.t_s)
    } else {
        None
    };

    let stick_slip_severity = (bit_rpm_max - bit_rpm_min) / (2.0 * bit_rpm_mean);

    let wob: Vec<f64> = w.iter().map(|r| r.bit_force_kn).collect();
    let bit_rpm: Vec<f64> = w.iter().map(|r| r.bit_rpm).collect();
    let (_, wob_spectrum_peaks_kn) = peaks_of(&wob, fs, 5);
    let (rpm_spec, bit_rpm_spectrum_peaks_rpm) = peaks_of(&bit_rpm, fs, 5);

    let stick_slip_present = stuck_count > 0 || stick_slip_severity >= 1.0;
    let stick_slip_period_s = if stick_slip_present {
        let df = rpm_spec.resolution_hz();
        dominant_frequencies(&rpm_spec, usize::MAX, 2.0 * df, 0.0)
            .into_iter()
            .find(|(f, _)| *f < 1.0 && *f > 0.0)
            .map(|(f, _)| 1.0 / f)
    } else {
        None
    };

    BhaSummary {
        settle_s,
        samples: w.len(),
        duration_s,
        sample_rate_hz: fs.unwrap_or(f64::NAN),
        surface_rpm_mean,
        bit_rpm_min,
        bit_rpm_max,
        bit_rpm_mean,
        stick_time_fraction,
        first_stick_time_s,
        stick_slip_severity,
        wob_min_kn,
        wob_max_kn,
        wob_mean_kn,
        surface_torque_min_knm,
        surface_torque_max_knm,
        bit_torque_min_knm,
        bit_torque_max_knm,
        bit_torque_amplitude_knm: 0.5 * (bit_torque_max_knm - bit_torque_min_knm),
        bit_torque_peak_to_peak_knm: bit_torque_max_knm - bit_torque_min_knm,
        hookload_min_kn,
        hookload_max_kn,
        wob_spectrum_peaks_kn,
        bit_rpm_spectrum_peaks_rpm,
        stick_slip_period_s,
        max_sweeps: w.iter().map(|r| r.sweeps_count).max().unwrap_or(0),
        median_sweeps: median(w.iter().map(|r| r.sweeps_count).collect()),
        unconverged_steps: w
            .iter()
            .filter(|r| r.health_bits & Health::NOT_CONVERGED != 0)
            .count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize, fs: f64, f: f64, amp: f64, offset: f64) -> Vec<f64> {
        (0..n)
            .map(|i| offset + amp * (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    }

    /// Deterministic uniform noise in [-1, 1) (64-bit LCG), variance 1/3.
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    fn argmax(v: &[f64]) -> usize {
        v.iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .unwrap()
    }

    #[test]
    fn unit_sine_on_a_bin_gives_unit_amplitude() {
        // 1000 samples at 200 Hz: bins every 0.2 Hz, 10 Hz is bin 50.
        let x = sine(1000, 200.0, 10.0, 1.0, 5.0);
        let s = amplitude_spectrum(&x, 200.0);
        assert_eq!(s.len(), 501);
        assert!((s.resolution_hz() - 0.2).abs() < 1e-12);
        let i = argmax(&s.amplitude);
        assert_eq!(i, 50);
        assert!((s.amplitude[i] - 1.0).abs() < 1e-9, "{}", s.amplitude[i]);
        // Mean removed.
        assert!(s.amplitude[0] < 1e-9);
    }

    #[test]
    fn off_bin_sine_peak_is_found_and_interpolated() {
        let (fs, f0, amp) = (200.0, 7.37, 2.5);
        let x = sine(1000, fs, f0, amp, -3.0);
        let s = amplitude_spectrum(&x, fs);
        let df = s.resolution_hz();
        let i = argmax(&s.amplitude);
        assert!((s.freq_hz[i] - f0).abs() <= df, "bin {} Hz", s.freq_hz[i]);
        let peaks = dominant_frequencies(&s, 3, 0.0, 1.0);
        let (f, a) = peaks[0];
        assert!((f - f0).abs() / f0 < 0.005, "interpolated {f} Hz");
        assert!((a - amp).abs() / amp < 0.05, "interpolated amplitude {a}");
    }

    #[test]
    fn dominant_frequencies_orders_and_separates_peaks() {
        let fs = 200.0;
        let a = sine(4000, fs, 10.0, 3.0, 0.0);
        let b = sine(4000, fs, 20.0, 1.0, 0.0);
        let c = sine(4000, fs, 2.5, 0.5, 0.0);
        let x: Vec<f64> = (0..4000).map(|i| a[i] + b[i] + c[i]).collect();
        let s = amplitude_spectrum(&x, fs);
        let peaks = dominant_frequencies(&s, 3, 0.0, 0.5);
        let freqs: Vec<f64> = peaks.iter().map(|p| p.0).collect();
        assert_eq!(peaks.len(), 3);
        for (got, want) in freqs.iter().zip([10.0, 20.0, 2.5]) {
            assert!((got - want).abs() < 0.01, "{freqs:?}");
        }
        // Raising min_hz drops the 2.5 Hz peak.
        let high = dominant_frequencies(&s, 5, 5.0, 0.5);
        assert!(high.iter().all(|p| p.0 >= 5.0));
        assert!(dominant_frequencies(&Spectrum::default(), 3, 0.0, 0.0).is_empty());
    }

    #[test]
    fn welch_psd_integrates_to_variance() {
        let fs = 200.0;
        let n = 20_000;
        let s1 = sine(n, fs, 10.0, 2.0, 4.0);
        let s2 = sine(n, fs, 3.3, 0.7, 0.0);
        let w = noise(n, 42);
        let x: Vec<f64> = (0..n).map(|i| s1[i] + s2[i] + w[i]).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let psd = welch_psd(&x, fs, 1024);
        assert_eq!(psd.len(), 513);
        let integral: f64 = psd.amplitude.iter().sum::<f64>() * psd.resolution_hz();
        assert!(
            (integral - var).abs() / var < 0.02,
            "integral {integral}, variance {var}"
        );
        // Peak at 10 Hz.
        let i = argmax(&psd.amplitude);
        assert!((psd.freq_hz[i] - 10.0).abs() <= psd.resolution_hz());
    }

    #[test]
    fn spectra_of_degenerate_input_are_empty_or_finite() {
        assert!(amplitude_spectrum(&[], 200.0).is_empty());
        assert!(amplitude_spectrum(&[1.0], 200.0).is_empty());
        assert!(amplitude_spectrum(&[1.0, 2.0, 3.0], 0.0).is_empty());
        assert!(welch_psd(&[1.0], 200.0, 256).is_empty());
        assert!(welch_psd(&[1.0, 2.0], f64::NAN, 256).is_empty());
        // Segment longer than the data is clamped.
        assert_eq!(welch_psd(&[1.0, 2.0, 3.0, 4.0], 4.0, 256).len(), 3);
        // A NaN sample does not poison the spectrum.
        let mut x = sine(256, 100.0, 10.0, 1.0, 0.0);
        x[17] = f64::NAN;
        let s = amplitude_spectrum(&x, 100.0);
        assert!(s.amplitude.iter().all(|a| a.is_finite()));
        let p = welch_psd(&x, 100.0, 64);
        assert!(p.amplitude.iter().all(|a| a.is_finite()));
    }

    /// Bit rpm = max(0, 120 + 150 sin(2π·0.1 t)), stuck where it is 0, 60 s at 200 Hz.
    fn stick_slip_rows() -> Vec<Row> {
        let fs = 200.0;
        (0..12_000)
            .map(|i| {
                let t = i as f64 / fs;
                let bit = (120.0 + 150.0 * (2.0 * PI * 0.1 * t).sin()).max(0.0);
                Row {
                    t_s: t,
                    surface_rpm: 120.0,
                    bit_rpm: bit,
                    stuck_flag: u8::from(bit == 0.0),
                    bit_force_kn: 143.0 + 3.0 * (2.0 * PI * 10.0 * t).sin(),
                    bit_torque_knm: 10.0 + 5.0 * (2.0 * PI * 0.1 * t).cos(),
                    surface_torque_knm: 18.0,
                    hookload_kn: 1000.0,
                    sweeps_count: if i % 4 == 0 { 7 } else { 3 },
                    health_bits: if i % 1000 == 0 {
                        Health::NOT_CONVERGED | Health::CONTACT
                    } else {
                        Health::CONTACT
                    },
                    ..Row::default()
                }
            })
            .collect()
    }

    #[test]
    fn summary_of_synthetic_stick_slip() {
        let rows = stick_slip_rows();
        let s = summarize(&rows, 0.0);
        assert_eq!(s.samples, 12_000);
        assert!((s.sample_rate_hz - 200.0).abs() < 1e-9);
        assert_eq!(s.bit_rpm_min, 0.0);
        assert!((s.bit_rpm_max - 270.0).abs() < 0.01, "{}", s.bit_rpm_max);
        // Stuck while sin < -0.8: (π − 2·asin 0.8) / 2π of the time.
        let expected_fraction = (PI - 2.0 * 0.8f64.asin()) / (2.0 * PI);
        assert!(
            (s.stick_time_fraction - expected_fraction).abs() < 0.002,
            "{} vs {expected_fraction}",
            s.stick_time_fraction
        );
        // First stick: 2π·0.1·t = π + asin 0.8.
        let t_first = (PI + 0.8f64.asin()) / (2.0 * PI * 0.1);
        let got = s.first_stick_time_s.unwrap();
        assert!((got - t_first).abs() < 0.01, "{got} vs {t_first}");
        let period = s.stick_slip_period_s.unwrap();
        assert!((period - 10.0).abs() < 0.1, "period {period}");
        assert!(s.stick_slip_severity > 1.0);
        assert!((s.surface_rpm_mean - 120.0).abs() < 1e-9);
        assert!((s.wob_min_kn - 140.0).abs() < 0.01 && (s.wob_max_kn - 146.0).abs() < 0.01);
        assert!((s.wob_mean_kn - 143.0).abs() < 0.01);
        let f_wob = s.wob_spectrum_peaks_kn[0];
        assert!((f_wob.freq_hz - 10.0).abs() < 0.01 && (f_wob.amplitude - 3.0).abs() < 0.05);
        assert!((s.bit_rpm_spectrum_peaks_rpm[0].freq_hz - 0.1).abs() < 0.005);
        assert!(s.wob_spectrum_peaks_kn.len() <= 5 && s.bit_rpm_spectrum_peaks_rpm.len() <= 5);
        assert!((s.bit_torque_peak_to_peak_knm - 10.0).abs() < 0.01);
        assert!((s.bit_torque_amplitude_knm - 5.0).abs() < 0.01);
        assert_eq!(s.max_sweeps, 7);
        assert_eq!(s.median_sweeps, 3.0);
        assert_eq!(s.unconverged_steps, 12);
        assert_eq!((s.hookload_min_kn, s.hookload_max_kn), (1000.0, 1000.0));
        serde_json::to_string(&s).unwrap();
    }

    #[test]
    fn summary_respects_settle_time_and_spin_up() {
        let mut rows = stick_slip_rows();
        // A spin-up from rest with the bit flagged stuck must not count as the first stick.
        for r in rows.iter_mut().take(100) {
            r.bit_rpm = 0.0;
            r.stuck_flag = 1;
        }
        let s = summarize(&rows, 0.0);
        let t_first = (PI + 0.8f64.asin()) / (2.0 * PI * 0.1);
        assert!((s.first_stick_time_s.unwrap() - t_first).abs() < 0.01);
        let late = summarize(&rows, 30.0);
        assert_eq!(late.samples, 6_000);
        assert!((late.duration_s - (59.995 - 30.0)).abs() < 1e-9);
    }

    #[test]
    fn summary_without_stick_slip_and_of_empty_input() {
        let rows: Vec<Row> = (0..2000)
            .map(|i| Row {
                t_s: i as f64 * 0.005,
                surface_rpm: 120.0,
                bit_rpm: 120.0 + 5.0 * (i as f64 * 0.01).sin(),
                ..Row::default()
            })
            .collect();
        let s = summarize(&rows, 0.0);
        assert_eq!(s.first_stick_time_s, None);
        assert_eq!(s.stick_slip_period_s, None);
        assert_eq!(s.stick_time_fraction, 0.0);

        let e = summarize(&[], 0.0);
        assert_eq!(e.samples, 0);
        assert!(e.bit_rpm_mean.is_nan() && e.stick_time_fraction.is_nan());
        assert!(e.wob_spectrum_peaks_kn.is_empty());
        assert_eq!(e.first_stick_time_s, None);
        assert!(serde_json::to_string(&e).is_ok());
    }
}
