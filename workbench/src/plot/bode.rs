//! Bode data of a loop transfer: a CSV of magnitude and phase, continuous and sampled, and a
//! two-panel PNG with the crossovers marked.

use std::path::Path;

use nalgebra::Complex;
use plotters::prelude::*;

use super::font;
use crate::analysis::margins::LoopMargins;

const CONTINUOUS: RGBColor = RGBColor(70, 110, 180);
const SAMPLED: RGBColor = RGBColor(200, 80, 40);

fn db(l: Complex<f64>) -> f64 {
    20.0 * l.norm().log10()
}

/// Phases unwrapped along the frequency axis, degrees, starting in (−360, 0].
fn unwrapped_deg(values: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len());
    let mut prev: Option<f64> = None;
    for v in values {
        let mut p = v.arg().to_degrees();
        match prev {
            None => {
                if p > 0.0 {
                    p -= 360.0;
                }
            }
            Some(q) => {
                while p - q > 180.0 {
                    p -= 360.0;
                }
                while p - q < -180.0 {
                    p += 360.0;
                }
            }
        }
        out.push(p);
        prev = Some(p);
    }
    out
}

/// `freq_hz,cont_mag_db,cont_phase_deg,disc_mag_db,disc_phase_deg`, one row per point, the
/// sampled columns empty above the Nyquist frequency. Phases are unwrapped.
pub fn csv(m: &LoopMargins) -> String {
    let cont: Vec<Complex<f64>> = m.bode.iter().map(|b| b.continuous).collect();
    let disc: Vec<Complex<f64>> = m.bode.iter().filter_map(|b| b.discrete).collect();
    let (cp, dp) = (unwrapped_deg(&cont), unwrapped_deg(&disc));
    let mut out = String::from("freq_hz,cont_mag_db,cont_phase_deg,disc_mag_db,disc_phase_deg\n");
    for (k, b) in m.bode.iter().enumerate() {
        out.push_str(&format!("{},{},{}", b.freq_hz, db(b.continuous), cp[k]));
        match b.discrete {
            Some(d) => out.push_str(&format!(",{},{}\n", db(d), dp[k])),
            None => out.push_str(",,\n"),
        }
    }
    out
}

/// Draws the magnitude (dB) and phase (°) of L over frequency, continuous and sampled, with
/// the sampled loop's gain and phase crossovers marked.
pub fn draw(path: &Path, title: &str, m: &LoopMargins) -> Result<(), String> {
    font::register();
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let cont: Vec<Complex<f64>> = m.bode.iter().map(|b| b.continuous).collect();
    let disc: Vec<(f64, Complex<f64>)> = m
        .bode
        .iter()
        .filter_map(|b| b.discrete.map(|d| (b.freq_hz, d)))
        .collect();
    let cp = unwrapped_deg(&cont);
    let dp = unwrapped_deg(&disc.iter().map(|(_, d)| *d).collect::<Vec<_>>());
    let (f_lo, f_hi) = (m.bode[0].freq_hz, m.bode[m.bode.len() - 1].freq_hz);
    let mags: Vec<f64> = cont
        .iter()
        .map(|l| db(*l))
        .chain(disc.iter().map(|(_, d)| db(*d)))
        .collect();
    let (mag_lo, mag_hi) = (
        mags.iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            .max(-120.0),
        mags.iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
            .min(160.0),
    );
    let phases: Vec<f64> = cp.iter().chain(&dp).copied().collect();
    let (ph_lo, ph_hi) = (
        phases
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            .max(-720.0),
        phases
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
            .min(180.0),
    );

    let root = BitMapBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, (font::FAMILY, 20))
        .map_err(|e| err(&e))?;
    let (upper, lower) = root.split_vertically(330);
    let mut mag = ChartBuilder::on(&upper)
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d((f_lo..f_hi).log_scale(), mag_lo - 5.0..mag_hi + 5.0)
        .map_err(|e| err(&e))?;
    mag.configure_mesh()
        .y_desc("|L| (dB)")
        .label_style((font::FAMILY, 13))
        .axis_desc_style((font::FAMILY, 15))
        .draw()
        .map_err(|e| err(&e))?;
    mag.draw_series(LineSeries::new(
        m.bode
            .iter()
            .zip(&cont)
            .map(|(b, l)| (b.freq_hz, db(*l).clamp(mag_lo, mag_hi))),
        CONTINUOUS.stroke_width(2),
    ))
    .map_err(|e| err(&e))?
    .label("continuous")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], CONTINUOUS.stroke_width(2)));
    mag.draw_series(LineSeries::new(
        disc.iter().map(|(f, d)| (*f, db(*d).clamp(mag_lo, mag_hi))),
        SAMPLED.stroke_width(2),
    ))
    .map_err(|e| err(&e))?
    .label(format!("sampled at {:.0} Hz", 1.0 / m.period_s))
    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], SAMPLED.stroke_width(2)));
    mag.draw_series(LineSeries::new([(f_lo, 0.0), (f_hi, 0.0)], BLACK.mix(0.4)))
        .map_err(|e| err(&e))?;
    mag.configure_series_labels()
        .border_style(BLACK.mix(0.3))
        .background_style(WHITE.mix(0.9))
        .label_font((font::FAMILY, 13))
        .draw()
        .map_err(|e| err(&e))?;

    let mut ph = ChartBuilder::on(&lower)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((f_lo..f_hi).log_scale(), ph_lo - 10.0..ph_hi + 10.0)
        .map_err(|e| err(&e))?;
    ph.configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc("∠L (°)")
        .label_style((font::FAMILY, 13))
        .axis_desc_style((font::FAMILY, 15))
        .draw()
        .map_err(|e| err(&e))?;
    ph.draw_series(LineSeries::new(
        m.bode.iter().zip(&cp).map(|(b, p)| (b.freq_hz, *p)),
        CONTINUOUS.stroke_width(2),
    ))
    .map_err(|e| err(&e))?;
    ph.draw_series(LineSeries::new(
        disc.iter().zip(&dp).map(|((f, _), p)| (*f, *p)),
        SAMPLED.stroke_width(2),
    ))
    .map_err(|e| err(&e))?;
    for line in [-180.0, -540.0] {
        if line > ph_lo - 10.0 && line < ph_hi + 10.0 {
            ph.draw_series(LineSeries::new(
                [(f_lo, line), (f_hi, line)],
                BLACK.mix(0.4),
            ))
            .map_err(|e| err(&e))?;
        }
    }
    let d = &m.discrete;
    let marks = [d.gain_crossover_hz, d.phase_crossover_hz];
    for f in marks.into_iter().flatten() {
        let dashed = |lo: f64, hi: f64| LineSeries::new([(f, lo), (f, hi)], SAMPLED.mix(0.6));
        mag.draw_series(dashed(mag_lo - 5.0, mag_hi + 5.0))
            .map_err(|e| err(&e))?;
        ph.draw_series(dashed(ph_lo - 10.0, ph_hi + 10.0))
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
