//! The identified airframe file: the starting airframe's TOML with the fitted values put in.
//!
//! The combined horizontal drag is written as the file's two drag terms scaled together in
//! the starting airframe's proportion (near hover the log cannot tell them apart); the hover
//! collective the fit implies goes into `[params]` as MPC_THR_HOVER.

use super::Identified;

/// Why the file could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutputError {
    #[error("the starting airframe's TOML does not parse: {0}")]
    Parse(String),
    #[error("the starting airframe's TOML has no [{0}] table")]
    NoTable(&'static str),
    #[error("cannot write TOML: {0}")]
    Write(String),
}

/// `nominal_toml` (the starting airframe's file, `nominal` as read from it) with the values
/// of `id`, named `name`.
pub fn identified_toml(
    nominal_toml: &str,
    nominal: &airframe::Airframe,
    id: &Identified,
    name: &str,
) -> Result<String, OutputError> {
    let mut doc: toml::Table = nominal_toml
        .parse()
        .map_err(|e: toml::de::Error| OutputError::Parse(e.message().to_owned()))?;
    // The drag terms' common scale: the fitted combined drag over the starting airframe's
    // at the fitted hover speed.
    let mut fitted = nominal.clone();
    fitted.rotor.kt = id.kt_n_per_radps2.value;
    let scale = id.horizontal_drag_n_per_mps.value
        / fitted.hover_horizontal_drag_n_per_mps(id.density_ratio);
    doc.insert("name".into(), toml::Value::String(name.to_owned()));
    let set = |doc: &mut toml::Table, table: &'static str, key: &str, v: f64| {
        doc.get_mut(table)
            .and_then(toml::Value::as_table_mut)
            .ok_or(OutputError::NoTable(table))
            .map(|t| {
                t.insert(key.to_owned(), toml::Value::Float(v));
            })
    };
    set(&mut doc, "body", "ixx_kgm2", id.ixx_kgm2.value)?;
    set(&mut doc, "body", "iyy_kgm2", id.iyy_kgm2.value)?;
    set(&mut doc, "body", "izz_kgm2", id.izz_kgm2.value)?;
    set(
        &mut doc,
        "body",
        "linear_drag_n_per_mps",
        nominal.linear_drag_n_per_mps * scale,
    )?;
    set(
        &mut doc,
        "rotor",
        "kt_n_per_radps2",
        id.kt_n_per_radps2.value,
    )?;
    set(
        &mut doc,
        "rotor",
        "kq_nm_per_radps2",
        id.kq_nm_per_radps2.value,
    )?;
    set(&mut doc, "rotor", "tau_motor_s", id.tau_motor_s.value)?;
    set(
        &mut doc,
        "rotor",
        "rotor_drag_ns_per_m_rad",
        nominal.rotor.rotor_drag_ns_per_m_rad * scale,
    )?;
    // The hover collective the fitted airframe needs at the flight's density: PX4's
    // MPC_THR_HOVER, which the position loop's thrust scaling reads (PX4 learns it in flight;
    // here the fit knows it).
    let hover = fitted.hover_thrust_fraction() / id.density_ratio;
    let params = doc
        .entry("params")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = params.as_table_mut() {
        t.insert("MPC_THR_HOVER".into(), toml::Value::Float(hover));
    }
    let body = toml::to_string(&doc).map_err(|e| OutputError::Write(e.to_string()))?;
    Ok(format!(
        "# {name}: identified by `quadsitl identify` from {:.0} s of flight (ρ/ρ₀ = {:.4}),\n\
         # starting from {}. Each fitted value with its 95 % confidence half-width:\n{}\n{body}",
        id.duration_s,
        id.density_ratio,
        nominal.name,
        id.all()
            .iter()
            .map(|e| format!(
                "#   {} = {:.6e} ± {:.2e} {}",
                e.name, e.value, e.ci95, e.unit
            ))
            .collect::<Vec<_>>()
            .join("\n"),
    ))
}
